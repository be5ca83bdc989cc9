<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>act_interface</name>
  <version>0.1.0</version>
  <description>The ACT interface (JARA Manipulator Common Interface) for every kind of robot arm on ROS 2 Jazzy: node, kinematics, motion core, PyBullet simulation, MCAP recorder and command-line client.</description>
  <maintainer email="dev@act-interface.invalid">act_interface developers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every dependency with a rosdep key is here (README "Building in a ROS 2 Jazzy colcon
       workspace": rosdep install); the Python libraries without one are listed there too, and
       test/test_package_manifest.py holds both lists against every import. -->
  <depend>act_interface_msgs</depend>

  <!-- ROS 2 client library and interfaces the node, actctl and the recorder use -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>unique_identifier_msgs</exec_depend>
  <!-- the recorder: message definitions from the ament index, parsed as rosidl does -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rosidl_parser</exec_depend>
  <!-- launch/*.launch.py (ros2 launch); not needed by act_node or actctl -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <!-- Python libraries (pinned versions: requirements.txt). pinocchio and coal are the ROS 2
       Jazzy packages of the same libraries (pinocchio 4.1.0, as pinned); pybullet has only a
       pip key. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>coal</exec_depend>
  <exec_depend>python3-pybullet-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>std_srvs</test_depend>
  <test_depend>type_description_interfaces</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
