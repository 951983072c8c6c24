<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>scourwatch_ros</name>
  <version>0.1.0</version>
  <description>scourwatch's nodes (simulator, sensors, locator, recorder, replay, Foxglove bridge) as a ROS 2 ament_python package.</description>
  <maintainer email="scourwatch@example.invalid">scourwatch</maintainer>
  <license>MIT</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>scour_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
