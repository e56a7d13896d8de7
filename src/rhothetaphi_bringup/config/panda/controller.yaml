# Controller node parameters of the Panda pose demo (`make demo ROBOT=panda`; ros2 run
# rhothetaphi_control controller --ros-args --params-file
# src/rhothetaphi_bringup/config/panda/controller.yaml) and the offline loop's --params.
# Measured best for reaching random poses (docs/CONTROL.md, "Reach study"; issue 16): the goal
# configuration as the joints' posture (goal_posture 'ik'), weighted sum, weights from natural
# frequencies (rhothetaphi_control.tuning.frequency_weights: 8 rad/s for the tool point and
# orientation, 16 rad/s for every joint's posture, the posture the stiffer), critical damping,
# gravity compensated.  With beta = 20 J/rad^2 on every joint (and 200 J/m^2, 20 J/rad^2 on
# the pose) 95 of the first 108 poses of seed 2026 were reached, the misses joints resting on
# stops and minima of U where the orientation term (94 rad/s on the wrist) outweighed the
# posture; with these weights 12 of those 13 (and the 13th with more IK restarts).
controller:
  ros__parameters:
    # The Franka Panda of the example-robot-data PyPI package (requirements.txt), resolved at
    # run time from its share folder (rhothetaphi_ros.robot_description.resolve_robot_file).
    robot_description_file: "package://example-robot-data/robots/panda_description/urdf/panda.urdf"
    # Goal: the pose of the tool centre point, position x, y, z (m, base frame) then
    # orientation roll, pitch, yaw (rad): the pose the TCP has at
    # q = [0.5, -0.3, 0.2, -2.0, 0.1, 1.9, 0.5] (fingers 0.02 m), so it is reachable.
    y_tasks: ["point panda_hand_tcp x", "point panda_hand_tcp y", "point panda_hand_tcp z",
              "orientation panda_hand_tcp x", "orientation panda_hand_tcp y",
              "orientation panda_hand_tcp z"]
    y_goal: [0.3727, 0.3433, 0.4996, 3.1256, -0.1979, 0.9609]
    y_weights: [30.2245, 30.2245, 30.2245, 0.1453, 0.1453, 0.1453]   # J/m^2, J/rad^2
    # Secondary: every joint towards the goal configuration q* (goal_posture 'ik' replaces
    # z_goal, here the middle of the ranges, by the bounded IK solution nearest the arm's q).
    z_tasks: ["joint panda_joint1", "joint panda_joint2", "joint panda_joint3",
              "joint panda_joint4", "joint panda_joint5", "joint panda_joint6",
              "joint panda_joint7", "joint panda_finger_joint1"]
    z_goal: [0.0, 0.0, 0.0, -1.5708, 0.0, 1.8675, 0.0, 0.02]   # rad (fingers m)
    z_weights: [23.1759, 73.3671, 12.36, 30.691, 3.1003, 4.4422, 0.7461, 3.84]   # J/rad^2 (fingers J/m^2)
    goal_posture: "ik"                  # Z^f = q*: V's minimum 0 where pose and posture meet
    task_mode: "weighted_sum"           # eq. (8) as the paper has it
    gravity_compensation: true
    damping:
      mode: "critical"
      zeta: 1.0
      floor_ratio: 0.1
      floor_frequency: 0.1
    control_rate: 500.0                 # Hz; 1/(control_rate dt) must be a whole number
    convergence_tolerance: 1.0e-4
