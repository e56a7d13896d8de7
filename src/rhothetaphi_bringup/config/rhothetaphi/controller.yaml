# Controller parameters of RHOTHETAPHI's reach study (`study reach --robot rhothetaphi`;
# docs/CONTROL.md, "Reaching any pose"; issue 16).  The paper's tasks and goals (config/
# controller.yaml, `make demo`), with two changes the study measured:
# - task_mode prioritized: y1 first, alpha2 and x3 in its null space.  With the paper's
#   weighted sum a goal y1^f near the plane's reach at alpha2 = pi/4, x3 = 0.634 (alpha1 near 0
#   or pi, where dy1/dalpha1 = 0) is reached only by alpha1, on a quartic potential: 14 of 20
#   random goals reached in 10 s; prioritized, y1 also moves x3 and alpha2, then z returns to
#   Z^f as far as the null space allows.
# - weights from natural frequencies (rhothetaphi_control.tuning.frequency_weights):
#   omega = 12 rad/s for y1, 8 rad/s for alpha2 and x3, instead of the paper's experiment's
#   ~4 rad/s (alpha1 = 10, beta = 10, 50): settling within 10 s for every goal.
# Measured (seed 1, 20 goals, 10 s): paper's file 70 %, prioritized 85 %, this file 100 %
# (median time to 1 mm 1.39 s).
controller:
  ros__parameters:
    robot_description_file: ""          # "" = rhothetaphi_model's config/robots/rhothetaphi.yaml
    y_tasks: ["point telescope y 0.0 0.29 0.0"]
    z_tasks: ["joint alpha2", "joint x3"]
    y_goal: [0.5]                       # y1^f, m (the study replaces it per target)
    z_goal: [0.7853981633974483, 0.634] # z1^f = pi/4 rad, z2^f = 0.634 m
    y_weights: [81.5]                   # J/m^2: omega 12 rad/s
    z_weights: [29.8, 24.7]             # J/rad^2, J/m^2: omega 8 rad/s
    task_mode: "prioritized"
    gravity_compensation: true
    damping:
      mode: "critical"
      zeta: 1.0
      floor_ratio: 0.1
      floor_frequency: 0.1
    control_rate: 500.0                 # Hz; 1/(control_rate dt) must be a whole number
    convergence_tolerance: 1.0e-4
