# RHOTHETAPHI, the gimballed telescopic arm of the paper's section 5, as a tree of rigid bodies.
#
# Schema (rhothetaphi robot description; loaded and validated by rhothetaphi_model.load_robot):
#   name: <str>                       robot name
#   gravity: [gx, gy, gz]             m/s^2, in the base (root) frame
#   bodies:                           list; joints are numbered in list order (joint i moves
#                                     body i); a body's parent may appear anywhere in the list
#     - name: <str>                   unique body name
#       parent: null                  exactly ONE body is the root: the fixed body E_0, which has
#                                     only `name` and `parent: null` (no joint, no inertia)
#     - name: <str>
#       parent: <body name>           the tree topology (the paper's E_ij); no cycles
#       joint:
#         name: <str>                 unique joint name
#         type: revolute | prismatic  the paper's lambda_i = 0 | 1
#         axis: [x, y, z]             joint axis in the body frame (normalised on load, != 0)
#         origin: [x, y, z]           m, body frame origin in the parent frame at q = 0
#         rpy: [r, p, y]              optional (default 0), rad, body frame orientation in the
#                                     parent frame at q = 0: R = Rz(y) Ry(p) Rx(r)
#         length: <l > 0>             prismatic only: normalisation l, displacement = l * q (m)
#         lower: <num>, upper: <num>  position limits in joint coordinate units (rad or q = d/l);
#                                     lower <= upper; -.inf / .inf allowed (no stop)
#         velocity: <num > 0>         velocity limit, rad/s or 1/s; .inf = none
#         effort: <num > 0>           effort limit, N m (revolute) or N m per unit q = l * N
#                                     (prismatic); .inf = none
#       mass: <num >= 0>              kg
#       com: [x, y, z]                m, centre of mass in the body frame
#       inertia: {ixx, iyy, izz, ixy, ixz, iyz}   kg m^2, about the centre of mass, body frame
#                                     axes (ixy, ixz, iyz optional, default 0); or a 3x3 list.
#                                     Must be symmetric PSD and obey the triangle inequality.
#   frames:                           optional list of named frames fixed on a body or the root:
#     - {name, parent: <body>, origin: [x, y, z], rpy: [r, p, y]}   (rpy optional); point tasks
#                                     may name them (URDF links merged by fixed joints are these)
#   Optional joint fields damping: <num >= 0>, friction: <num >= 0> (default 0) are kept as
#   robot.joint_damping / joint_friction (applied by the simulator, not in the model's
#   equations; this robot has none, so the paper's experiment is the bare plant).  Optional joint field
#   mimic: {joint: <leader>, multiplier: 1, offset: 0} couples q_i = multiplier q_leader + offset
#   (the model then has the independent joints only).  .urdf files are read too (docs/MODEL.md).
#   The motion of joint i: T_parent_body(q_i) = Trans(origin) Rot(rpy) M(q_i), with
#   M = rotation by q_i about axis (revolute) or translation by l q_i along axis (prismatic).
#   Usable magnitudes: lengths (origin, com, length) <= 1e4 m, mass <= 1e6 kg, inertia entries
#   <= 1e9, gravity <= 1e3, finite limits <= 1e6 (positions) / 1e12 (velocity, effort); A(q)
#   must be positive definite at q = 0 clamped into the ranges (docs/MODEL.md).
#
# Modelling choices (the paper gives inertia coefficients only, no masses or gravity data):
# - Base frame z up, gravity (0, 0, -9.81) m/s^2. The gimbal centre is the base origin.
# - Joint ranges: alpha1, alpha2 in [-pi, pi], x3 in [0, 1.268] (0.634 = "half deployed").
# - alpha1 (azimuth body): revolute about base z.  alpha2 (elevation body): revolute about the
#   azimuth body's x axis, 0 = boom horizontal, positive raises the boom; the boom is the
#   elevation body's +y axis, u = (-sin a1 cos a2, cos a1 cos a2, sin a2).
# - x3 (telescope body): prismatic along the boom, l = 1 m, so the telescope frame origin is at
#   l*x3*u.  The telescope is a point mass m3 = a3^33 / l^2 = 0.772 kg at its frame origin
#   (centre of mass at distance l*x3 from the gimbal centre) with zero rotational inertia, so
#   a3^11 = a2^22 = a3^33 = m3 l^2 = 0.772.  The end point (the task's y1) is the point
#   (0, l' = 0.29, 0) of the telescope: y1 = (l x3 + l') cos a1 cos a2.
# - Bodies 1 and 2 are balanced (centre of mass at the gimbal centre, on both axes), so only the
#   telescope feels gravity: U_g = m3 g l x3 sin a2.  Their masses (1.0 kg, 2.0 kg) are
#   arbitrary: a body whose centre of mass never moves contributes no energy through them.
# - Inertias reproducing eq. (12): with the elevation body's principal moments (Ixx, Iyy, Izz)
#   (x = elevation axis, y = boom):  a1^22 = Ixx = 0.650, a2^11 = Izz - Iyy = 0.636,
#   a1^11 = I1zz + Iyy = 0.068 with the azimuth body's I1zz = 0.050.  Chosen: elevation
#   (0.650, 0.018, 0.654), azimuth (0.030, 0.030, 0.050): both obey the triangle inequality.
# - Velocity limits 3 rad/s, 3 rad/s, 2 /s; effort limits 60 N m, 80 N m, 80 N (l = 1 m).
#   Engineering choices (the paper gives none), a few times above what the paper's run with
#   weights 10/10/50 needs (peaks of order 10-30), so they never clip it.
name: rhothetaphi
gravity: [0.0, 0.0, -9.81]
bodies:
  - name: base
    parent: null
  - name: azimuth
    parent: base
    joint:
      name: alpha1
      type: revolute
      axis: [0.0, 0.0, 1.0]
      origin: [0.0, 0.0, 0.0]
      rpy: [0.0, 0.0, 0.0]
      lower: -3.141592653589793
      upper: 3.141592653589793
      velocity: 3.0
      effort: 60.0
    mass: 1.0
    com: [0.0, 0.0, 0.0]
    inertia: {ixx: 0.030, iyy: 0.030, izz: 0.050, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: elevation
    parent: azimuth
    joint:
      name: alpha2
      type: revolute
      axis: [1.0, 0.0, 0.0]
      origin: [0.0, 0.0, 0.0]
      rpy: [0.0, 0.0, 0.0]
      lower: -3.141592653589793
      upper: 3.141592653589793
      velocity: 3.0
      effort: 80.0
    mass: 2.0
    com: [0.0, 0.0, 0.0]
    inertia: {ixx: 0.650, iyy: 0.018, izz: 0.654, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: telescope
    parent: elevation
    joint:
      name: x3
      type: prismatic
      axis: [0.0, 1.0, 0.0]
      origin: [0.0, 0.0, 0.0]
      rpy: [0.0, 0.0, 0.0]
      length: 1.0
      lower: 0.0
      upper: 1.268
      velocity: 2.0
      effort: 80.0
    mass: 0.772
    com: [0.0, 0.0, 0.0]
    inertia: {ixx: 0.0, iyy: 0.0, izz: 0.0, ixy: 0.0, ixz: 0.0, iyz: 0.0}
