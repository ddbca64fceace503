<?xml version="1.0"?>
<package format="3">
  <name>crazyflie_interfaces</name>
  <version>0.0.0</version>
  <description>Test stand-in: the crazyflie_interfaces types the swingfree Crazyflie bridge uses.</description>
  <maintainer email="maintainers@example.com">swingfree maintainers</maintainer>
  <license>MIT</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export><build_type>ament_cmake</build_type></export>
</package>
