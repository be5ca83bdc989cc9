<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>act_interface</name>
  <version>0.1.0</version>
  <description>The ACT interface (JARA Manipulator Common Interface) for every kind of robot arm on ROS 2 Jazzy: node, kinematics, motion core, PyBullet simulation, MCAP recorder and command-line client.</description>
  <maintainer email="dev@act-interface.invalid">act_interface developers</maintainer>
  <license>Apache-2.0</license>

  <depend>act_interface_msgs</depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- launch/*.launch.py (ros2 launch); not needed by act_node or actctl -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- Python libraries (PyPI; see requirements.txt for the pinned versions) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
