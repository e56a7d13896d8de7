<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rhothetaphi_sim</name>
  <version>0.1.0</version>
  <description>Simulator node integrating the Lagrange equations, rosbag2 recorder and transient plot for rhothetaphi.</description>
  <maintainer email="dev@rhothetaphi.invalid">rhothetaphi developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rhothetaphi_model</exec_depend>
  <exec_depend>rhothetaphi_msgs</exec_depend>
  <exec_depend>rhothetaphi_control</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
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
