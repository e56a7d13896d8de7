<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rhothetaphi_ros</name>
  <version>0.1.0</version>
  <description>ROS 2 glue both rhothetaphi nodes share: the parameter schema and its rclpy declarations, parameter files, the run loop and real-time scheduling, the service client, the answer tag, ROS domains and child processes.</description>
  <maintainer email="dev@rhothetaphi.invalid">rhothetaphi developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rhothetaphi_model</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <!-- the bringup package's installed config/*.yaml, when there is no source tree -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
