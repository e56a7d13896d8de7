<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rhothetaphi_recording</name>
  <version>0.1.0</version>
  <description>Recording and plotting for rhothetaphi: rosbag2 recorder, bag reading and repair, transient plot and summary.</description>
  <maintainer email="dev@rhothetaphi.invalid">rhothetaphi developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rhothetaphi_model</exec_depend>
  <exec_depend>rhothetaphi_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- rosbag2 bags without rosbag2 (recorder, plot); pip through rosdep -->
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
