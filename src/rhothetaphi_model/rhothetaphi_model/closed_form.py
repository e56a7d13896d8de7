"""Closed-form Lagrange model of the RHOTHETAPHI arm: the paper's eqs. (12)-(13), with errata.

Generalised coordinates q = (x1, x2, x3) = (alpha1, alpha2, x3): azimuth about the vertical
base z axis, elevation about the azimuth body's horizontal x axis (0 = boom horizontal,
positive raises the boom), telescope extension with displacement l*x3 along the boom
u = (-sin a1 cos a2, cos a1 cos a2, sin a2).  Velocities (x4, x5, x6) = qd.

Kinetic energy 2T = sum_kl a^kl qd_k qd_l with the diagonal inertia matrix A (eq. 12, with the
READING-NOTES errata: cos^2 alpha2 in the second term of a^11):

    a^11 = a1^11 + a2^11 cos^2 a2 + a3^11 x3^2 cos^2 a2
    a^22 = a1^22 + a2^22 x3^2
    a^33 = a3^33

The Christoffel symbols of the first kind b^{l,jk} = 1/2 (d a_lj/dq_k + d a_lk/dq_j - d a_jk/dq_l)
that are not zero (and their j <-> k mirrors):

    b^{1,12} = -(a2^11 + a3^11 x3^2) sin a2 cos a2      b^{2,11} = -b^{1,12}
    b^{1,13} = a3^11 x3 cos^2 a2                         b^{3,11} = -b^{1,13}
    b^{2,23} = a2^22 x3                                  b^{3,22} = -b^{2,23}

so S = -coriolis with S_1 = -2 b^{1,12} x4 x5 - 2 b^{1,13} x4 x6,
S_2 = -b^{2,11} x4^2 - 2 b^{2,23} x5 x6 (errata: no factor 2 on the first term),
S_3 = b^{1,13} x4^2 + b^{2,23} x5^2.

Gravity (the paper gives none; the default of config/robots/rhothetaphi.yaml): bodies 1 and 2
balanced, the telescope a point mass m3 = a3^33 / l^2 at distance l*x3 from the gimbal centre,
g downwards, so U_g = m3 g l x3 sin a2 and dU_g/dq = (0, m3 g l x3 cos a2, m3 g l sin a2).

Equations of motion (eq. 4): A qdd + coriolis + gravity = tau, i.e. qdd = A^-1 (Q + S) with
Q = tau - dU_g/dq.  Everything is evaluated with Python floats (A is diagonal), which makes
this class the fast plant for RHOTHETAPHI.
"""

import math

import numpy as np

from .model_interface import frame_jacobians_by_calls
from .validation import body_index, read_only, unpack3

PI = math.pi
L_PRIME = 0.29  # m, the end point's distance beyond the telescope frame (the paper's l')
JOINT_NAMES = ("alpha1", "alpha2", "x3")
BODY_NAMES = ("azimuth", "elevation", "telescope")
JOINT_TYPES = ("revolute", "revolute", "prismatic")
LOWER_LIMITS = (-PI, -PI, 0.0)
UPPER_LIMITS = (PI, PI, 1.268)
# Limits shared with config/robots/rhothetaphi.yaml (tests check that both agree).
VELOCITY_LIMITS = (3.0, 3.0, 2.0)  # rad/s, rad/s, 1/s (l*x3 in m/s)
EFFORT_LIMITS = (60.0, 80.0, 80.0)  # N m, N m, N m per unit x3 (= N with l = 1 m)


