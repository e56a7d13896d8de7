# Simulator node parameters (ros2 run rhothetaphi_sim simulator --ros-args --params-file
# src/rhothetaphi_bringup/config/simulator.yaml) and the offline loop's --sim-params:
# the paper's §5 initial state.
simulator:
  ros__parameters:
    robot_description_file: ""          # "" = rhothetaphi_model's config/robots/rhothetaphi.yaml
    # or robot_description: URDF text, as robot_state_publisher takes it (not both)
    dt: 0.001                           # s, fixed integration step
    integrator: "rk4"                   # or "semi_implicit_euler"
    initial_positions: [-1.5707963267948966, 0.0, 0.5]   # x1 = -pi/2, x2 = 0, x3 = 0.5
    initial_velocities: [0.0, 0.0, 0.0]
    publish_rate: 500.0                 # Hz, /joint_states (lockstep: one control period)
    mode: "realtime"                    # or "lockstep"
    command_timeout: 0.05               # s without a valid command -> command_timeout_action
    command_timeout_action: "brake"     # brake (hold the joints at rest) | zero_effort | hold_last
    realtime_priority: 50               # SCHED_FIFO priority of every thread; 0 = normal scheduling
    lock_memory: true                   # mlockall at start (warns and goes on if not permitted)
    # Added by the nodes (docs/NODES.md): the closed form integrates the same equations as
    # the description's generic model (agreement ~1e-15 over the run), several times faster.
    plant_model: "closed_form"          # or "description" (load_robot of the file above)
    joint_dynamics: true                # joints' damping/friction of the description (RHOTHETAPHI: none)
    duration: 0.0                       # s of simulation time, then exit; 0 = until stopped
    loop_qos: "best_effort"             # command subscription (keep last 10): best_effort | reliable
