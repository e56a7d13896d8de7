"""The RobotModel of a description computed by Pinocchio's algorithms (optional backend).

``PinocchioRobot(description)`` builds a ``pinocchio.Model`` from OUR loaded description
(rhothetaphi_model.description.RobotDescription), never by re-reading a URDF with Pinocchio's
parser: its bodies (fixed joints already merged, our body and frame names), joint order,
limits, effort limits, joint damping / friction and mimic couplings are those of the native
model (``build_robot(description)``: TreeRobot or CoupledRobot), which it keeps as
``self.native`` and copies them from, so they agree by construction.

Coordinates.  Ours: q_i (a revolute joint's angle, or a prismatic joint's q_i with
displacement l_i q_i, the paper's lambda_i = 1 normalisation), the independent joints only;
Pinocchio's: one joint per body of the whole tree, added depth first (its CRBA needs every
subtree's joints contiguous), coordinate = angle or displacement.  Both are related by one
constant affine map

    q_pin = K q + c,   qd_pin = K qd,   K = P D G,  c = P D b                       (1)

with q_full = G q + b the mimic couplings (coupled.py; G = 1, b = 0 without mimic joints),
D = diag(l_i) and P the depth-first permutation.  Since K and c are constant the Lagrangian
is T = 1/2 qd^T (K^T A_pin K) qd, U(K q + c), so (as for CoupledRobot)

    A(q) = K^T A_pin(q_pin) K                  (pin.crba, upper triangle mirrored)
    coriolis(q, qd) = K^T rnea_0(q_pin, K qd, 0)   (the model without gravity)
    gravity(q) = K^T g_pin(q_pin)              (pin.computeGeneralizedGravity)
    forward_dynamics: qdd = K^-1 aba(q_pin, K qd, K^-T tau) when K is square (no mimic
        joint: K = P D, K^-1 x = D^-1 P^T x), else the reduced equations A qdd = tau - h by
        LAPACK's Cholesky dposv (exactly as CoupledRobot), A and h from Pinocchio's own
        mimic joints (pin.transformJointIntoMimic: crba and nle of the reduced tree, ~2x
        cheaper; checked against the next at construction) or, where Pinocchio refuses the
        couplings, A = K^T A_pin K, h = K^T nle(q_pin, K qd) (aba takes no mimic joint).

Points and frames: a body's placement is its joint's oMi (pin.computeJointJacobians), a named
frame's the fixed placement our description gives on its body; the point Jacobian is
J_p = (J_v - [p - o_i]x J_w) K from the joint Jacobian in LOCAL_WORLD_ALIGNED axes
(pin.computeJointJacobians).  Every body and named frame is also a Pinocchio frame, so
``frame_jacobians`` places several and gives their Jacobians from one pass (the control
step's path).  Where Pinocchio's mimic joints reduce the tree in our own coordinates (K_m = I,
the Panda's finger), the kinematics, A and gravity run on that reduced model: no K products
and no pass over the follower.  Units as the native model: rad, the joint's length unit,
N m, N.

The per-q kinematics (placements, and Jacobians once asked for) of the last q are kept, keyed
by q's bytes, in their own pin.Data (the dynamics use another), so the calls of one control
step share one pass and any other q is computed afresh (model_interface.py's cache contract).
``christoffel``, ``inertia_derivative`` and the batched ``points`` (workspace sampling) are
the native model's: off the control loop's path, and already exact and vectorised there.

Importing this module needs ``pinocchio`` (PyPI ``pin``; rosdep key ``pinocchio``);
``available()`` says whether it is installed (rhothetaphi_model.backends).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg.lapack import dposv

from .coupled import CoupledRobot, build_robot
from .description import RobotDescription
from .validation import body_index, fast_vector, native_vector

try:  # optional: the suite and the native model run without it
    import pinocchio as pin
except ImportError:  # pragma: no cover - exercised where pin is absent
    pin = None

#: attributes copied from the native model (the same values by construction)
_SHARED = (
    "name",
    "n",
    "joint_names",
    "joint_types",
    "body_names",
    "frame_names",
    "root_name",
    "lower_limits",
    "upper_limits",
    "velocity_limits",
    "effort_limits",
    "joint_damping",
    "joint_friction",
    "lengths",
    "lambdas",
    "gravity_vector",
)
_AXES = {(1.0, 0.0, 0.0): "X", (0.0, 1.0, 0.0): "Y", (0.0, 0.0, 1.0): "Z"}


def available() -> bool:
    """Whether Pinocchio (``import pinocchio``, PyPI ``pin``) is installed."""
    return pin is not None


def _joint_model(body):
    """Pinocchio's joint of one of our bodies: an axis-aligned RX/RY/RZ/PX/PY/PZ where the
    unit axis is a base vector (cheaper), else Revolute/PrismaticUnaligned."""
    axis = tuple(float(a) for a in body.axis)
    revolute = body.joint_type == "revolute"
    aligned = _AXES.get(axis)
    if aligned is not None:
        return getattr(pin, f"JointModel{'R' if revolute else 'P'}{aligned}")()
    if revolute:
        return pin.JointModelRevoluteUnaligned(np.array(axis))
    return pin.JointModelPrismaticUnaligned(np.array(axis))


def _inertia(body):
    """pin.Inertia of a body, its rotational inertia (about the centre of mass, body axes) set
    as it is: pin.Inertia's constructor refuses the -1e-20 round-off of a merged massless
    link's inertia, which the native model takes exactly as given."""
    inertia = pin.Inertia(float(body.mass), np.array(body.com, dtype=float), np.eye(3))
    inertia.inertia = np.array(body.inertia, dtype=float)
    return inertia


