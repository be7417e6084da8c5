<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>aero_rig_nodes</name>
  <version>0.1.0</version>
  <description>aero_rig: a 7-post shaker rig emulator with transient (Theodorsen) aerodynamics.
    ROS-free physics core, thin rclpy nodes (road_post, quarter_car_plant, aero_load, bag_logger),
    bag I/O and analysis.</description>
  <maintainer email="aero-rig@example.invalid">aero_rig developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>aero_rig_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
