<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>swingfree_ros</name>
  <version>0.4.0</version>
  <description>Swing-free trajectories for quadrotors carrying a cable-suspended load: a learned
    value function (approximate value iteration) and a greedy planner, with ROS 2 nodes.</description>
  <maintainer email="maintainers@swingfree.invalid">swingfree maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- the planner's compiled per-step solvers -->
  <exec_depend>python3-numba</exec_depend>
  <!-- the minimum-time approach's cone programs -->
  <exec_depend>python3-clarabel-pip</exec_depend>
  <!-- the nodes keep BLAS on one thread -->
  <exec_depend>python3-threadpoolctl</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- Flight logs: `pip install -r requirements.txt` installs these where rosdep has no key. -->
  <exec_depend>python3-mcap</exec_depend>
  <exec_depend>python3-mcap-ros2-support</exec_depend>
  <exec_depend>python3-lz4</exec_depend>
  <exec_depend>python3-zstandard</exec_depend>
  <!-- sim_vehicle's physics:=mujoco -->
  <exec_depend>python3-mujoco</exec_depend>

  <!-- Only px4_bridge and crazyflie_bridge import these, when they start; they come from the
       user's workspace (PX4/px4_msgs, IMRCLab/crazyswarm2), not from a package registry. -->
  <exec_depend>px4_msgs</exec_depend>
  <exec_depend>crazyflie_interfaces</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