class PinocchioRobot:
    """RobotModel of a RobotDescription evaluated by Pinocchio (see the module docstring)."""

    #: frame_jacobians places every frame in one kinematics pass (rhothetaphi_control.tasks
    #: reads all task rows from it; the native models' point calls are cheaper one by one)
    frames_in_one_pass = True

    def __init__(self, description: RobotDescription, native=None):
        if pin is None:
            raise ImportError(
                "model_backend 'pinocchio' needs Pinocchio: pip install pin (rosdep key "
                "pinocchio, ros-jazzy-pinocchio)"
            )
        native = build_robot(description) if native is None else native
        self.native = native
        self.description = description
        for name in _SHARED:
            setattr(self, name, getattr(native, name))
        bodies = description.bodies
        m = len(bodies)
        if isinstance(native, CoupledRobot):
            coupling, offset = np.array(native.coupling), np.array(native.coupling_offset)
            self.mimic_joint_names = native.mimic_joint_names
            self.coupling, self.coupling_offset = native.coupling, native.coupling_offset
        else:
            coupling, offset = np.eye(m), np.zeros(m)
        model = pin.Model()
        model.name = description.name
        model.gravity = pin.Motion(np.array(description.gravity, dtype=float), np.zeros(3))
        children = {i: [] for i in range(-1, m)}
        for i, b in enumerate(bodies):
            children[b.parent].append(i)
        joint_ids = {-1: 0}
        order = []
        stack = list(reversed(children[-1]))
        while stack:  # depth first: each subtree's joints contiguous (pin.crba)
            i = stack.pop()
            b = bodies[i]
            joint_id = model.addJoint(
                joint_ids[b.parent],
                _joint_model(b),
                pin.SE3(np.array(b.rotation), np.array(b.origin)),
                b.joint_name,
            )
            model.appendBodyToJoint(joint_id, _inertia(b), pin.SE3.Identity())
            joint_ids[i] = joint_id
            order.append(i)
            stack.extend(reversed(children[i]))
        order = np.array(order, dtype=int)
        lengths = np.array([b.length if b.joint_type == "prismatic" else 1.0 for b in bodies])
        # (1): K = P D G, c = P D b (row k: Pinocchio's coordinate k = our full joint order[k])
        self._K = np.ascontiguousarray(lengths[order, None] * coupling[order])
        self._Kt = np.ascontiguousarray(self._K.T)
        self._c = lengths[order] * offset[order]
        identity_order = bool((order == np.arange(m)).all())
        self._identity = bool(m == self.n and identity_order and (lengths == 1).all())
        self._square = m == self.n  # no mimic joint: K = P D is invertible
        inverse = np.empty(m, dtype=int)
        inverse[order] = np.arange(m)
        self._inverse_order = inverse  # our joint i is Pinocchio's coordinate inverse[i]
        self._order = order
        self._scale = lengths[order]  # l of Pinocchio's coordinate k
        self._lengths_full = lengths
        self.model = model
        self._data = model.createData()  # dynamics
        self._frame_data = model.createData()  # the cached kinematics of the last q
        free = pin.Model(model)
        free.gravity = pin.Motion.Zero()
        self._free, self._free_data = free, free.createData()
        self._joint_of_body = [int(joint_ids[i]) for i in range(m)]
        self._kinematics_key = None  # q bytes of _frame_data's kinematics (None: none yet)
        self._zero = np.zeros(m)
        index = np.arange(m * m).reshape(m, m)
        self._mirror = np.triu(index) + np.triu(index, 1).T  # [j, k] -> upper (min, max)
        self._mimic = None
        if m > self.n:
            self._mimic = self._mimic_dynamics(joint_ids, lengths)
        # Kinematics, inertia and gravity: on Pinocchio's mimic model where its coordinates
        # are ours (K_m = I: the Panda's finger), which reduces the tree itself (no K products,
        # one joint fewer); else on the whole tree, mapped by (1).
        self._kinematics_model, self._kinematics_identity = model, self._identity
        self._reduced = None
        if self._mimic is not None and self._mimic[3] and self._same_kinematics(self._mimic[0]):
            self._kinematics_model, self._kinematics_identity = self._mimic[0], True
        # every body and named frame as a Pinocchio frame of the kinematics model (the body's
        # placement on its joint: identity; a named frame's: ours), for frame_jacobians
        kinematics = self._kinematics_model
        self._frame_ids = {}
        for name in self.frame_names:
            i, rotation, origin = self._frame(name)
            placement = pin.SE3(np.array(rotation, dtype=float), np.array(origin, dtype=float))
            joint = 0 if i < 0 else self._joint_of_body[i]
            frame = pin.Frame(f"rhothetaphi:{name}", joint, 0, placement, pin.OP_FRAME)
            self._frame_ids[name] = kinematics.addFrame(frame)
        self._frame_plans = {}
        # every pin.Data of the model that gained the frames made again (sized for them)
        self._frame_data = kinematics.createData()
        if kinematics is self.model:
            self._data = self.model.createData()
        else:  # the mimic model: its forward dynamics' data, and A and gravity's own
            self._mimic = (kinematics, kinematics.createData(), *self._mimic[2:])
            self._reduced = (kinematics, kinematics.createData(), self._mimic[4])

    def _mimic_dynamics(self, joint_ids, lengths):
        """Pinocchio's own mimic joints for forward dynamics (crba and nle reduce the tree
        themselves: A = G^T A_full G and G^T h without our K^T A K products, ~2x cheaper for
        the Panda's finger; aba does not take mimic joints).  (model, data, K_m, identity,
        mirror) with q_mimic = K_m q, or None where Pinocchio refuses the couplings (e.g. a
        follower before its leader in the depth-first order) or, checked at one state, does
        not give the reduced equations of (1)."""
        try:
            model = self.model
            # the followers as CoupledRobot resolved them (q_i = multiplier q_leader + offset)
            for i, leader, multiplier, follower_offset in self.native.followers:
                scaling = lengths[i] * multiplier / lengths[leader]
                model = pin.transformJointIntoMimic(
                    model,
                    joint_ids[leader],
                    joint_ids[i],
                    float(scaling),
                    float(lengths[i] * follower_offset),
                )
            if not (model.nq == model.nv == self.n):
                return None
            K = np.zeros((self.n, self.n))
            for column, i in enumerate(self.native.independent_joints):
                K[model.joints[joint_ids[i]].idx_q, column] = lengths[i]
            n = self.n
            index = np.arange(n * n).reshape(n, n)
            mimic = (
                model,
                model.createData(),
                K,
                bool((np.eye(n) == K).all()),
                np.triu(index) + np.triu(index, 1).T,
            )
            rng = np.random.default_rng(0)
            q = np.clip(rng.uniform(-1, 1, n), self.lower_limits, self.upper_limits)
            qd, tau = rng.normal(size=n), rng.normal(size=n)
            expected = self._reduced_dynamics(q, qd, tau)
            got = self._mimic_forward_dynamics(mimic, q, qd, tau)
        except (RuntimeError, ValueError, IndexError, np.linalg.LinAlgError):
            return None
        scale = max(float(np.abs(expected).max()), 1.0)
        return mimic if np.abs(got - expected).max() <= 1e-9 * scale else None

    def _same_kinematics(self, reduced) -> bool:
        """Whether the mimic model `reduced` (coordinates ours) places every joint as the
        whole tree does at (1)'s q_pin, checked at one state to 1e-12."""
        rng = np.random.default_rng(1)
        q = np.clip(rng.uniform(-1, 1, self.n), self.lower_limits, self.upper_limits)
        full, data = self.model.createData(), reduced.createData()
        pin.forwardKinematics(self.model, full, self._pin_q(q))
        pin.forwardKinematics(reduced, data, q)
        return reduced.njoints == self.model.njoints and all(
            np.abs(a.homogeneous - b.homogeneous).max() <= 1e-12
            for a, b in zip(full.oMi, data.oMi, strict=True)
        )

    def __repr__(self) -> str:
        return f"PinocchioRobot({self.name!r}, n={self.n}, joints={list(self.joint_names)})"

    # -- coordinates (1) -------------------------------------------------------------------
    def _pin_q(self, q):
        if self._identity:
            return q
        return self._K.dot(q) + self._c

    def _pin_v(self, qd):
        return qd if self._identity else self._K.dot(qd)

    def _force(self, tau_pin):
        """K^T tau_pin (Pinocchio's results are new arrays: eigenpy copies them out of its
        Data, test_backends checks that no two share memory)."""
        return tau_pin if self._identity else self._Kt.dot(tau_pin)

    # -- dynamics --------------------------------------------------------------------------
    def _full_inertia(self, q_pin):
        """A_pin, (m, m): pin.crba fills the upper triangle; one take mirrors it."""
        return pin.crba(self.model, self._data, q_pin).take(self._mirror)

    def inertia(self, q) -> np.ndarray:
        """A(q) = K^T A_pin K, (n, n) (pin.crba; of the mimic model where K_m = I)."""
        q = fast_vector(q, self.n, "q")
        if self._reduced is not None:
            model, data, mirror = self._reduced
            return pin.crba(model, data, q).take(mirror)
        inertia = self._full_inertia(self._pin_q(q))
        return inertia if self._identity else self._Kt @ inertia @ self._K

    def coriolis(self, q, qd) -> np.ndarray:
        """K^T rnea(q_pin, K qd, 0) of the model without gravity, (n,)."""
        q, qd = fast_vector(q, self.n, "q"), fast_vector(qd, self.n, "qd")
        tau = pin.rnea(self._free, self._free_data, self._pin_q(q), self._pin_v(qd), self._zero)
        return self._force(tau)

    def gravity(self, q) -> np.ndarray:
        """dU_g/dq = K^T g_pin(q_pin), (n,) (pin.computeGeneralizedGravity)."""
        q = fast_vector(q, self.n, "q")
        if self._reduced is not None:
            return pin.computeGeneralizedGravity(self._reduced[0], self._reduced[1], q)
        return self._force(pin.computeGeneralizedGravity(self.model, self._data, self._pin_q(q)))

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """qdd solving A qdd + coriolis + gravity = tau: pin.aba without mimic joints (K
        square), else the reduced equations by Cholesky (dposv); LinAlgError when A is not
        positive definite (dposv) or qdd is not finite (aba)."""
        n = self.n
        if not (native_vector(q, n) and native_vector(qd, n) and native_vector(tau, n)):
            q, qd = fast_vector(q, n, "q"), fast_vector(qd, n, "qd")
            tau = fast_vector(tau, n, "tau")
        singular = False
        if self._identity:
            qdd = pin.aba(self.model, self._data, q, qd, tau)  # a new array (eigenpy copies)
        elif self._square:
            # K^-T tau = P D^-1 tau; qdd = K^-1 qdd_pin = D^-1 P^T qdd_pin
            tau_pin = tau[self._order] / self._scale
            qdd_pin = pin.aba(self.model, self._data, self._pin_q(q), self._pin_v(qd), tau_pin)
            qdd = qdd_pin[self._inverse_order] / self._lengths_full
        else:
            if self._mimic is not None:
                qdd, info = self._mimic_forward_dynamics(self._mimic, q, qd, tau, info=True)
            else:
                qdd, info = self._reduced_dynamics(q, qd, tau, info=True)
            singular = info != 0
        if singular or not math.isfinite(qdd.dot(qdd)):
            # the usual ValueError for a non-finite input first (as TreeRobot)
            fast_vector(q, n, "q"), fast_vector(qd, n, "qd"), fast_vector(tau, n, "tau")
            raise np.linalg.LinAlgError(
                f"{self.name}: inertia matrix A is not positive definite at q = {q.tolist()}"
            )
        return qdd

    def _reduced_dynamics(self, q, qd, tau, info=False):
        """qdd of A qdd = tau - K^T nle(q_pin, K qd), A = K^T A_pin K (dposv), from the whole
        tree's crba and nle (with ``info``: (qdd, LAPACK info))."""
        q_pin, v_pin = self._pin_q(q), self._pin_v(qd)
        bias = pin.nonLinearEffects(self.model, self._data, q_pin, v_pin)
        inertia = self._Kt @ self._full_inertia(q_pin) @ self._K
        _, qdd, code = dposv(inertia, tau - self._Kt.dot(bias), 0, 1, 1)
        return (qdd, code) if info else qdd

    @staticmethod
    def _mimic_forward_dynamics(mimic, q, qd, tau, info=False):
        """The same by Pinocchio's mimic joints: A = K_m^T crba K_m, h = K_m^T nle."""
        model, data, K, identity, mirror = mimic
        if identity:  # dposv reads the upper triangle pin.crba fills: no mirror
            inertia = pin.crba(model, data, q)
            bias = pin.nonLinearEffects(model, data, q, qd)
        else:
            q, qd = K.dot(q), K.dot(qd)
            inertia = pin.crba(model, data, q).take(mirror)
            bias = pin.nonLinearEffects(model, data, q, qd)
            inertia, bias = K.T @ inertia @ K, K.T.dot(bias)
        _, qdd, code = dposv(inertia, tau - bias, 0, 1, 1)
        return (qdd, code) if info else qdd

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """tau = K^T rnea(q_pin, K qd, K qdd)."""
        q, qd = fast_vector(q, self.n, "q"), fast_vector(qd, self.n, "qd")
        qdd = fast_vector(qdd, self.n, "qdd")
        tau = pin.rnea(self.model, self._data, self._pin_q(q), self._pin_v(qd), self._pin_v(qdd))
        return self._force(tau)

    def christoffel(self, q) -> np.ndarray:
        """b^{l,jk} (n, n, n): the native model's (off the control loop's path)."""
        return self.native.christoffel(q)

    def inertia_derivative(self, q) -> np.ndarray:
        return self.native.inertia_derivative(q)

    def kinetic_energy(self, q, qd) -> float:
        """T = 1/2 qd^T A qd."""
        qd = fast_vector(qd, self.n, "qd")
        return 0.5 * float(qd @ self.inertia(q) @ qd)

    def potential_energy(self, q) -> float:
        """U_g = -sum_i m_i g . c_i (pin.computePotentialEnergy)."""
        q = fast_vector(q, self.n, "q")
        return float(pin.computePotentialEnergy(self.model, self._data, self._pin_q(q)))

    # -- kinematics ------------------------------------------------------------------------
    def _placements(self, q):
        """_frame_data at q: oMi and the joint Jacobians (pin.computeJointJacobians, which
        places the joints too: one pass serves point, point_jacobian and the frames of a
        control step), cached for the last q by its bytes."""
        q = fast_vector(q, self.n, "q")
        key = q.tobytes()
        if key != self._kinematics_key:
            self._kinematics_key = None  # no stale key while _frame_data changes
            q_kinematics = q if self._kinematics_identity else self._pin_q(q)
            pin.computeJointJacobians(self._kinematics_model, self._frame_data, q_kinematics)
            self._kinematics_key = key
        return self._frame_data

    def _body_placement(self, data, i):
        """(R, o) of body i (-1: the root) in the base frame."""
        if i < 0:
            return np.eye(3), np.zeros(3)
        placement = data.oMi[self._joint_of_body[i]]
        return placement.rotation, placement.translation

    def _joint_jacobian(self, data, i):
        """(6, m) Jacobian (v; w) of body i's joint in LOCAL_WORLD_ALIGNED axes (eigenpy hands
        a one-column matrix over as a vector: reshaped)."""
        jacobian = pin.getJointJacobian(
            self._kinematics_model, data, self._joint_of_body[i], pin.LOCAL_WORLD_ALIGNED
        )
        return jacobian.reshape(6, -1)

    def point(self, q, body, offset) -> np.ndarray:
        """Base-frame position of ``offset`` (in the frame's axes) on a body or named frame."""
        i, local = self.native_locate(body, offset)
        rotation, origin = self._body_placement(self._placements(q), i)
        return rotation.dot(local) + origin

    def point_jacobian(self, q, body, offset) -> np.ndarray:
        """d point / dq, (3, n): (J_v - [p - o_i]x J_w) K from the joint Jacobian."""
        i, local = self.native_locate(body, offset)
        if i < 0:
            fast_vector(q, self.n, "q")
            return np.zeros((3, self.n))
        data = self._placements(q)
        rotation = data.oMi[self._joint_of_body[i]].rotation
        jacobian = self._joint_jacobian(data, i)
        x, y, z = rotation.dot(local)  # r = p - o_i
        # v + w x r = J_v - [r]x J_w (np.cross costs ~10x this product)
        lever = np.array(((0.0, z, -y), (-z, 0.0, x), (y, -x, 0.0)))  # -[r]x
        linear = jacobian[:3] + lever.dot(jacobian[3:])
        return linear if self._kinematics_identity else linear.dot(self._K)

    def frame_jacobians(self, q, frames) -> tuple[list, list, np.ndarray]:
        """(rotations R_f, origins o_f, J) of several bodies or named frames at q, from one
        kinematics pass: R_f (3, 3) and o_f (3,) in the base frame, J (6 F, n) the stacked
        [J_v; J_w] of frame f in rows 6 f .. 6 f + 5, J_v the velocity of the frame's origin,
        LOCAL_WORLD_ALIGNED (pin.updateFramePlacement, pin.getFrameJacobian on the frames
        added at construction, after the one pin.computeJointJacobians of q).  A point at
        offset u in the frame's axes is o_f + R_f u with Jacobian J_v - [R_f u]x J_w: what
        ``point`` / ``point_jacobian`` give (to rounding), and ``frame_rotation`` /
        ``frame_angular_jacobian`` give R_f and J_w; the control law's tasks read them all
        from here (rhothetaphi_control.tasks).  frames: a tuple of names (``frame_names``).
        """
        ids = self._frame_plans.get(frames)
        if ids is None:
            for frame in frames:  # the native model's error for an unknown name
                if frame not in self._frame_ids:
                    self._frame(frame)
            ids = self._frame_plans[tuple(frames)] = tuple(self._frame_ids[f] for f in frames)
        data = self._placements(q)
        model, local = self._kinematics_model, pin.LOCAL_WORLD_ALIGNED
        rotations, origins, blocks = [], [], []
        for frame_id in ids:
            placement = pin.updateFramePlacement(model, data, frame_id)
            rotations.append(placement.rotation)
            origins.append(placement.translation)
            blocks.append(pin.getFrameJacobian(model, data, frame_id, local))
        if len(blocks) == 1:
            stacked = blocks[0].reshape(6, -1)  # eigenpy hands one column over as a vector
        elif not blocks:
            return rotations, origins, np.zeros((0, self.n))
        else:
            stacked = np.concatenate(blocks).reshape(6 * len(blocks), -1)
        if not self._kinematics_identity:
            stacked = stacked.dot(self._K)
        return rotations, origins, stacked

    def points(self, qs, body, offset) -> np.ndarray:
        """``point`` at B configurations (B, n) -> (B, 3): the native model's batched pass."""
        return self.native.points(qs, body, offset)

    def frame_transform(self, q, frame) -> np.ndarray:
        """4x4 placement in the base frame of a body or named frame (``frame_names``)."""
        i, rotation, origin = self._frame(frame)
        body_rotation, body_origin = self._body_placement(self._placements(q), i)
        out = np.eye(4)
        out[:3, :3] = body_rotation @ rotation
        out[:3, 3] = body_rotation.dot(origin) + body_origin
        return out

    def frame_rotation(self, q, frame) -> np.ndarray:
        """R of a body or named frame in the base frame (columns: its axes)."""
        i, rotation, _ = self._frame(frame)
        return self._body_placement(self._placements(q), i)[0] @ rotation

    def frame_angular_jacobian(self, q, frame) -> np.ndarray:
        """J_w = d omega / d qd, (3, n): the angular rows of the body's joint Jacobian, K."""
        i = self._frame(frame)[0]
        if i < 0:
            fast_vector(q, self.n, "q")
            return np.zeros((3, self.n))
        data = self._placements(q)
        jacobian = self._joint_jacobian(data, i)
        angular = jacobian[3:]
        return angular.copy() if self._kinematics_identity else angular.dot(self._K)

    # -- names: the native model's rules (one home) ----------------------------------------
    def native_locate(self, body, offset):
        """(body index or -1, offset in that body's frame) of a point on a body or named
        frame, as the native tree model locates it (its errors)."""
        tree = self.native.full if isinstance(self.native, CoupledRobot) else self.native
        return tree._locate(body, offset)

    def _frame(self, frame):
        """(body index or -1, R, origin) of a body or named frame on its body."""
        tree = self.native.full if isinstance(self.native, CoupledRobot) else self.native
        fixed = tree._fixed_frames
        if isinstance(frame, str) and frame in fixed:
            return fixed[frame][0], fixed[frame][2], fixed[frame][1]
        return body_index(frame, self.body_names), np.eye(3), np.zeros(3)


def pinocchio_model(robot) -> PinocchioRobot:
    """The PinocchioRobot of a native model's description (TreeRobot or CoupledRobot)."""
    return PinocchioRobot(robot.description, native=robot)


__all__ = ["PinocchioRobot", "available", "pinocchio_model"]