class RhothetaphiClosedForm:
    """Eqs. (12)-(13) of the paper (with errata) plus the default gravity model.

    Same API as TreeRobot (docs/MODEL.md).  Coefficients default to the paper's section 5
    values in kg m^2; ``g`` is the magnitude of gravity along -z of the base frame.
    """

    n = 3
    joint_names = JOINT_NAMES
    body_names = BODY_NAMES
    frame_names = BODY_NAMES  # names point/point_jacobian accept (TreeRobot adds more)
    joint_types = JOINT_TYPES

    def __init__(
        self,
        a1_11: float = 0.068,
        a2_11: float = 0.636,
        a3_11: float = 0.772,
        a1_22: float = 0.650,
        a2_22: float = 0.772,
        a3_33: float = 0.772,
        l: float = 1.0,
        g: float = 9.81,
        l_prime: float = L_PRIME,
        lower_limits=LOWER_LIMITS,
        upper_limits=UPPER_LIMITS,
        velocity_limits=VELOCITY_LIMITS,
        effort_limits=EFFORT_LIMITS,
    ):
        coefficients = dict(
            a1_11=a1_11, a2_11=a2_11, a3_11=a3_11, a1_22=a1_22, a2_22=a2_22, a3_33=a3_33
        )
        for name, value in {**coefficients, "l": l, "g": g, "l_prime": l_prime}.items():
            if not math.isfinite(value):
                raise ValueError(f"RhothetaphiClosedForm: {name} must be finite, got {value}")
        for name, value in {**coefficients, "g": g}.items():
            if value < 0.0:
                raise ValueError(f"RhothetaphiClosedForm: {name} must be >= 0, got {value}")
        if a1_11 + a2_11 <= 0.0 or a1_22 <= 0.0 or a3_33 <= 0.0 or l <= 0.0:
            raise ValueError(
                "RhothetaphiClosedForm: A must be positive definite for every state: need "
                "a1_11 + a2_11 > 0, a1_22 > 0, a3_33 > 0 and l > 0"
            )
        self.a1_11, self.a2_11, self.a3_11 = float(a1_11), float(a2_11), float(a3_11)
        self.a1_22, self.a2_22, self.a3_33 = float(a1_22), float(a2_22), float(a3_33)
        self.l, self.g, self.l_prime = float(l), float(g), float(l_prime)
        self.telescope_mass = self.a3_33 / self.l**2  # m3 = a3^33 / l^2
        self._m3gl = self.telescope_mass * self.g * self.l
        self.gravity_vector = read_only([0.0, 0.0, -self.g])
        limits = {}
        for name, value in (
            ("lower_limits", lower_limits),
            ("upper_limits", upper_limits),
            ("velocity_limits", velocity_limits),
            ("effort_limits", effort_limits),
        ):
            try:
                array = np.array(value, dtype=float)
            except (TypeError, ValueError):
                array = np.full(1, np.nan)  # reported below
            if array.shape != (3,) or np.isnan(array).any():
                raise ValueError(f"RhothetaphiClosedForm: {name} must be 3 numbers, got {value}")
            limits[name] = read_only(array)
        if (limits["lower_limits"] > limits["upper_limits"]).any():
            raise ValueError("RhothetaphiClosedForm: lower_limits > upper_limits")
        if (limits["velocity_limits"] <= 0).any() or (limits["effort_limits"] <= 0).any():
            raise ValueError("RhothetaphiClosedForm: velocity and effort limits must be > 0")
        self.lower_limits = limits["lower_limits"]
        self.upper_limits = limits["upper_limits"]
        self.velocity_limits = limits["velocity_limits"]
        self.effort_limits = limits["effort_limits"]

    def __repr__(self) -> str:
        return f"RhothetaphiClosedForm(n=3, g={self.g}, l={self.l})"

    # -- the coefficients of eq. (12) -------------------------------------------------------
    def _diagonal(self, a2: float, x3: float) -> tuple:
        """(a^11, a^22, a^33) at alpha2 = a2, x3."""
        c2 = math.cos(a2)
        return (
            self.a1_11 + (self.a2_11 + self.a3_11 * x3 * x3) * c2 * c2,
            self.a1_22 + self.a2_22 * x3 * x3,
            self.a3_33,
        )

    def _christoffel_terms(self, a2: float, x3: float) -> tuple:
        """(b^{1,12}, b^{1,13}, b^{2,23}) of eq. (12)."""
        s2, c2 = math.sin(a2), math.cos(a2)
        return (
            -(self.a2_11 + self.a3_11 * x3 * x3) * s2 * c2,
            self.a3_11 * x3 * c2 * c2,
            self.a2_22 * x3,
        )

    # -- public API ----------------------------------------------------------------------------
    def inertia(self, q) -> np.ndarray:
        """A(q), the (3, 3) diagonal inertia matrix of eq. (12)."""
        _, a2, x3 = unpack3(q, "q")
        return np.diag(self._diagonal(a2, x3))

    def christoffel(self, q) -> np.ndarray:
        """b[l, j, k] = b^{l+1, j+1 k+1}, Christoffel symbols of the first kind, (3, 3, 3)."""
        _, a2, x3 = unpack3(q, "q")
        b112, b113, b223 = self._christoffel_terms(a2, x3)
        b = np.zeros((3, 3, 3))
        b[0, 0, 1] = b[0, 1, 0] = b112
        b[0, 0, 2] = b[0, 2, 0] = b113
        b[1, 0, 0] = -b112
        b[1, 1, 2] = b[1, 2, 1] = b223
        b[2, 0, 0] = -b113
        b[2, 1, 1] = -b223
        return b

    def _coriolis(self, a2, x3, x4, x5, x6) -> tuple:
        b112, b113, b223 = self._christoffel_terms(a2, x3)
        return (
            2.0 * x4 * (b112 * x5 + b113 * x6),
            -b112 * x4 * x4 + 2.0 * b223 * x5 * x6,
            -b113 * x4 * x4 - b223 * x5 * x5,
        )

    def coriolis(self, q, qd) -> np.ndarray:
        """sum_jk b[l, j, k] qd_j qd_k = -S (eq. 13), (3,)."""
        _, a2, x3 = unpack3(q, "q")
        x4, x5, x6 = unpack3(qd, "qd")
        return np.array(self._coriolis(a2, x3, x4, x5, x6))

    def gravity(self, q) -> np.ndarray:
        """dU_g/dq = (0, m3 g l x3 cos a2, m3 g l sin a2), (3,)."""
        _, a2, x3 = unpack3(q, "q")
        return np.array((0.0, self._m3gl * x3 * math.cos(a2), self._m3gl * math.sin(a2)))

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """qdd solving A qdd + coriolis + gravity = tau (eq. 4 with Q = tau - dU_g/dq)."""
        _, a2, x3 = unpack3(q, "q")
        x4, x5, x6 = unpack3(qd, "qd")
        t1, t2, t3 = unpack3(tau, "tau")
        s2, c2 = math.sin(a2), math.cos(a2)
        x3x3 = x3 * x3
        k1 = self.a2_11 + self.a3_11 * x3x3
        b112 = -k1 * s2 * c2
        b113 = self.a3_11 * x3 * c2 * c2
        b223 = self.a2_22 * x3
        m3gl = self._m3gl
        return np.array(
            (
                (t1 - 2.0 * x4 * (b112 * x5 + b113 * x6)) / (self.a1_11 + k1 * c2 * c2),
                (t2 + b112 * x4 * x4 - 2.0 * b223 * x5 * x6 - m3gl * x3 * c2)
                / (self.a1_22 + self.a2_22 * x3x3),
                (t3 + b113 * x4 * x4 + b223 * x5 * x5 - m3gl * s2) / self.a3_33,
            )
        )

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """tau = A qdd + coriolis + gravity, (3,)."""
        _, a2, x3 = unpack3(q, "q")
        x4, x5, x6 = unpack3(qd, "qd")
        y1, y2, y3 = unpack3(qdd, "qdd")
        d1, d2, d3 = self._diagonal(a2, x3)
        h1, h2, h3 = self._coriolis(a2, x3, x4, x5, x6)
        return np.array(
            (
                d1 * y1 + h1,
                d2 * y2 + h2 + self._m3gl * x3 * math.cos(a2),
                d3 * y3 + h3 + self._m3gl * math.sin(a2),
            )
        )

    def kinetic_energy(self, q, qd) -> float:
        """T = 1/2 qd^T A qd."""
        _, a2, x3 = unpack3(q, "q")
        x4, x5, x6 = unpack3(qd, "qd")
        d1, d2, d3 = self._diagonal(a2, x3)
        return 0.5 * (d1 * x4 * x4 + d2 * x5 * x5 + d3 * x6 * x6)

    def potential_energy(self, q) -> float:
        """U_g = m3 g l x3 sin a2 (zero at the gimbal centre's height)."""
        _, a2, x3 = unpack3(q, "q")
        return self._m3gl * x3 * math.sin(a2)

    # -- kinematics ------------------------------------------------------------------------
    # Plain floats throughout (no small numpy arrays: ~1 us instead of ~20 us per call).  The
    # body frames, R and origin in the base frame, with u = R e_y the boom direction:
    #   azimuth   R = Rz(a1)                origin 0
    #   elevation R = Rz(a1) Rx(a2)         origin 0
    #   telescope R = Rz(a1) Rx(a2)         origin l x3 u
    def _point_and_columns(self, q, body, offset) -> tuple:
        """(p, R e_y, c1, s1, index) of the point at ``offset`` on ``body``, as floats."""
        a1, a2, x3 = unpack3(q, "q")
        index = body_index(body, self.body_names)
        ox, oy, oz = unpack3(offset, "offset")
        s1, c1 = math.sin(a1), math.cos(a1)
        if index == 0:
            return ((c1 * ox - s1 * oy, s1 * ox + c1 * oy, oz), None, c1, s1, index)
        s2, c2 = math.sin(a2), math.cos(a2)
        u = (-s1 * c2, c1 * c2, s2)  # R e_y
        w = (s1 * s2, -c1 * s2, c2)  # R e_z
        along = oy + self.l * x3 if index == 2 else oy
        p = (
            c1 * ox + u[0] * along + w[0] * oz,
            s1 * ox + u[1] * along + w[1] * oz,
            u[2] * along + w[2] * oz,
        )
        return p, u, c1, s1, index

    def point(self, q, body, offset) -> np.ndarray:
        """Base-frame position of the point at ``offset`` (body frame) on ``body``, (3,)."""
        return np.array(self._point_and_columns(q, body, offset)[0])

    def point_jacobian(self, q, body, offset) -> np.ndarray:
        """d point / dq, (3, 3).  All rotation axes pass through the gimbal centre (origin):
        column 1 is e_z x p, column 2 (Rz(a1) e_x) x p, column 3 l u (telescope only)."""
        (px, py, pz), u, c1, s1, index = self._point_and_columns(q, body, offset)
        if index == 0:
            return np.array(((-py, 0.0, 0.0), (px, 0.0, 0.0), (0.0, 0.0, 0.0)))
        # (c1, s1, 0) x (px, py, pz) = (s1 pz, -c1 pz, c1 py - s1 px)
        j1 = (s1 * pz, -c1 * pz, c1 * py - s1 * px)
        if index == 1:
            return np.array(((-py, j1[0], 0.0), (px, j1[1], 0.0), (0.0, j1[2], 0.0)))
        lu = (self.l * u[0], self.l * u[1], self.l * u[2])
        return np.array(((-py, j1[0], lu[0]), (px, j1[1], lu[1]), (0.0, j1[2], lu[2])))

    def points(self, qs, body, offset) -> np.ndarray:
        """``point`` at many configurations: qs (B, 3) -> (B, 3)."""
        qs = np.asarray(qs, dtype=float).reshape(-1, 3)
        return np.array([self.point(q, body, offset) for q in qs]).reshape(-1, 3)

    def frame_transform(self, q, frame) -> np.ndarray:
        """4x4 placement of a body frame in the base frame: R (frame_rotation) and the
        frame's origin (point at offset 0)."""
        placement = np.eye(4)
        placement[:3, :3] = self.frame_rotation(q, frame)
        placement[:3, 3] = self.point(q, frame, (0.0, 0.0, 0.0))
        return placement

    def frame_rotation(self, q, frame) -> np.ndarray:
        """R of a body frame in the base frame: Rz(a1) (azimuth), Rz(a1) Rx(a2) (elevation,
        telescope)."""
        a1, a2, _ = unpack3(q, "q")
        index = body_index(frame, self.body_names)
        s1, c1 = math.sin(a1), math.cos(a1)
        if index == 0:
            return np.array(((c1, -s1, 0.0), (s1, c1, 0.0), (0.0, 0.0, 1.0)))
        s2, c2 = math.sin(a2), math.cos(a2)
        return np.array(((c1, -s1 * c2, s1 * s2), (s1, c1 * c2, -c1 * s2), (0.0, s2, c2)))

    def frame_angular_jacobian(self, q, frame) -> np.ndarray:
        """d omega / d qd, (3, 3): columns e_z, Rz(a1) e_x (not for the azimuth), 0."""
        a1, _, _ = unpack3(q, "q")
        index = body_index(frame, self.body_names)
        if index == 0:
            return np.array(((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)))
        s1, c1 = math.sin(a1), math.cos(a1)
        return np.array(((0.0, c1, 0.0), (0.0, s1, 0.0), (1.0, 0.0, 0.0)))

    def frame_jacobians(self, q, frames) -> tuple[list, list, np.ndarray]:
        """RobotModel.frame_jacobians (model_interface.frame_jacobians_by_calls)."""
        return frame_jacobians_by_calls(self, q, frames)


