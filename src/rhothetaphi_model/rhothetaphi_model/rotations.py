"""Rotations for orientation tasks: the SO(3) log map and the inverse of its right Jacobian.

For a rotation E = exp([e]x) with angle theta = |e| in [0, pi]:

    log(E) = e = theta n,  n the unit axis                           (rad)
    d/dt log(E) = Jr^-1(e) w   when  dE/dt = E [w]x  (w in E's own, body, axes)
    Jr^-1(e) = I + 1/2 [e]x + c(theta) [e]x^2,
    c(theta) = (1 - (theta/2) cot(theta/2)) / theta^2  (-> 1/12 at 0, 1/pi^2 at pi)

log is smooth for theta < pi and jumps at theta = pi (e and -e are the same rotation there);
Jr^-1 is finite on [0, pi].  Jr^-1(e)^T e = e, so the gradient of |e|^2 / 2 is Jr^-T e = e in
body axes: an equally weighted orientation potential pulls along the error axis.
"""

import math

import numpy as np

from .description import matrix_rpy, rpy_matrix

__all__ = ["log_rotation", "right_jacobian_inverse", "rpy_matrix", "matrix_rpy", "skew3"]

_SMALL = 1e-4  # rad: below this the series of theta / sin theta and c(theta) are exact to 1e-17


def skew3(v) -> np.ndarray:
    """[v]x, the 3x3 matrix with [v]x u = v x u."""
    x, y, z = v
    return np.array(((0.0, -z, y), (z, 0.0, -x), (-y, x, 0.0)))


def log_rotation(rotation) -> np.ndarray:
    """e = theta n with exp([e]x) = rotation, theta in [0, pi] (rad, (3,)).

    theta = atan2(|v|, (tr E - 1) / 2) with v = vee(E - E^T) / 2 = sin(theta) n, accurate at
    every angle; near pi the axis comes from the symmetric part (E + E^T)/2 - cos(theta) I =
    (1 - cos theta) n n^T, its sign from v.
    """
    # plain floats: one array call (a 3x3 in numpy calls costs ~10x this)
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = np.asarray(rotation, dtype=float).tolist()
    vx, vy, vz = 0.5 * (r21 - r12), 0.5 * (r02 - r20), 0.5 * (r10 - r01)
    c = 0.5 * (r00 + r11 + r22 - 1.0)
    s = math.sqrt(vx * vx + vy * vy + vz * vz)
    theta = math.atan2(s, c)
    if c > 0.0:  # theta < pi/2: v / sin(theta) is well conditioned
        scale = 1.0 + theta * theta / 6.0 if theta < _SMALL else theta / s
        return np.array((scale * vx, scale * vy, scale * vz))
    # the symmetric part (E + E^T)/2 - c I = (1 - c) n n^T: its largest diagonal entry's column
    symmetric = (
        (r00 - c, 0.5 * (r01 + r10), 0.5 * (r02 + r20)),
        (0.5 * (r10 + r01), r11 - c, 0.5 * (r12 + r21)),
        (0.5 * (r20 + r02), 0.5 * (r21 + r12), r22 - c),
    )
    diagonal = (symmetric[0][0], symmetric[1][1], symmetric[2][2])
    k = diagonal.index(max(diagonal))
    norm = math.sqrt(diagonal[k] * (1.0 - c))
    ax, ay, az = symmetric[0][k] / norm, symmetric[1][k] / norm, symmetric[2][k] / norm
    if ax * vx + ay * vy + az * vz < 0.0:
        ax, ay, az = -ax, -ay, -az
    return np.array((theta * ax, theta * ay, theta * az))


def right_jacobian_inverse(e) -> np.ndarray:
    """Jr^-1(e) = I + 1/2 [e]x + c(theta) [e]x^2 (module docstring), (3, 3)."""
    x, y, z = np.asarray(e, dtype=float).tolist()
    theta2 = x * x + y * y + z * z
    theta = math.sqrt(theta2)
    if theta < _SMALL:
        c = 1.0 / 12.0 + theta2 / 720.0
    else:
        half = 0.5 * theta
        c = (1.0 - half * math.cos(half) / math.sin(half)) / theta2
    # [e]x^2 = e e^T - theta^2 I: plain floats (one array call, ~10x cheaper than matmuls)
    d = 1.0 - c * theta2
    cxy, cxz, cyz = c * x * y, c * x * z, c * y * z
    return np.array(
        (
            (d + c * x * x, cxy - 0.5 * z, cxz + 0.5 * y),
            (cxy + 0.5 * z, d + c * y * y, cyz - 0.5 * x),
            (cxz - 0.5 * y, cyz + 0.5 * x, d + c * z * z),
        )
    )
