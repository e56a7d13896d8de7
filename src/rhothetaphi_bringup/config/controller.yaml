# Controller node parameters (ros2 run rhothetaphi_control controller --ros-args --params-file
# src/rhothetaphi_bringup/config/controller.yaml) and the offline loop's --params:
# the paper's §5 experiment.
# Names, types and defaults: rhothetaphi_control/parameters.py (PARAMETER_DESCRIPTIONS);
# task grammar: rhothetaphi_control/tasks.py; method and study: docs/CONTROL.md.
controller:
  ros__parameters:
    robot_description_file: ""          # "" = rhothetaphi_model's config/robots/rhothetaphi.yaml
    # or robot_description: URDF text, as robot_state_publisher takes it (not both)
    # robot_description_source: "topic" waits for the URDF on /robot_description instead
    # Goal variable y1 = (l x3 + l') cos a1 cos a2: the end point's base-frame y coordinate
    # (the telescope frame's origin is at l*x3 on the boom, the end point l' = 0.29 m beyond).
    y_tasks: ["point telescope y 0.0 0.29 0.0"]
    # Secondary variables z1 = alpha2 (x2), z2 = x3.
    z_tasks: ["joint alpha2", "joint x3"]
    y_goal: [0.5]                       # y1^f, m
    z_goal: [0.7853981633974483, 0.634] # z1^f = pi/4 rad, z2^f = 0.634 (half deployed)
    y_weights: [10.0]                   # alpha1 of eq. (11)
    z_weights: [10.0, 50.0]             # beta1, beta2
    task_mode: "weighted_sum"           # the paper's eq. (8); or "prioritized"
    gravity_compensation: true          # the paper's -U_p
    damping:
      mode: "critical"                  # or "diagonal" (uses gains)
      zeta: 1.0
      gains: [4.0, 5.6, 4.0]            # diagonal mode only (grid-search best, docs/CONTROL.md)
      floor_ratio: 0.1
      floor_frequency: 0.1
    control_rate: 500.0                 # Hz; 1/(control_rate dt) must be a whole number
    convergence_tolerance: 1.0e-4
    # Node parameters (docs/NODES.md) keep their defaults: realtime_priority 50 (SCHED_FIFO,
    # 0 = normal scheduling), lock_memory true, state_timeout 0.1 s, loop_qos best_effort.
