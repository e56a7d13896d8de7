"""Generic Lagrange model of a tree of rigid bodies (paper section 3), vectorised over bodies.

Notation of the paper: bodies E_1..E_n hang from the fixed E_0; joint i moves body i; the
ancestor matrix E_ij = 1 if E_i is on the chain E_0 .. E_j or i = j (here ``E[j, i]`` = 1 if
joint j moves body i); lambda_i = 0 for a revolute joint (angle q_i), 1 for a prismatic one
(displacement l_i q_i, l_i the normalisation length).  The equations of motion are

    sum_i a^{il} qdd_i + sum_jk b^{l,jk} qd_j qd_k + dU_g/dq_l = tau_l        (eq. 2 with eq. 9)

with A = [a^{jk}] the inertia matrix of 2T = qd^T A qd (eq. 1), b^{l,jk} the Christoffel
symbols of the first kind and S_l = -sum_jk b^{l,jk} qd_j qd_k (eq. 4).

Method (exact, no augmented bodies; all quantities in the base frame, spatial vectors
(omega, v_O) referred to the base origin O):

1. Forward kinematics: the parent-to-body transforms of all joints are computed at once
   (Rodrigues for lambda_i = 0, translation l_i q_i along the axis for lambda_i = 1), then
   composed along the tree by pointer jumping: ceil(log2(depth)) batched 4x4 products instead
   of one product per body.
2. Joint motion vectors s_j = ((1 - lambda_j) z_j, (1 - lambda_j) o_j x z_j + lambda_j l_j z_j)
   (z_j: world joint axis, o_j: body origin), the world spatial inertias I_i at O, and the
   composite inertias I^c_j = sum_i E_ji I_i (one matrix product with E).
3. A: body i's spatial Jacobian has columns E_ji s_j, so
   a^{jk} = sum_i E_ji E_ki s_j^T I_i s_k = s_j^T I^c_k s_k when joint j is an ancestor of
   (or is) joint k, symmetric, and 0 for joints on different branches.
4. coriolis + gravity: a Newton-Euler pass written with E instead of loops: body velocities
   V = E^T (s qd), bias accelerations a_i = sum_j E_ji (V_j x s_j) qd_j - g_spatial, body
   forces f_i = I_i a_i + V_i x* I_i V_i, generalised forces s_j . sum_i E_ji f_i.
5. b^{l,jk}: the Newton-Euler velocity terms are a quadratic form in qd; polarising it
   (replacing qd_j qd_k by unit vectors e_j, e_k) gives, exactly,
   B[l,j,k] = E_jk s_l^T I^c_{lk} (s_j x s_k) - (s_j x s_l)^T I^c_{ljk} s_k with
   I^c_{lk}, I^c_{ljk} the inertia of the bodies moved by all of those joints, and
   b^{l,jk} = (B[l,j,k] + B[l,k,j]) / 2.  Then dA_lj/dq_k = b^{l,jk} + b^{j,lk}.
6. qdd = A^-1 (tau - coriolis - gravity) by LAPACK's Cholesky solver dposv (A is SPD).

The per-q kinematics of the last q is cached (keyed by its bytes); every returned array is new.
"""

import numpy as np
from scipy.linalg.lapack import dposv

from .description import RobotDescription, read_robot_description
from .validation import body_index, fast_vector, read_only

_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0
# Spatial cross products as bilinear tensors: (m1 x m2)_i = CROSS_MOTION[i, j, k] m1_j m2_k,
# (m x* f)_i = CROSS_FORCE[i, j, k] m_j f_k, with m = (omega, v) and f = (n, f).
CROSS_MOTION = np.zeros((6, 6, 6))
CROSS_MOTION[:3, :3, :3] = _EPS
CROSS_MOTION[3:, :3, 3:] = _EPS
CROSS_MOTION[3:, 3:, :3] = _EPS
CROSS_FORCE = np.zeros((6, 6, 6))
CROSS_FORCE[:3, :3, :3] = _EPS
CROSS_FORCE[:3, 3:, 3:] = _EPS
CROSS_FORCE[3:, :3, 3:] = _EPS
# a @ _SKEW_MAP -> [a]x flattened, a @ _MOTION_CROSS_MAP -> (a x .) as a flattened 6x6 matrix
_SKEW_MAP = np.ascontiguousarray(_EPS.transpose(1, 0, 2).reshape(3, 9))
_MOTION_CROSS_MAP = np.ascontiguousarray(CROSS_MOTION.transpose(1, 0, 2).reshape(6, 36))
_SWAP = np.array([3, 4, 5, 0, 1, 2])


