<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>quad_gait_planner</name>
  <version>0.1.0</version>
  <description>ZMP-based gait planner for a 12-joint quadruped (Solo-12), with ROS 2 planner and plant nodes.</description>
  <maintainer email="dev@quad-gait-planner.org">quad_gait_planner developers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every package quad_gait_planner/ and test/ import is declared here:
       test/test_package_dependencies.py maps import names to these keys. -->

  <!-- ROS 2 client library, index and interface packages -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rosidl_parser</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>quad_gait_msgs</exec_depend>
  <depend>tf2_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>std_srvs</depend>
  <depend>action_msgs</depend>

  <!-- Python libraries with rosdep keys -->
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <!-- pip packages (requirements.txt), named by the common python3-<name> pattern; rosdep may
       not resolve these: install them with pip -r requirements.txt.
       python3-casadi: casadi; python3-example-robot-data: example-robot-data-loaders (module
       example_robot_data); python3-mcap: mcap; python3-viser: viser;
       python3-mcap-ros2-support (tests): mcap-ros2-support (module mcap_ros2);
       python3-mujoco: mujoco (the second plant, sim/mujoco_plant.py). -->
  <exec_depend>python3-casadi</exec_depend>
  <exec_depend>python3-example-robot-data</exec_depend>
  <exec_depend>python3-mcap</exec_depend>
  <exec_depend>python3-viser</exec_depend>
  <exec_depend>python3-mujoco</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pil</test_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>python3-mcap-ros2-support</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
