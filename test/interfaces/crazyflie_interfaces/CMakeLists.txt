cmake_minimum_required(VERSION 3.21)
project(crazyflie_interfaces)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/FullState.msg"
  "srv/NotifySetpointsStop.srv"
  DEPENDENCIES std_msgs geometry_msgs)

# The message packages from the package registry export their Python targets with the include
# directory of the machine that built the wheels (/opt/python/...); point them at
# ours (after the generation step, which imports service_msgs too).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
get_directory_property(imported IMPORTED_TARGETS)
foreach(target IN LISTS imported)
  get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
  if(dirs)
    list(FILTER dirs EXCLUDE REGEX "^/opt/python/")
    if(target MATCHES "rosidl_generator_py$")
      list(APPEND dirs ${Python3_INCLUDE_DIRS})
    endif()
    set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${dirs}")
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
