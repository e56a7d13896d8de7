<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rhothetaphi_description</name>
  <version>0.1.0</version>
  <description>RHOTHETAPHI for the ROS tools: its URDF (equal to rhothetaphi_model's description) with a ros2_control block, the ros2_control controllers (joint_state_broadcaster, effort_controller) and an RViz config.</description>
  <maintainer email="dev@rhothetaphi.invalid">rhothetaphi developers</maintainer>
  <license>Apache-2.0</license>

  <!-- robot_description(): the path finder of the model package -->
  <exec_depend>rhothetaphi_model</exec_depend>
  <!-- the urdf command's parameter file -->
  <exec_depend>python3-yaml</exec_depend>
  <!-- what reads the files: the URDF (robot_state_publisher), the RViz config (rviz2).  The
       ros2_control side (controller_manager, joint_state_broadcaster, effort_controllers,
       gz_ros2_control or mujoco_ros2_control) is needed only to swap the simulator, so it is
       not declared: install it for that (README.md, "The arm in RViz, and another
       simulator"). -->
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz2</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
