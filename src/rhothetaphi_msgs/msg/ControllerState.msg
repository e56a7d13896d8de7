# State of the rhothetaphi potential-field controller at one control step.
# Symbols follow the paper (Y goal variables, Z secondary variables, V potential,
# T kinetic energy, Q_p potential forces, Q_d damping forces).

# Stamp of the joint state this step answered (simulation time when use_sim_time).
std_msgs/Header header

# Joint names, in the order of every per-joint array below.
string[] joint_names

# Goal variables y_j = f_j(q) (unit of each task variable: m for point coordinates,
# rad or m for joint coordinates, the joint's unit for limit margins).
float64[] y
# Goal values Y^f, same units as y.
float64[] y_goal
# Secondary variables z_k = h_k(q), same unit convention as y.
float64[] z
# Constraint values Z^f that z should approach, same units as z.
float64[] z_goal

# Potential V(y, z) of eq. (8), in J (weights in J per unit^2 of the task variable).
float64 potential
# Kinetic energy T = 1/2 qd^T A(q) qd, in J.
float64 kinetic_energy

# Total joint effort commanded, after effort-limit clamping (N m revolute, N prismatic
# scaled by the normalisation length l: generalised force conjugate to the joint coordinate).
float64[] effort
# Potential part Q_p = -dU/dq (eq. 10), same units as effort, before clamping.
float64[] effort_potential
# Damping part Q_d = -D(q) qd, same units as effort, before clamping.
float64[] effort_damping
# Gravity compensation dU_g/dq, same units as effort, before clamping.
float64[] effort_gravity

# True when y, z have settled at their equilibrium (errors and velocities below tolerance).
bool converged