#: States (alpha1, alpha2, x3), (qd) where the closed form must match the description.
_CHECK_STATES = (
    ((0.3, -0.7, 0.2), (0.5, -1.0, 0.3)),
    ((-1.5707963267948966, 0.4, 1.1), (-0.2, 0.7, -0.4)),
)
_CHECK_TOLERANCE = 1e-9


def closed_form_difference(robot, closed_form) -> str:
    """What differs between the description `robot` and `closed_form` ('' if nothing):
    limits, inertia A(q), coriolis and gravity at a few states."""
    for name in ("lower_limits", "upper_limits", "velocity_limits", "effort_limits"):
        if not np.allclose(getattr(robot, name), getattr(closed_form, name), rtol=0, atol=1e-12):
            return f"{name} {np.asarray(getattr(robot, name)).tolist()}"
    for q, qd in _CHECK_STATES:
        q, qd = np.array(q), np.array(qd)
        for name, expected, got in (
            ("inertia", robot.inertia(q), closed_form.inertia(q)),
            ("coriolis", robot.coriolis(q, qd), closed_form.coriolis(q, qd)),
            ("gravity", robot.gravity(q), closed_form.gravity(q)),
        ):
            scale = max(1.0, float(np.abs(got).max()))
            if not np.allclose(expected, got, rtol=0, atol=_CHECK_TOLERANCE * scale):
                return f"{name} at q = {q.tolist()} is {np.asarray(expected).tolist()}"
    return ""


def paper_closed_form(robot):
    """RhothetaphiClosedForm() when `robot` is the paper's RHOTHETAPHI (same joints, limits,
    inertia, coriolis and gravity as closed_form_difference checks, and no frames but its
    bodies), else None: the same equations, several times cheaper to evaluate."""
    if isinstance(robot, RhothetaphiClosedForm):
        return robot
    closed_form = RhothetaphiClosedForm()
    if tuple(robot.joint_names) != tuple(closed_form.joint_names):
        return None
    frames = tuple(getattr(robot, "frame_names", ()))
    if set(frames[1:]) - set(closed_form.frame_names):  # frames[0]: the fixed root
        return None  # frames of its own (e.g. a URDF's tool link), which tasks may name
    return None if closed_form_difference(robot, closed_form) else closed_form
