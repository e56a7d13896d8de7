"""Linear joint couplings (URDF mimic joints): the tree model reduced to independent joints.

A mimic joint i follows its leader: q_i = multiplier q_leader + offset (chains resolved), so
all m joint coordinates of the tree are an affine function of the n independent ones,

    q_full = G q + b,   qd_full = G qd,   qdd_full = G qdd          (G: m x n, b: m)

and, since G and b are constant, the Lagrangian of the constrained tree is exactly
T = 1/2 qd^T (G^T A G) qd, U(G q + b).  Its equations of motion are those of the tree
projected by G^T (the coupling forces do no work along the allowed motions):

    A'(q) = G^T A(q_full) G
    b'^{l,jk} = sum_{a,c,d} G_al G_cj G_dk b^{a,cd}(q_full)
    coriolis'(q, qd) = G^T coriolis(q_full, G qd),  gravity'(q) = G^T gravity(q_full)
    tau' = G^T tau_full (a generalised force on independent joint j acts on all its followers)

``CoupledRobot`` has the model API of TreeRobot on the independent joints (names, limits,
damping and friction of the independent joints; the followers' own limits are not enforced)
and its bodies and frames are the whole tree's.  ``build_robot`` returns a plain TreeRobot
when no joint mimics another.
"""

import numpy as np
from scipy.linalg.lapack import dposv

from .description import RobotDescription
from .model_interface import frame_jacobians_by_calls
from .tree_robot import TreeRobot
from .validation import as_vector, fast_vector, read_only


