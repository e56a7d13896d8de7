<?xml version="1.0"?>
<!--
  RHOTHETAPHI, the gimballed telescopic arm of the paper's section 5, in URDF.

  The same robot as rhothetaphi_model's config/robots/rhothetaphi.yaml (its comments give
  the modelling choices): the same bodies, joints, limits, masses and inertias, so the same
  A(q), Christoffel symbols and gravity (test/description/test_description_package.py, to
  1e-12).  Base frame z up; gravity is not part of URDF (our loader takes (0, 0, -9.81)).
  The paper's end point y1 is the point (0, 0.29, 0) of the telescope link.

  No <dynamics> element: the YAML description has no joint damping or friction.
  <visual> elements are for RViz only (the model reads <inertial>).

  The <ros2_control> block is for ros2_control simulators and hardware (README.md, "The arm
  in RViz, and another simulator"); our simulator ignores it.  Its plugin as shipped is
  gz_ros2_control's;
  rhothetaphi_description.robot_description(sim) gives the URDF for "gz" (with the <gazebo>
  plugin block and a world link), "mujoco" or "mock" (ros2_control's mock_components).
  Plain URDF (no xacro), so robot_state_publisher, our loader and urdf_parser read it as is.
-->
<robot name="rhothetaphi">
  <material name="pedestal"><color rgba="0.35 0.35 0.38 1.0"/></material>
  <material name="gimbal"><color rgba="0.85 0.55 0.15 1.0"/></material>
  <material name="boom"><color rgba="0.75 0.75 0.78 1.0"/></material>
  <material name="telescope"><color rgba="0.20 0.45 0.80 1.0"/></material>

  <link name="base">
    <visual>
      <origin xyz="0 0 -0.35" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.6"/></geometry>
      <material name="pedestal"/>
    </visual>
  </link>

  <link name="azimuth">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.030" iyy="0.030" izz="0.050" ixy="0.0" ixz="0.0" iyz="0.0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.03"/></geometry>
      <material name="gimbal"/>
    </visual>
  </link>

  <link name="elevation">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.650" iyy="0.018" izz="0.654" ixy="0.0" ixz="0.0" iyz="0.0"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="gimbal"/>
    </visual>
    <visual>
      <!-- the outer tube of the boom, along the elevation body's +y axis -->
      <origin xyz="0 0.3 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.6"/></geometry>
      <material name="boom"/>
    </visual>
  </link>

  <!-- A point mass m3 = 0.772 kg at the telescope frame's origin (zero rotational inertia). -->
  <link name="telescope">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.772"/>
      <inertia ixx="0.0" iyy="0.0" izz="0.0" ixy="0.0" ixz="0.0" iyz="0.0"/>
    </inertial>
    <visual>
      <!-- the inner tube, from 0.6 m behind the frame origin to the end point (0, 0.29, 0) -->
      <origin xyz="0 -0.155 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.025" length="0.89"/></geometry>
      <material name="telescope"/>
    </visual>
    <visual>
      <origin xyz="0 0.29 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
      <material name="gimbal"/>
    </visual>
  </link>

  <joint name="alpha1" type="revolute">
    <parent link="base"/>
    <child link="azimuth"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="3.0" effort="60.0"/>
  </joint>

  <joint name="alpha2" type="revolute">
    <parent link="azimuth"/>
    <child link="elevation"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="3.0" effort="80.0"/>
  </joint>

  <!-- l = 1 m: the joint coordinate x3 is the displacement along the boom in metres -->
  <joint name="x3" type="prismatic">
    <parent link="elevation"/>
    <child link="telescope"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="1.268" velocity="2.0" effort="80.0"/>
  </joint>

  <!--
    ros2_control: one system; per joint an effort command interface (the torque or force our
    controller computes, sent by effort_controllers/JointGroupEffortController, which
    config/controllers.yaml names effort_controller: topic /effort_controller/commands) and
    position and velocity state interfaces (published on /joint_states by
    joint_state_broadcaster).  initial_value: the paper's start x1 = -pi/2, x2 = 0, x3 = 0.5,
    rhothetaphi_bringup's config/simulator.yaml initial_positions.
  -->
  <ros2_control name="RhothetaphiSystem" type="system">
    <hardware>
      <plugin>gz_ros2_control/GazeboSimSystem</plugin>
    </hardware>
    <joint name="alpha1">
      <command_interface name="effort"/>
      <state_interface name="position">
        <param name="initial_value">-1.5707963267948966</param>
      </state_interface>
      <state_interface name="velocity"/>
    </joint>
    <joint name="alpha2">
      <command_interface name="effort"/>
      <state_interface name="position">
        <param name="initial_value">0.0</param>
      </state_interface>
      <state_interface name="velocity"/>
    </joint>
    <joint name="x3">
      <command_interface name="effort"/>
      <state_interface name="position">
        <param name="initial_value">0.5</param>
      </state_interface>
      <state_interface name="velocity"/>
    </joint>
  </ros2_control>
</robot>
