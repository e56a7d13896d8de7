"""Constant 4x4 forms that turn one congruence T X T^T into a joint's s_j and a body's I_i.

Private helper of ``tree_robot``.  With T_i the 4x4 homogeneous placement of body i in the
base frame, two body-fixed 4x4 matrices transform the same way, X -> T_i X T_i^T:

* the joint screw, an antisymmetric Pluecker matrix
  L_j = [[-[lambda_j l_j a_j]x, -(1 - lambda_j) a_j], [(1 - lambda_j) a_j^T, 0]]
  (a_j the joint axis in body coordinates).  In the base frame
  T L T^T = [[-[m]x, -d], [d^T, 0]] holds the joint motion vector s_j = (d, m) =
  ((1 - lambda_j) z_j, (1 - lambda_j) o_j x z_j + lambda_j l_j z_j), z_j = R_j a_j;
* the pseudo-inertia J_i = integral of (r, 1)(r, 1)^T dm = [[Sigma, m c], [m c^T, m]]
  (Sigma = tr(I_c)/2 1 - I_c + m c c^T about the body origin).  In the base frame it gives the
  spatial inertia about O linearly: [[tr(Sigma) 1 - Sigma, [h]x], [-[h]x, m 1]], h = m c.

So one batched congruence and one constant ``readout`` matrix give s_j, I_i and I_i a_g
(a_g = (0, -g), the base acceleration that stands for gravity) and the 4x4 twist matrix
hat(s_j) = [[[d]x, m], [0, 0]] for all bodies at once.
"""

import numpy as np

EPSILON = np.zeros((3, 3, 3))  # Levi-Civita symbol
EPSILON[0, 1, 2] = EPSILON[1, 2, 0] = EPSILON[2, 0, 1] = 1.0
EPSILON[0, 2, 1] = EPSILON[2, 1, 0] = EPSILON[1, 0, 2] = -1.0

MOTION_SIZE = 6  # columns 0..5 of the readout: s_j
INERTIA_SIZE = 36  # columns 6..41: I_i (6x6, row major); columns 42..47: I_i a_g
HAT_START = MOTION_SIZE + INERTIA_SIZE + 6  # columns 48..63: hat(s_j)


def hat(twist) -> np.ndarray:
    """4x4 matrix of a twist (omega, v): [[[omega]x, v], [0, 0]], so d/dt T = hat(V) T."""
    matrix = np.zeros((4, 4))
    matrix[:3, :3] = skew(np.asarray(twist[:3], dtype=float)[None, :])[0]
    matrix[:3, 3] = twist[3:]
    return matrix


def skew(vectors: np.ndarray) -> np.ndarray:
    """[v]x for each row of an (n, 3) array, (n, 3, 3)."""
    return -np.einsum("ijk,nk->nij", EPSILON, vectors)


def screw_form(axis: np.ndarray, lam: float, length: float) -> np.ndarray:
    """Pluecker matrix L_j of joint j in body coordinates, (4, 4)."""
    form = np.zeros((4, 4))
    form[:3, :3] = -skew((lam * length * axis)[None, :])[0]
    form[:3, 3] = -(1.0 - lam) * axis
    form[3, :3] = (1.0 - lam) * axis
    return form


def pseudo_inertia(mass: float, com: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """J_i = [[Sigma, m c], [m c^T, m]] about the body origin, body axes, (4, 4)."""
    form = np.zeros((4, 4))
    form[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia + mass * np.outer(com, com)
    form[:3, 3] = form[3, :3] = mass * com
    form[3, 3] = mass
    return form


def readout(gravity: np.ndarray) -> np.ndarray:
    """(32, 64) map from flattened (T L T^T, T J T^T) to (s_j, I_i, I_i a_g, hat s_j)."""
    screw = np.zeros((4, 4, MOTION_SIZE))  # antisymmetric parts averaged
    for k in range(3):
        screw[3, k, k], screw[k, 3, k] = 0.5, -0.5  # d_k
    for k, (r, c) in enumerate(((1, 2), (2, 0), (0, 1))):
        screw[r, c, 3 + k], screw[c, r, 3 + k] = 0.5, -0.5  # m_k
    spatial = np.zeros((4, 4, 6, 6))  # symmetric parts averaged
    for r in range(3):
        for c in range(3):
            spatial[r, c, r, c] -= 0.5
            spatial[c, r, r, c] -= 0.5
        for k in range(3):
            spatial[k, k, r, r] += 1.0  # tr(Sigma)
    for k in range(3):
        half_skew = 0.5 * EPSILON[:, k, :]  # [h]x = sum_k h_k EPSILON[:, k, :]
        for h_entry in ((k, 3), (3, k)):
            spatial[h_entry][:3, 3:] += half_skew
            spatial[h_entry][3:, :3] -= half_skew
    spatial[3, 3, 3:, 3:] = np.eye(3)
    gravity_force = spatial[:, :, :, 3:] @ -np.asarray(gravity, dtype=float)  # I (0, -g)
    hats = np.array([hat(unit) for unit in np.eye(6)])  # (6, 4, 4), linear in the twist
    out = np.zeros((2, 16, HAT_START + 16))
    out[0, :, :MOTION_SIZE] = screw.reshape(16, MOTION_SIZE)
    out[1, :, MOTION_SIZE : MOTION_SIZE + INERTIA_SIZE] = spatial.reshape(16, INERTIA_SIZE)
    out[1, :, MOTION_SIZE + INERTIA_SIZE : HAT_START] = gravity_force.reshape(16, 6)
    out[0, :, HAT_START:] = out[0, :, :MOTION_SIZE] @ hats.reshape(6, 16)
    return out.reshape(32, -1)