def _skew(vectors: np.ndarray) -> np.ndarray:
    """[v]x for each row of an (n, 3) array."""
    return -np.einsum("ijk,nk->nij", _EPS, vectors)


def _body_spatial_inertia(mass: float, com: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """6x6 spatial inertia of a body about its frame origin, body axes."""
    c = _skew(com[None, :])[0]
    spatial = np.zeros((6, 6))
    spatial[:3, :3] = inertia - mass * c @ c
    spatial[:3, 3:] = mass * c
    spatial[3:, :3] = -mass * c
    spatial[3:, 3:] = mass * np.eye(3)
    return spatial


class _Kinematics:
    """Per-q quantities (internal; never handed to callers)."""

    __slots__ = ("rotation", "origin", "motion", "inertia", "composite")

    def __init__(self, rotation, origin, motion, inertia, composite):
        self.rotation = rotation  # (n, 3, 3) body frames in the base frame
        self.origin = origin  # (n, 3) body frame origins o_i
        self.motion = motion  # (n, 6) joint motion vectors s_j
        self.inertia = inertia  # (n, 6, 6) spatial inertias I_i at O, base axes
        self.composite = composite  # (n, 6, 6) I^c_j = sum_i E_ji I_i


class TreeRobot:
    """Lagrange model of a tree of rigid bodies built from a validated RobotDescription."""

    def __init__(self, description: RobotDescription):
        bodies = description.bodies
        n = len(bodies)
        self.description = description
        self.name = description.name
        self.n = n
        self.joint_names = tuple(b.joint_name for b in bodies)
        self.body_names = tuple(b.name for b in bodies)
        self.joint_types = tuple(b.joint_type for b in bodies)
        self.lower_limits = read_only([b.lower for b in bodies])
        self.upper_limits = read_only([b.upper for b in bodies])
        self.velocity_limits = read_only([b.velocity for b in bodies])
        self.effort_limits = read_only([b.effort for b in bodies])
        self.gravity_vector = read_only(description.gravity)
        self.lengths = read_only([b.length for b in bodies])  # l_i (1 for revolute joints)
        prismatic = np.array([b.joint_type == "prismatic" for b in bodies], dtype=float)
        self.lambdas = read_only(prismatic)  # the paper's lambda_i
        revolute = 1.0 - prismatic

        parent = np.array([b.parent for b in bodies], dtype=int)
        ancestors = np.zeros((n, n))  # E[j, i] = 1 if joint j moves body i
        depth = np.zeros(n, dtype=int)
        for i in range(n):
            j = i
            while j >= 0:
                ancestors[j, i] = 1.0
                depth[i] += 1
                j = parent[j]
        self.ancestors = read_only(ancestors)
        self._E = np.ascontiguousarray(ancestors)
        self._Et = np.ascontiguousarray(ancestors.T)
        # [E^T | 1]: one product adds the base acceleration to every body
        self._Et_base = np.ascontiguousarray(np.concatenate([ancestors.T, np.ones((n, 1))], 1))
        self._E_strict = self._E - np.eye(n)
        self._eye = np.eye(n)

        # pointer-jumping schedule on slots (0 = E_0, i + 1 = body i)
        jump = np.concatenate([[0], parent + 1])
        self._jumps = []
        cover = 1
        while cover < depth.max():
            self._jumps.append(jump)
            jump = jump[jump]
            cover *= 2

        axes = np.array([b.axis for b in bodies])
        self._axes = axes
        self._revolute_col = revolute[:, None]
        self._slide = (prismatic * self.lengths)[:, None]  # lambda_i l_i
        # Parent-to-body transform, flattened: T_i(q_i) = C0 + sin q_i C1 + (1 - cos q_i) C2
        # + q_i C3 (Rodrigues for revolute joints, l_i q_i along the axis for prismatic ones);
        # slot 0 is E_0 (identity).
        skew = _skew(axes) * revolute[:, None, None]
        place = np.zeros((n, 4, 4))
        place[:, :3, :3] = [b.rotation for b in bodies]
        place[:, :3, 3] = [b.origin for b in bodies]
        place[:, 3, 3] = 1.0
        basis = np.zeros((n + 1, 4, 4, 4))
        basis[0, 0] = np.eye(4)
        basis[1:, 0] = place
        basis[1:, 1, :3, :3] = place[:, :3, :3] @ skew
        basis[1:, 2, :3, :3] = place[:, :3, :3] @ skew @ skew
        basis[1:, 3, :3, 3] = np.einsum("nij,nj->ni", place[:, :3, :3], axes) * self._slide
        self._transform_basis = np.ascontiguousarray(basis.reshape(n + 1, 4, 16))
        coefficients = np.zeros((n + 1, 1, 4))
        coefficients[:, 0, 0] = 1.0
        self._coefficients = coefficients
        # joint motion vector in body coordinates, in the order (v, omega) that the force
        # transform X_f = [[R, [o]x R], [0, R]] maps to the base frame's (v_O, omega) order
        local_motion = np.concatenate([axes * self._slide, axes * revolute[:, None]], axis=1)
        self._local_motion = local_motion[:, :, None]
        self._body_inertia = np.array(
            [_body_spatial_inertia(b.mass, b.com, b.inertia) for b in bodies]
        )
        self._masses = np.array([b.mass for b in bodies])
        self._coms = np.array([b.com for b in bodies])
        self._gravity_acceleration = np.concatenate([np.zeros(3), -description.gravity])
        self._cache_key = None
        self._cache = None

    def __repr__(self) -> str:
        return f"TreeRobot({self.name!r}, n={self.n}, joints={list(self.joint_names)})"

    # -- kinematics -----------------------------------------------------------------------
    def _kinematics(self, q: np.ndarray) -> _Kinematics:
        key = q.tobytes()
        if key == self._cache_key:
            return self._cache
        n = self.n
        coefficients = self._coefficients.copy()
        coefficients[1:, 0, 1] = np.sin(q)
        coefficients[1:, 0, 2] = 1.0 - np.cos(q)
        coefficients[1:, 0, 3] = q
        transform = (coefficients @ self._transform_basis).reshape(n + 1, 4, 4)
        for jump in self._jumps:  # compose along the tree: T_i <- T_jump(i) T_i
            transform = transform[jump] @ transform
        rotation = transform[1:, :3, :3]
        origin = transform[1:, :3, 3]
        force_transform = np.zeros((n, 6, 6))
        force_transform[:, :3, :3] = rotation
        force_transform[:, 3:, 3:] = rotation
        force_transform[:, :3, 3:] = (origin @ _SKEW_MAP).reshape(n, 3, 3) @ rotation
        motion = (force_transform @ self._local_motion)[:, _SWAP, 0]
        inertia = force_transform @ self._body_inertia @ force_transform.transpose(0, 2, 1)
        composite = self._E.dot(inertia.reshape(n, 36)).reshape(n, 6, 6)
        kinematics = _Kinematics(rotation, origin, motion, inertia, composite)
        self._cache_key, self._cache = key, kinematics
        return kinematics

    def _q(self, q):
        return fast_vector(q, self.n, "q")

    def point(self, q, body, offset) -> np.ndarray:
        """Base-frame position of the point at ``offset`` (body frame) on ``body``, (3,)."""
        kinematics = self._kinematics(self._q(q))
        i = body_index(body, self.body_names)
        offset = fast_vector(offset, 3, "offset")
        return kinematics.origin[i] + kinematics.rotation[i] @ offset

    def point_jacobian(self, q, body, offset) -> np.ndarray:
        """d point / dq, (3, n): column j = E_ji (omega_j x point + v_j) from s_j."""
        kinematics = self._kinematics(self._q(q))
        i = body_index(body, self.body_names)
        offset = fast_vector(offset, 3, "offset")
        point = kinematics.origin[i] + kinematics.rotation[i] @ offset
        motion = kinematics.motion
        columns = np.cross(motion[:, :3], point) + motion[:, 3:]
        return (columns * self._E[:, i : i + 1]).T

    # -- dynamics --------------------------------------------------------------------------
    def _inertia(self, kinematics: _Kinematics) -> np.ndarray:
        motion = kinematics.motion
        momentum = kinematics.composite @ motion[:, :, None]  # I^c_k s_k
        products = motion.dot(momentum[:, :, 0].T)  # [j, k] = s_j . I^c_k s_k
        upper = products * self._E_strict
        return upper + upper.T + products * self._eye

    def _bias(self, kinematics: _Kinematics, qd: np.ndarray, base_acceleration) -> np.ndarray:
        """Newton-Euler generalised forces with qdd = 0 (coriolis, plus gravity if given)."""
        n, motion, inertia = self.n, kinematics.motion, kinematics.inertia
        velocity = self._Et.dot(motion * qd[:, None])  # V_i = sum_j E_ji s_j qd_j
        cross = velocity.dot(_MOTION_CROSS_MAP).reshape(n, 6, 6)  # (V_i x .)
        motion_rate = (cross @ motion[:, :, None])[:, :, 0]  # V_j x s_j
        both = np.empty((n, 6, 2))
        if base_acceleration is None:
            both[:, :, 0] = self._Et.dot(motion_rate * qd[:, None])
        else:
            terms = np.empty((n + 1, 6))
            np.multiply(motion_rate, qd[:, None], out=terms[:n])
            terms[n] = base_acceleration
            both[:, :, 0] = self._Et_base.dot(terms)
        both[:, :, 1] = velocity
        products = inertia @ both  # (I_i a_i, I_i V_i)
        # f_i = I_i a_i + V_i x* I_i V_i, with (V x*) = -(V x)^T
        force = products[:, :, 0] - (cross.transpose(0, 2, 1) @ products[:, :, 1:])[:, :, 0]
        return (motion * self._E.dot(force)).sum(axis=1)

    def inertia(self, q) -> np.ndarray:
        """A(q), (n, n), symmetric positive definite (for bodies with positive inertia)."""
        return self._inertia(self._kinematics(self._q(q)))

    def coriolis(self, q, qd) -> np.ndarray:
        """sum_jk b^{l,jk} qd_j qd_k = -S, (n,)."""
        kinematics = self._kinematics(self._q(q))
        return self._bias(kinematics, fast_vector(qd, self.n, "qd"), None)

    def gravity(self, q) -> np.ndarray:
        """dU_g/dq = -sum_i m_i g . d c_i / dq, (n,)."""
        kinematics = self._kinematics(self._q(q))
        force = kinematics.inertia[:, :, 3:].dot(self._gravity_acceleration[3:])  # I_i (0, -g)
        return (kinematics.motion * self._E.dot(force)).sum(axis=1)

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """qdd solving A qdd + coriolis + gravity = tau."""
        kinematics = self._kinematics(self._q(q))
        qd = fast_vector(qd, self.n, "qd")
        tau = fast_vector(tau, self.n, "tau")
        bias = self._bias(kinematics, qd, self._gravity_acceleration)
        _, qdd, info = dposv(self._inertia(kinematics), tau - bias)
        if info != 0:
            raise np.linalg.LinAlgError(
                f"{self.name}: inertia matrix A is not positive definite at q = {q.tolist()}"
            )
        return qdd

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """tau = A qdd + coriolis + gravity."""
        kinematics = self._kinematics(self._q(q))
        qd = fast_vector(qd, self.n, "qd")
        qdd = fast_vector(qdd, self.n, "qdd")
        bias = self._bias(kinematics, qd, self._gravity_acceleration)
        return self._inertia(kinematics) @ qdd + bias

    def christoffel(self, q) -> np.ndarray:
        """b[l, j, k] = b^{l,jk} = 1/2 (dA_lj/dq_k + dA_lk/dq_j - dA_jk/dq_l), (n, n, n)."""
        kinematics = self._kinematics(self._q(q))
        s, inertia, E = kinematics.motion, kinematics.inertia, self._E
        crosses = np.einsum("xyz,jy,kz->jkx", CROSS_MOTION, s, s)  # [j, k] = s_j x s_k
        inertia_s = np.einsum("ixy,ly->ilx", inertia, s)  # [i, l] = I_i s_l
        # first term: E_jk sum_i E_li E_ki (I_i s_l) . (s_j x s_k)
        shared = np.einsum("li,ki,ilx->lkx", E, E, inertia_s)
        first = np.einsum("lkx,jkx->ljk", shared, crosses) * E[None, :, :]
        # second term: - sum_i E_li E_ji E_ki (s_j x s_l) . (I_i s_k)
        triple = np.einsum("li,ji,ki->ijlk", E, E, E)
        second = -np.einsum("ijlk,jlx,ikx->ljk", triple, crosses, inertia_s, optimize=True)
        polarised = first + second
        return 0.5 * (polarised + polarised.transpose(0, 2, 1))

    def inertia_derivative(self, q) -> np.ndarray:
        """dA[l, j, k] = d A_lj / d q_k = b^{l,jk} + b^{j,lk}, (n, n, n)."""
        b = self.christoffel(q)
        return b + b.transpose(1, 0, 2)

    def kinetic_energy(self, q, qd) -> float:
        """T = 1/2 qd^T A qd."""
        qd = fast_vector(qd, self.n, "qd")
        return 0.5 * float(qd @ self.inertia(q) @ qd)

    def potential_energy(self, q) -> float:
        """U_g = -sum_i m_i g . c_i (zero with every centre of mass at the base origin)."""
        kinematics = self._kinematics(self._q(q))
        centres = kinematics.origin + np.einsum("nij,nj->ni", kinematics.rotation, self._coms)
        return -float(self._masses @ (centres @ self.gravity_vector))


def load_robot(path) -> TreeRobot:
    """Read, validate and build the TreeRobot of a YAML description (schema: docs/MODEL.md)."""
    return TreeRobot(read_robot_description(path))