class CoupledRobot:
    """TreeRobot of the whole tree with its mimic joints eliminated: q_full = G q + b."""

    def __init__(self, description: RobotDescription):
        full = TreeRobot(description)
        bodies = description.bodies
        index = {b.joint_name: i for i, b in enumerate(bodies)}
        independent = [i for i, b in enumerate(bodies) if b.mimic is None]
        m, n = full.n, len(independent)
        G, b = np.full((m, n), np.nan), np.full(m, np.nan)
        column_of = {}  # tree joint -> the column of the independent joint it follows
        for column, i in enumerate(independent):
            G[i], b[i] = np.eye(n)[column], 0.0
            column_of[i] = column

        def resolve(i):  # chains checked acyclic by parse_robot_description
            if np.isnan(b[i]):
                leader, multiplier, offset = bodies[i].mimic
                j = resolve(index[leader])
                G[i], b[i] = multiplier * G[j], multiplier * b[j] + offset
                column_of[i] = column_of[j]
            return i

        for i in range(m):
            resolve(i)
        self.full = full
        self.description = description
        self.name = full.name
        self.n = n
        self.coupling = read_only(G)  # G, (m, n)
        self.coupling_offset = read_only(b)  # b, (m,)
        #: tree index of each independent joint (q's order), and each follower's chain
        #: resolved: (tree index, its independent leader's tree index, multiplier G[i, col],
        #: offset b[i]), so q_i = multiplier q_leader + offset (the one home of the reduction:
        #: pinocchio_robot.py builds Pinocchio's mimic joints from it)
        self.independent_joints = tuple(independent)
        leaders = set(independent)
        self.followers = tuple(
            (i, independent[column_of[i]], float(G[i, column_of[i]]), float(b[i]))
            for i in range(m)
            if i not in leaders
        )
        self._G, self._Gt, self._b = np.array(G), np.ascontiguousarray(G.T), np.array(b)
        pick = np.array(independent)
        self.joint_names = tuple(full.joint_names[i] for i in independent)
        self.mimic_joint_names = tuple(bodies[i].joint_name for i in range(m) if i not in pick)
        self.joint_types = tuple(full.joint_types[i] for i in independent)
        for name in (
            "lower_limits",
            "upper_limits",
            "velocity_limits",
            "effort_limits",
            "joint_damping",
            "joint_friction",
            "lengths",
            "lambdas",
        ):
            setattr(self, name, read_only(getattr(full, name)[pick]))
        self.gravity_vector = full.gravity_vector
        self.body_names = full.body_names
        self.frame_names = full.frame_names
        self.root_name = full.root_name
        self._last_full_q = (None, None)  # (q bytes, q_full): one attribute, swapped at once

    def __repr__(self) -> str:
        return (
            f"CoupledRobot({self.name!r}, n={self.n}, joints={list(self.joint_names)}, "
            f"mimic={list(self.mimic_joint_names)})"
        )

    def _full_q(self, q):
        """q_full = G q + b for the model's own calls, memoised for the last q (by its bytes;
        never handed out, the TreeRobot calls do not mutate it)."""
        q = fast_vector(q, self.n, "q")
        key = q.tobytes()
        cached_key, q_full = self._last_full_q
        if key != cached_key:
            q_full = self._G.dot(q) + self._b
            self._last_full_q = (key, q_full)
        return q_full

    def full_state(self, q, qd=None):
        """q_full = G q + b (and qd_full = G qd) of the whole tree."""
        q_full = self._G.dot(fast_vector(q, self.n, "q")) + self._b
        if qd is None:
            return q_full
        return q_full, self._G.dot(fast_vector(qd, self.n, "qd"))

    def inertia(self, q) -> np.ndarray:
        return self._Gt @ self.full.inertia(self._full_q(q)) @ self._G

    def christoffel(self, q) -> np.ndarray:
        b = self.full.christoffel(self._full_q(q))
        return np.einsum("al,bj,ck,abc->ljk", self._G, self._G, self._G, b, optimize=True)

    def inertia_derivative(self, q) -> np.ndarray:
        b = self.christoffel(q)
        return b + b.transpose(1, 0, 2)

    def coriolis(self, q, qd) -> np.ndarray:
        return self._Gt @ self.full.coriolis(*self.full_state(q, qd))

    def gravity(self, q) -> np.ndarray:
        return self._Gt @ self.full.gravity(self._full_q(q))

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        q_full, qd_full = self.full_state(q, qd)
        tau = as_vector(tau, self.n, "tau")
        # bias = coriolis + gravity of the tree: its inverse dynamics at qdd_full = 0
        bias = self.full.inverse_dynamics(q_full, qd_full, np.zeros(self.full.n))
        inertia = self._Gt @ self.full.inertia(q_full) @ self._G
        # LAPACK Cholesky solve (as TreeRobot.forward_dynamics; no scipy wrapper overhead)
        _, qdd, info = dposv(inertia, tau - self._Gt @ bias, 0, 1, 1)
        if info != 0:
            raise np.linalg.LinAlgError(
                f"{self.name}: inertia matrix A is not positive definite at q = "
                f"{np.asarray(q).tolist()}"
            )
        return qdd

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        q_full, qd_full = self.full_state(q, qd)
        qdd_full = self._G @ as_vector(qdd, self.n, "qdd")
        return self._Gt @ self.full.inverse_dynamics(q_full, qd_full, qdd_full)

    def kinetic_energy(self, q, qd) -> float:
        return self.full.kinetic_energy(*self.full_state(q, qd))

    def potential_energy(self, q) -> float:
        return self.full.potential_energy(self._full_q(q))

    def point(self, q, body, offset) -> np.ndarray:
        return self.full.point(self._full_q(q), body, offset)

    def points(self, qs, body, offset) -> np.ndarray:
        qs = np.asarray(qs, dtype=float).reshape(-1, self.n)
        return self.full.points(qs @ self._Gt + self._b, body, offset)

    def point_jacobian(self, q, body, offset) -> np.ndarray:
        return self.full.point_jacobian(self._full_q(q), body, offset) @ self._G

    def frame_transform(self, q, frame) -> np.ndarray:
        return self.full.frame_transform(self._full_q(q), frame)

    def frame_rotation(self, q, frame) -> np.ndarray:
        return self.full.frame_rotation(self.full_state(q), frame)

    def frame_angular_jacobian(self, q, frame) -> np.ndarray:
        return self.full.frame_angular_jacobian(self.full_state(q), frame) @ self._G

    def frame_jacobians(self, q, frames) -> tuple[list, list, np.ndarray]:
        """RobotModel.frame_jacobians (model_interface.frame_jacobians_by_calls)."""
        return frame_jacobians_by_calls(self, q, frames)


def build_robot(description: RobotDescription):
    """TreeRobot, or CoupledRobot when some joint mimics another."""
    if any(b.mimic is not None for b in description.bodies):
        return CoupledRobot(description)
    return TreeRobot(description)
