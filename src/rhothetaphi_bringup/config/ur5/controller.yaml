# Controller node parameters for the Universal Robots UR5 of the example-robot-data PyPI
# package (6 revolute joints: no redundancy for a pose), built like config/panda/: the pose of
# the tool frame tool0, the goal configuration as the joints' posture (goal_posture 'ik',
# docs/CONTROL.md "Reaching any pose"), weights from natural frequencies (tuning.py: 8 rad/s
# for the tool point and orientation, 16 rad/s for every joint's posture; 200 of 200 random
# poses and 200 of 200 positions of seed 2026 in 10 s, docs/CONTROL.md "Reach study"),
# critical damping, gravity compensated.
#   python -m rhothetaphi_bringup.offline --params src/rhothetaphi_bringup/config/ur5/controller.yaml \
#       --sim-params src/rhothetaphi_bringup/config/ur5/simulator.yaml --duration 10
controller:
  ros__parameters:
    robot_description_file: "package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
    # Goal: the pose of tool0, x, y, z (m, base frame) then roll, pitch, yaw (rad): the pose
    # at q = [0.5, -1.2, 1.4, -1.8, -1.2, 0.3], so it is reachable.
    y_tasks: ["point tool0 x", "point tool0 y", "point tool0 z",
              "orientation tool0 x", "orientation tool0 y", "orientation tool0 z"]
    y_goal: [0.4909, 0.4265, 0.3334, 3.0568, 0.3625, -1.3809]
    y_weights: [108.5304, 108.5304, 108.5304, 0.3896, 0.3896, 0.3896]   # J/m^2, J/rad^2
    # Secondary: every joint towards the goal configuration (goal_posture 'ik' sets z_goal).
    z_tasks: ["joint shoulder_pan_joint", "joint shoulder_lift_joint", "joint elbow_joint",
              "joint wrist_1_joint", "joint wrist_2_joint", "joint wrist_3_joint"]
    z_goal: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # rad, replaced by the goal configuration
    z_weights: [146.8235, 165.0604, 40.456, 20.0616, 28.2197, 2.1155]   # J/rad^2
    goal_posture: "ik"
    task_mode: "weighted_sum"
    gravity_compensation: true
    damping:
      mode: "critical"
      zeta: 1.0
      floor_ratio: 0.1
      floor_frequency: 0.1
    control_rate: 500.0
    convergence_tolerance: 1.0e-4
