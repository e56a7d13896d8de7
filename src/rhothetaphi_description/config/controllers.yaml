# ros2_control controllers for RHOTHETAPHI (urdf/rhothetaphi.urdf's <ros2_control> block), for
# a controller manager in gz_ros2_control, mujoco_ros2_control or ros2_control_node.
# Our controller node then runs beside it unchanged: it reads /joint_states (published by
# joint_state_broadcaster) and publishes the effort on /effort_controller/commands, the
# command topic (~/commands) of the JointGroupEffortController named effort_controller.
# README.md, "The arm in RViz, and another simulator": how to start it and what changes.
controller_manager:
  ros__parameters:
    update_rate: 500  # Hz: one /joint_states per control period (controller.yaml control_rate)
    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster
    effort_controller:
      type: effort_controllers/JointGroupEffortController

effort_controller:
  ros__parameters:
    # The description's joint order: our controller sends the effort in this order.
    joints:
      - alpha1
      - alpha2
      - x3
