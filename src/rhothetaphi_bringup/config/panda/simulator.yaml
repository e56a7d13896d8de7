# Simulator node parameters of the Panda pose demo (`make demo ROBOT=panda`; ros2 run
# rhothetaphi_sim simulator --ros-args --params-file
# src/rhothetaphi_bringup/config/panda/simulator.yaml) and the offline loop's --sim-params.
simulator:
  ros__parameters:
    # The Franka Panda of example-robot-data (see config/panda/controller.yaml); the fingers'
    # mimic joint is coupled: 8 joints, panda_joint1..7 and panda_finger_joint1.
    robot_description_file: "package://example-robot-data/robots/panda_description/urdf/panda.urdf"
    plant_model: "description"          # the URDF's generic model (closed_form is RHOTHETAPHI's)
    dt: 0.002                           # s, fixed integration step (benchmarks/study_pose.py)
    integrator: "rk4"
    # The "ready" pose of the Panda (franka_ros), at rest; fingers half open.
    initial_positions: [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398, 0.02]
    initial_velocities: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    publish_rate: 500.0                 # Hz, /joint_states (lockstep: one control period)
    mode: "realtime"                    # or "lockstep"
    command_timeout: 0.05
    command_timeout_action: "brake"
    realtime_priority: 50
    lock_memory: true
    duration: 0.0
    loop_qos: "best_effort"
