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

1. Forward kinematics: the parent-to-body transforms T_i(q_i) of all joints are computed at
   once, linear in (1, sin q_i, cos q_i, q_i) (Rodrigues for lambda_i = 0, translation l_i q_i
   along the axis for lambda_i = 1), then composed along the tree, X_i = X_parent(i) T_i:
   for n <= _SOLVE_MAX_N as one unit lower-triangular linear system in Y_i = X_i^T
   (Y_i - T_i^T Y_parent(i) = 0, Y_0 = 1; one BLAS dtrsm, i.e. forward substitution), else
   by pointer jumping (ceil(log2(depth)) batched 4x4 products).
2. One congruence X_i F X_i^T of two body-fixed 4x4 forms (``_homogeneous_forms``):
   the joint's Pluecker matrix L_j and the body's pseudo-inertia J_i.  A constant linear
   readout of the results gives the joint motion vectors
   s_j = ((1 - lambda_j) z_j, (1 - lambda_j) o_j x z_j + lambda_j l_j z_j) (z_j: world joint
   axis, o_j: body origin), their 4x4 twist matrices hat(s_j), the world spatial inertias
   I_i at O, I_i a_g (a_g = (0, -g)) and J_i; one product with [1; E; 1] gives the body
   rows, the composites I^c_j = sum_i E_ji I_i (and I^c_j a_g, J^c_j), the body rows again.
3. A: body i's spatial Jacobian has columns E_ji s_j, so
   a^{jk} = sum_i E_ji E_ki s_j^T I_i s_k = s_j^T I^c_k s_k when joint j is an ancestor of
   (or is) joint k, symmetric, and 0 for joints on different branches.
4. gravity: dU_g/dq_j = s_j . I^c_j a_g.  coriolis (+ gravity): Lagrange's equations in the
   form of Uicker and Kahn, tau_j = sum_i E_ji tr(hat(s_j) J_i (d^2 T_i/dt^2 T_i^-1)^T) with
   qdd = 0, where d^2 T_i/dt^2 T_i^-1 = hat(a_i) + hat(V_i)^2, body velocities
   V_i = sum_k E_ki s_k qd_k, accelerations a_i = sum_k E_ki (V_k x s_k) qd_k (+ a_g), and
   hat(V x s) = hat(V) hat(s) - hat(s) hat(V).  Summed along the chain these give
   hat(a_i) + hat(V_i)^2 = hat(a_g) + sum_k E_ki qd_k hat(V_k + V_parent(k)) hat(s_k): two
   batched 4x4 products in all.
5. b^{l,jk}: the velocity terms of 4 are a quadratic form in qd; polarising it
   (replacing qd_j qd_k by unit vectors e_j, e_k) gives, exactly,
   B[l,j,k] = E_jk s_l^T I^c_{lk} (s_j x s_k) - (s_j x s_l)^T I^c_{ljk} s_k with
   I^c_{lk}, I^c_{ljk} the inertia of the bodies moved by all of those joints, and
   b^{l,jk} = (B[l,j,k] + B[l,k,j]) / 2.  Then dA_lj/dq_k = b^{l,jk} + b^{j,lk}.
6. qdd = A^-1 (tau - coriolis - gravity) by LAPACK's Cholesky solver dposv (A is SPD), which
   reads one triangle of A only; the bias and A from one batched product of 4 and 3's
   s_j^T I^c_k s_k = hat(s_j) : (hat(s_k) J^c_k) (``forward_dynamics``).

Every step is a fixed number of numpy calls whatever n (pointer jumping: ceil(log2(depth))):
at small n their ~0.5-1 us overhead each dominates, so the code keeps that number low
(forward_dynamics: about 21).  The per-q kinematics of the last q is cached (keyed by its
bytes), with the points placed at that q (``_point``); every returned array is new.
"""

import math
from pathlib import Path

import numpy as np
from scipy.linalg.blas import dtrsm
from scipy.linalg.lapack import dposv

from . import _homogeneous_forms as forms
from .description import (
    RobotDescription,
    RobotDescriptionError,
    _Context,
    read_robot_description,
)
from .model_interface import frame_jacobians_by_calls
from .urdf import read_urdf_description, urdf_description
from .validation import (
    _FLOAT64,
    body_index,
    fast_vector,
    inertia_problem,
    integration_problem,
    native_vector,
    read_only,
    reference_configuration,
)

_EPS = forms.EPSILON
# Spatial cross product as a bilinear tensor: (m1 x m2)_i = CROSS_MOTION[i, j, k] m1_j m2_k,
# with m = (omega, v).
CROSS_MOTION = np.zeros((6, 6, 6))
CROSS_MOTION[:3, :3, :3] = _EPS
CROSS_MOTION[3:, :3, 3:] = _EPS
CROSS_MOTION[3:, 3:, :3] = _EPS
# row-wise dot product sum_x a[i, x] b[i, x] in one call (np.vecdot needs numpy >= 2.0)
_rowwise_dot = getattr(np, "vecdot", None) or (lambda a, b: np.einsum("ij,ij->i", a, b))
# [[p]x; 1] (6 x 3, flattened) = _LEVER p + _LEVER_CONSTANT; s_j^T [[p]x; 1] = (w_j x p + v_j)^T
_LEVER = np.concatenate([-_EPS.reshape(9, 3), np.zeros((9, 3))])
_LEVER_CONSTANT = np.concatenate([np.zeros(9), np.eye(3).reshape(9)])
# readout column splits: s_j [:_S], I_i [_S:_I], I_i a_g [_I:_G], J_i [_G:_H], hat(s_j) [_H:]
_S, _I = forms.MOTION_SIZE, forms.MOTION_SIZE + forms.INERTIA_SIZE
_G = forms.HAT_START
_H = _G + 16
_MEMO_SIZE = 64  # entries of the point memos (see TreeRobot._point)
_SOLVE_MAX_N = 20  # up to this n the placements come from one triangular solve (dtrsm)


class _Kinematics:
    """Per-q quantities (internal; neither they nor views of them are handed to callers)."""

    __slots__ = ("transform", "world", "body", "stacked", "twist", "points")

    def __init__(self, transform, world, body, stacked):
        self.transform = transform  # (n, 4, 4) body placements T_i in the base frame
        self.world = world  # (n, 4, 8) [X_i L_i X_i^T | X_i J_i X_i^T]
        self.body = body  # (n, 80) readout: s_j, I_i, I_i a_g, J_i, hat(s_j)
        # (3n, 58): rows i < n (I_i, I_i a_g, J_i), rows n + j (I^c_j, I^c_j a_g, J^c_j), then
        # the body rows again (forward_dynamics' gravity rows)
        self.stacked = stacked
        self.twist = body[:, _H:]  # (n, 16) hat(s_j), flattened
        self.points = {}  # (body, offset bytes) -> (body index, base-frame point) at this q

    # views made when asked for (forward_dynamics needs none of them)
    @property
    def motion(self):  # (n, 6) joint motion vectors s_j
        return self.body[:, :_S]

    @property
    def composite_all(self):  # (n, 58) I^c_j = sum_i E_ji I_i, I^c_j a_g, J^c_j
        n = len(self.body)
        return self.stacked[n : 2 * n]

    @property
    def composite(self):  # (n, 6, 6) I^c_j
        n = len(self.body)
        return self.stacked[n : 2 * n, : _I - _S].reshape(n, 6, 6)

    @property
    def pseudo_inertia(self):  # (n, 4, 4) J_i in the base frame
        return self.world[:, :, 4:]

    @property
    def inertia(self):  # (n, 6, 6) spatial inertias I_i at O, base axes
        return self.body[:, _S:_I].reshape(len(self.body), 6, 6)

    @property
    def composite_gravity(self):  # (n, 6) I^c_j a_g, a_g = (0, -g)
        return self.composite_all[:, _I - _S : _G - _S]

    @property
    def rotation(self):  # (n, 3, 3) body frames in the base frame
        return self.transform[:, :3, :3]

    @property
    def origin(self):  # (n, 3) body frame origins o_i
        return self.transform[:, :3, 3]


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
        # joint <dynamics damping friction> of a URDF (or the YAML fields): not in the model's
        # equations; integrate_step(joint_dynamics=JointDynamics.of(robot)) applies them
        self.joint_damping = read_only([b.damping for b in bodies])
        self.joint_friction = read_only([b.friction for b in bodies])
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
        # A from the unmasked products P[j, k] = s_j^T I^c_k s_k: A_jk = P[j, k] if E_jk, P[k, j]
        # if E_kj (mirrored), 0 on different branches: one take (and a mask unless all related)
        index = np.arange(n * n).reshape(n, n)
        self._mirror = np.where(ancestors > 0, index, index.T).reshape(-1)
        related = np.minimum(ancestors + ancestors.T, 1.0)
        self._mirror_mask = None if related.all() else related
        # rows [i, k] = E_ki (velocity V_i = sum_k E_ki qd_k s_k), then [k, m] = 2 E_mk - delta_mk
        # (V_k + V_parent(k) = sum_m (2 E_mk - delta_mk) qd_m s_m), both scaled by qd_m at once
        self._velocity_weights = np.vstack([self._Et, (2.0 * self._E - np.eye(n)).T])
        # parents listed before children: E is upper triangular, so is the masked s^T I^c s
        self._topological = bool((np.triu(ancestors) == ancestors).all())
        # a serial chain in that order: every upper-triangle pair is ancestor and descendant
        self._chain = bool((ancestors == np.triu(np.ones((n, n)))).all())

        # pointer-jumping schedule on slots (0 = E_0, i + 1 = body i), for n > _SOLVE_MAX_N
        jump = np.concatenate([[0], parent + 1])
        self._jumps = []
        cover = 1
        while cover < depth.max():
            self._jumps.append(jump)
            jump = jump[jump]
            cover *= 2

        axes = np.array([b.axis for b in bodies])
        slide = prismatic * self.lengths  # lambda_i l_i
        # Parent-to-body transform, flattened: T_i(q_i) = C0 + sin q_i C1 + cos q_i C2 + q_i C3
        # (Rodrigues P (1 + sin K + (1 - cos) K^2) for revolute joints, l_i q_i along the axis
        # for prismatic ones); slot 0 is E_0 (identity).
        skew = forms.skew(axes) * revolute[:, None, None]
        place = np.zeros((n, 4, 4))
        place[:, :3, :3] = [b.rotation for b in bodies]
        place[:, :3, 3] = [b.origin for b in bodies]
        place[:, 3, 3] = 1.0
        basis = np.zeros((n + 1, 4, 4, 4))
        basis[0, 0] = np.eye(4)
        basis[1:, 0] = place
        basis[1:, 1, :3, :3] = place[:, :3, :3] @ skew
        basis[1:, 2, :3, :3] = -(place[:, :3, :3] @ skew @ skew)
        basis[1:, 0, :3, :3] -= basis[1:, 2, :3, :3]
        basis[1:, 3, :3, 3] = np.einsum("nij,nj->ni", place[:, :3, :3], axes) * slide[:, None]
        basis = basis.reshape(n + 1, 4, 16)
        # body-fixed forms F_i0 = L_i (joint screw), F_i1 = J_i (pseudo-inertia)
        body_forms = np.array(
            [
                [
                    forms.screw_form(b.axis, lam, b.length),
                    forms.pseudo_inertia(b.mass, b.com, b.inertia),
                ]
                for b, lam in zip(bodies, prismatic, strict=True)
            ]
        ).reshape(n, 2, 4, 4)
        # The congruence gives W_i = [X_i F_i0 X_i^T | X_i F_i1 X_i^T] (4 x 8, [a, (k, b)]):
        # the readout's rows are put in that order.
        # J_i itself (16 columns, for the composite J^c_j) is put before hat(s_j).
        readout = forms.readout(description.gravity)
        pseudo = np.zeros((32, 16))
        pseudo[16:] = np.eye(16)  # rows (form 1 = J, entry)
        readout = np.hstack([readout[:, :_G], pseudo, readout[:, _G:]])
        self._readout = np.ascontiguousarray(
            readout.reshape(2, 4, 4, -1).transpose(1, 0, 2, 3)
        ).reshape(32, -1)
        # [1; E; 1]: the body rows, the composites I^c_j = sum_i E_ji I_i, the body rows again
        # (forward_dynamics' [J_i; J^c_k; J_i]) by one product
        self._stack = np.vstack([np.eye(n), ancestors, np.eye(n)])
        # [[E, 0, E], [0, 1, 0]]: forward_dynamics' subtree sums of Acc_i J_i and hat(a_0) J_i,
        # the Z_k rows passed through
        self._stack_forces = np.zeros((2 * n, 3 * n))
        self._stack_forces[:n, :n] = ancestors
        self._stack_forces[:n, 2 * n :] = ancestors
        self._stack_forces[n:, n : 2 * n] = np.eye(n)
        # T_i of every slot from (1, sin q_i, cos q_i, q_i): pointer jumping (n > _SOLVE_MAX_N)
        # and the batched workspace sampling of ``points`` use it
        self._transform_basis = np.ascontiguousarray(basis)
        self._coefficients = np.zeros((n + 1, 4))
        self._coefficients[:, 0] = 1.0
        self._solve = n <= _SOLVE_MAX_N
        if self._solve:
            # M-slots in a topological order (0 = E_0): body i in slot rank[i]
            order = np.argsort(depth, kind="stable")
            rank = np.empty(n, dtype=int)
            rank[order] = np.arange(1, n + 1)
            self._slot_order = None if (order == np.arange(n)).all() else rank
            size = 4 * (n + 1)
            # coefficients exp(i (0, q)) read as floats, (1, 0, cos q_0, sin q_0, ...), then q if
            # a joint is prismatic; output: -T_i, flattened
            self._prismatic = bool(prismatic.any())
            solve_basis = np.zeros((2 * (n + 1) + n * self._prismatic, n, 16))
            for i in range(n):
                solve_basis[0, i] = -basis[i + 1, 0]
                solve_basis[2 + 2 * i, i] = -basis[i + 1, 2]
                solve_basis[3 + 2 * i, i] = -basis[i + 1, 1]
                if self._prismatic:
                    solve_basis[2 * (n + 1) + i, i] = -basis[i + 1, 3]
            self._solve_basis = solve_basis.reshape(-1, 16 * n)
            # positions of -T_i[a, b] in M^T (C order): M[4 r_i + b, 4 r_p + a]
            parent_rank = np.where(parent < 0, 0, rank[np.maximum(parent, 0)])
            a, b = np.divmod(np.arange(16), 4)
            self._solve_index = (
                (4 * parent_rank[:, None] + a) * size + 4 * rank[:, None] + b
            ).reshape(-1)
            self._system = np.eye(size)  # M^T, unit diagonal; copied before each fill
            self._system_rhs = np.zeros((size, 4), order="F")
            self._system_rhs[:4] = np.eye(4)  # Y_0 = X_0^T = 1
            # H_i = [F_i0 Y_i | F_i1 Y_i] (rows (i, a, k)) from the solution Y in one product
            spread = np.zeros((n, 4, 2, size))
            for i in range(n):
                spread[i, :, :, 4 * rank[i] : 4 * rank[i] + 4] = body_forms[i].transpose(1, 0, 2)
            self._forms_spread = spread.reshape(8 * n, size)
        else:
            # F_i stacked as rows (a, k): H_i = F_rows_i Y_i, (8, 4)
            self._forms_rows = np.ascontiguousarray(body_forms.transpose(0, 2, 1, 3)).reshape(
                n, 8, 4
            )
        self._masses = np.array([b.mass for b in bodies])
        self._coms = np.array([b.com for b in bodies])
        self._gravity_hat = forms.hat(np.concatenate([np.zeros(3), -description.gravity]))
        self._gravity_hat = self._gravity_hat.reshape(16)  # hat(a_0), a_0 = (0, -g)
        self._gravity_rows = np.tile(self._gravity_hat, (n, 1))  # hat(a_0) for every body
        # Named frames: the root, every body, and the description's frames fixed on a body
        # (URDF links merged through fixed joints): name -> (body index or -1, origin, R).
        self.root_name = description.root_name
        self._fixed_frames = {
            self.root_name: (-1, np.zeros(3), np.eye(3)),
            **{f.name: (f.parent, f.origin, f.rotation) for f in description.frames},
        }
        self.frame_names = (self.root_name,) + self.body_names
        self.frame_names += tuple(f.name for f in description.frames)
        self._cached = (None, None)  # (q bytes, _Kinematics): one attribute, swapped at once
        self._located = {}  # (body, offset bytes) -> _locate's (body index, offset in its frame)

    def __repr__(self) -> str:
        return f"TreeRobot({self.name!r}, n={self.n}, joints={list(self.joint_names)})"

    # -- kinematics -----------------------------------------------------------------------
    def _placements(self, q: np.ndarray) -> np.ndarray:
        """X_i, the 4x4 placements of E_0 (slot 0) and of every body (slot i + 1) at q, by
        pointer jumping (n > _SOLVE_MAX_N): ceil(log2(depth)) batched products."""
        coefficients = self._coefficients.copy()  # rows (1, sin q_i, cos q_i, q_i)
        np.sin(q, out=coefficients[1:, 1])
        np.cos(q, out=coefficients[1:, 2])
        coefficients[1:, 3] = q
        transform = (coefficients[:, None, :] @ self._transform_basis).reshape(self.n + 1, 4, 4)
        for jump in self._jumps:  # compose along the tree: X_i <- X_jump(i) X_i
            transform = transform.take(jump, axis=0) @ transform
        return transform

    def _workspace(self):
        """The solve's buffers, one per evaluation in flight: M^T, the exponent i (0, q) (and
        a float view of its q part), the coefficients (and their exp(i (0, q)) and q parts)."""
        m = 2 * (self.n + 1)
        phase, coefficients = np.zeros(self.n + 1, dtype=complex), np.empty(len(self._solve_basis))
        parts = phase.view(float)[3::2], coefficients[:m].view(complex), coefficients[m:]
        return (self._system.copy(), phase, coefficients) + parts

    def _kinematics(self, q: np.ndarray) -> _Kinematics:
        """s_j, I_i, I^c_j from one congruence X_i (L_j, J_i) X_i^T and one readout product.

        n <= _SOLVE_MAX_N: the composition X_i = X_parent(i) T_i(q_i) of the whole tree is one
        linear system for Y_s = X_s^T (slots s in a topological order, Y_0 = 1):
        Y_i - T_i^T Y_parent(i) = 0, unit lower triangular, so one BLAS dtrsm (forward
        substitution: the same products as composing one joint after the other).  Its matrix
        is a constant with the -T_i^T blocks put in, T_i from one product with the transform
        basis (cos q_i and sin q_i from one complex exp(i q), buffers reused: ``_workspace``).
        Then H_i = [L_i Y_i | J_i Y_i] is one product of Y with a constant spread of the body
        forms, and W_i = X_i H_i one batched product (n > _SOLVE_MAX_N: pointer jumping, then
        two batched products).
        """
        key = q.tobytes()
        cached_key, cached = self._cached
        if key == cached_key:
            return cached
        n = self.n
        if self._solve:
            # A spare workspace is taken atomically (dict.pop), so threads never share one.
            workspace = self.__dict__.pop("_workspace_spare", None) or self._workspace()
            system, phase, coefficients, exponent, exponential, linear = workspace
            # (1, sin q_i, cos q_i) by one complex exponential: exp(i (0, q)) = (1, cos + i sin)
            exponent[...] = q  # the imaginary parts (a float setitem: no complex cast)
            np.exp(phase, out=exponential)
            if self._prismatic:
                linear[...] = q
            # M^T: the constant identity with the -T_i entries put in (every call puts all)
            system.put(self._solve_index, coefficients.dot(self._solve_basis))
            # Y, (4(n+1), 4): side=0, lower=1, trans_a=0, diag=1 (unit), positional (cheaper)
            solution = dtrsm(1.0, system.T, self._system_rhs, 0, 1, 0, 1)
            self._workspace_spare = workspace
            spread = self._forms_spread.dot(solution).reshape(n, 4, 8)
            # X_s = Y_s^T: solution.T is C-ordered [b, (s, c)] = X_s[b, c]
            transform = solution.T.reshape(4, n + 1, 4).transpose(1, 0, 2)[1:]
            if self._slot_order is not None:
                transform = transform.take(self._slot_order - 1, axis=0)
        else:
            transform = self._placements(q)[1:]
            spread = (self._forms_rows @ transform.transpose(0, 2, 1)).reshape(n, 4, 8)
        world = transform @ spread  # W_i = [X_i L_i X_i^T | X_i J_i X_i^T]
        body = world.reshape(n, 32).dot(self._readout)  # (s_j, I_i, I_i a_g, J_i, hat s_j)
        stacked = self._stack.dot(body[:, _S:_H])  # body rows, then I^c_j, I^c_j a_g, J^c_j
        kinematics = _Kinematics(transform, world, body, stacked)
        self._cached = (key, kinematics)
        return kinematics

    def _q(self, q):
        return fast_vector(q, self.n, "q")

    def _locate(self, body, offset):
        """(body index or -1 for the root, offset in that body's frame) of a point given on a
        body or on any named frame (``frame_names``), offset in that frame."""
        offset = fast_vector(offset, 3, "offset")
        if isinstance(body, str) and body not in self.body_names:
            if body not in self._fixed_frames:
                raise ValueError(
                    f"unknown body or frame {body!r}; frames are {list(self.frame_names)}"
                )
            parent, origin, rotation = self._fixed_frames[body]
            return parent, origin + rotation @ offset
        return body_index(body, self.body_names), offset

    def frame_transform(self, q, frame) -> np.ndarray:
        """4x4 placement in the base frame of a body or named frame (``frame_names``)."""
        kinematics = self._kinematics(self._q(q))
        if isinstance(frame, str) and frame in self._fixed_frames:
            i, origin, rotation = self._fixed_frames[frame]
        else:
            i, origin, rotation = body_index(frame, self.body_names), np.zeros(3), np.eye(3)
        local = np.eye(4)
        local[:3, :3], local[:3, 3] = rotation, origin
        return local if i < 0 else kinematics.transform[i] @ local

    def frame_rotation(self, q, frame) -> np.ndarray:
        """R, the 3x3 rotation of a body or named frame in the base frame (its columns are the
        frame's axes in base coordinates)."""
        kinematics = self._kinematics(self._q(q))
        i, rotation = self._frame_body(frame)
        return rotation.copy() if i < 0 else kinematics.rotation[i] @ rotation

    def _frame_body(self, frame):
        """(body index or -1 for the root, the frame's rotation in that body's frame)."""
        if isinstance(frame, str) and frame in self._fixed_frames:
            i, _, rotation = self._fixed_frames[frame]
            return i, rotation
        return body_index(frame, self.body_names), np.eye(3)

    def frame_angular_jacobian(self, q, frame) -> np.ndarray:
        """J_w = d omega / d qd of a body or named frame, (3, n): column j = E_ji (1 - lambda_j)
        z_j, the world axis of every revolute joint that moves the frame's body (dR/dt =
        [J_w qd]x R)."""
        kinematics = self._kinematics(self._q(q))
        i = self._frame_body(frame)[0]
        if i < 0:
            return np.zeros((3, self.n))
        return (kinematics.motion[:, :3] * self._E[:, i : i + 1]).T

    def frame_jacobians(self, q, frames) -> tuple[list, list, np.ndarray]:
        """RobotModel.frame_jacobians (model_interface.frame_jacobians_by_calls)."""
        return frame_jacobians_by_calls(self, q, frames)

    def points(self, qs, body, offset) -> np.ndarray:
        """``point`` at many configurations at once: qs (B, n) -> (B, 3).

        The placements of all B configurations in one batched product per pointer-jumping
        step (what sampling a workspace needs: ~100x cheaper than B calls of ``point``)."""
        qs = np.asarray(qs, dtype=float).reshape(-1, self.n)
        i, offset = self._locate(body, offset)
        if i < 0:
            return np.tile(offset, (len(qs), 1))
        coefficients = np.broadcast_to(self._coefficients, (len(qs), self.n + 1, 4)).copy()
        coefficients[:, 1:, 1] = np.sin(qs)
        coefficients[:, 1:, 2] = np.cos(qs)
        coefficients[:, 1:, 3] = qs
        transform = np.einsum("bsk,skf->bsf", coefficients, self._transform_basis)
        transform = transform.reshape(len(qs), self.n + 1, 4, 4)
        for jump in self._jumps:
            transform = transform[:, jump] @ transform
        placement = transform[:, i + 1]
        return placement[:, :3, 3] + placement[:, :3, :3] @ offset

    def _point(self, q, body, offset):
        """(kinematics at q, body index or -1, base-frame point) of ``offset`` on ``body``.

        Memoised, keyed by (body, offset bytes) for a float64 (3,) offset and a name or index:
        ``_located`` keeps where a point sits on its body (the validated _locate result, at
        most _MEMO_SIZE entries, constant), ``_Kinematics.points`` its base-frame position at
        the cached q (so point and point_jacobian at one q place it once).  Callers get copies.
        """
        kinematics = self._kinematics(self._q(q))
        key = None
        if (
            type(offset) is np.ndarray
            and offset.dtype is _FLOAT64
            and offset.shape == (3,)
            and isinstance(body, (str, int))
        ):
            key = (body, offset.tobytes())
            placed = kinematics.points.get(key)
            if placed is not None:
                return kinematics, *placed
            located = self._located.get(key)
        else:
            located = None
        if located is None:
            i, local = self._locate(body, offset)
            located = (i, local.copy())  # never the caller's offset array (it may change)
            if key is not None and len(self._located) < _MEMO_SIZE:
                self._located[key] = located
        i, local = located
        if i < 0:
            placed = (i, local)
        else:
            frame = kinematics.transform[i]
            placed = (i, frame[:3, :3].dot(local) + frame[:3, 3])
        if key is not None and len(kinematics.points) < _MEMO_SIZE:
            kinematics.points[key] = placed
        return kinematics, *placed

    def point(self, q, body, offset) -> np.ndarray:
        """Base-frame position of the point at ``offset`` (frame axes) on ``body``, (3,).

        ``body``: a body name or index, the root, or a named frame fixed on a body (URDF links
        merged through fixed joints); see ``frame_names``."""
        return self._point(q, body, offset)[2].copy()

    def point_jacobian(self, q, body, offset) -> np.ndarray:
        """d point / dq, (3, n): column j = E_ji (omega_j x point + v_j) from s_j."""
        kinematics, i, point = self._point(q, body, offset)
        if i < 0:
            return np.zeros((3, self.n))
        lever = (_LEVER.dot(point) + _LEVER_CONSTANT).reshape(6, 3)  # [[p]x; 1]
        return (kinematics.motion.dot(lever) * self._E[:, i : i + 1]).T

    # -- dynamics --------------------------------------------------------------------------
    def _ancestor_products(self, kinematics: _Kinematics, masked=True) -> np.ndarray:
        """a^{jk} = s_j^T I^c_k s_k where joint j is an ancestor of (or is) joint k, else 0
        (``masked=False``: s_j^T I^c_k s_k for every pair, for a reader of the entries where
        j is an ancestor of k only)."""
        motion = kinematics.motion
        momentum = (kinematics.composite @ motion[:, :, None]).reshape(self.n, 6)  # I^c_k s_k
        products = motion.dot(momentum.T)
        return products * self._E if masked else products

    def _inertia(self, kinematics: _Kinematics) -> np.ndarray:
        """A: the ancestor products s_j^T I^c_k s_k mirrored, 0 for different branches."""
        return self._mirrored(self._ancestor_products(kinematics, masked=False))

    def _mirrored(self, products: np.ndarray) -> np.ndarray:
        """A from the unmasked products s_j^T I^c_k s_k (``_inertia``)."""
        inertia = products.take(self._mirror).reshape(self.n, self.n)
        return inertia if self._mirror_mask is None else inertia * self._mirror_mask

    def _joint_forces(self, kinematics: _Kinematics, qd, base_acceleration) -> np.ndarray:
        """Generalised forces with qdd = 0 in the Lagrange form of Uicker and Kahn, (n,).

        With d T_i / d q_j = E_ji hat(s_j) T_i and the pseudo-inertias J_i,
        tau_j = sum_i E_ji tr(hat(s_j) J_i Acc_i^T), where d^2 T_i / dt^2 = Acc_i T_i,
        Acc_i = hat(a_i) + hat(V_i)^2, V_i = sum_k E_ki s_k qd_k and
        a_i = sum_k E_ki (V_k x s_k) qd_k + a_0 (hat(V x s) = [hat V, hat s]).
        Summed along the chain (V_i = V_p + qd_i s_i, p = parent(i), V_0 = 0):
        hat(V_i)^2 + sum_k E_ki qd_k [hat V_k, hat s_k]
        = sum_k E_ki qd_k hat(V_k + V_parent(k)) hat(s_k), so
        Acc_i = hat(a_0) + sum_k E_ki qd_k hat(V_k + V_parent(k)) hat(s_k): one batched product.
        a_0 = 0 gives coriolis = -S; a_0 = (0, -g) adds gravity.
        """
        n = self.n
        acceleration = self._accelerations(kinematics, qd, base_acceleration)
        # tr(hat(s_j) J_i Acc_i^T) = hat(s_j) : (Acc_i J_i), J_i symmetric
        moments = acceleration.reshape(n, 4, 4) @ kinematics.pseudo_inertia  # Acc_i J_i
        subtree = self._E.dot(moments.reshape(n, 16))  # M_j = sum_i E_ji Acc_i J_i
        return _rowwise_dot(kinematics.twist, subtree)

    def _accelerations(self, kinematics: _Kinematics, qd, base_acceleration) -> np.ndarray:
        """Acc_i (``_joint_forces``), flattened, (n, 16)."""
        n, twist = self.n, kinematics.twist
        weights = self._velocity_weights * qd  # [i, k] = E_ki qd_k; [n + k, m]: V_k + V_p(k)
        pairs = weights[n:].dot(twist).reshape(n, 4, 4)  # hat(V_k + V_parent(k))
        products = pairs @ twist.reshape(n, 4, 4)
        acceleration = weights[:n].dot(products.reshape(n, 16))
        if base_acceleration is not None:
            acceleration += base_acceleration
        return acceleration

    def _bias(self, kinematics: _Kinematics, qd: np.ndarray) -> np.ndarray:
        """coriolis + gravity (base acceleration a_0 = (0, -g)), (n,)."""
        return self._joint_forces(kinematics, qd, self._gravity_hat)

    def inertia(self, q) -> np.ndarray:
        """A(q), (n, n), symmetric positive definite (for bodies with positive inertia)."""
        return self._inertia(self._kinematics(self._q(q)))

    def coriolis(self, q, qd) -> np.ndarray:
        """sum_jk b^{l,jk} qd_j qd_k = -S, (n,)."""
        kinematics = self._kinematics(self._q(q))
        return self._joint_forces(kinematics, fast_vector(qd, self.n, "qd"), None)

    def gravity(self, q) -> np.ndarray:
        """dU_g/dq = -sum_i m_i g . d c_i / dq = s_j . I^c_j (0, -g), (n,)."""
        kinematics = self._kinematics(self._q(q))
        return _rowwise_dot(kinematics.motion, kinematics.composite_gravity)

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """qdd solving A qdd + coriolis + gravity = tau (LAPACK Cholesky dposv).

        The bias and A come from the same products: with the composite pseudo-inertias
        J^c_k = sum_i E_ki J_i, s_j^T I^c_k s_k = tr(hat(s_j) J^c_k hat(s_k)^T)
        = hat(s_j) : (hat(s_k) J^c_k), next to ``_joint_forces``' hat(s_j) : M_j.  So one
        batched product [Acc'_i; hat(s_k); hat(a_0)] [J_i; J^c_k; J_i] (Acc'_i: Acc_i without
        its hat(a_0), which the third block adds to M_j), one product with
        [[E, 0, E], [0, 1, 0]] (M_j = sum_i E_ji Acc_i J_i; Z_k = hat(s_k) J^c_k as is) and
        one with hat(s_j) give G = [hat(s_j) : M_l | hat(s_j) : Z_k]: the bias is the
        diagonal of the first block, the second is ``_ancestor_products`` unmasked.  dposv
        reads one triangle of A only: with parents before children the upper triangle of A is
        those ancestor products, and the symmetrisation of ``_inertia`` is skipped (for a
        serial chain so is the ancestor mask: every upper pair is ancestor, descendant).
        """
        n = self.n
        if not (native_vector(q, n) and native_vector(qd, n) and native_vector(tau, n)):
            q, qd = fast_vector(q, n, "q"), fast_vector(qd, n, "qd")
            tau = fast_vector(tau, n, "tau")
        # native q, qd, tau are checked for finiteness at the end (a NaN or inf spreads to A or
        # qdd; one dot instead of three)
        kinematics = self._kinematics(q)
        twist = kinematics.twist
        acceleration = self._accelerations(kinematics, qd, None)
        left = np.concatenate((acceleration, twist, self._gravity_rows)).reshape(3 * n, 4, 4)
        right = kinematics.stacked[:, _G - _S :].reshape(3 * n, 4, 4)  # [J_i; J^c_k; J_i]
        sums = self._stack_forces.dot((left @ right).reshape(3 * n, 16))  # [M_j; Z_k]
        products = twist.dot(sums.T)
        rhs = tau - products.diagonal()
        products = products[:, n:]  # s_j^T I^c_k s_k
        if self._topological:
            upper = products if self._chain else products * self._E
        else:
            upper = self._mirrored(products)
        _, qdd, info = dposv(upper, rhs, 0, 1, 1)  # lower=0, overwrite_a, overwrite_b
        if info != 0 or not math.isfinite(qdd.dot(qdd)):
            # the usual ValueError for a non-finite input first
            fast_vector(q, n, "q"), fast_vector(qd, n, "qd"), fast_vector(tau, n, "tau")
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
        return self._inertia(kinematics).dot(qdd) + self._bias(kinematics, qd)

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


def _usable(robot, description: RobotDescription, problem=None):
    """`robot`, unless its A(q) is singular or not finite at the reference configuration
    (q = 0 clamped into the ranges), or `problem` (joint, text) is given: then
    RobotDescriptionError naming the body and field."""
    if problem is None:
        problem = inertia_problem(robot, reference_configuration(robot))
    if problem is None:
        return robot
    joint, text = problem
    name = robot.joint_names[joint]
    body = next(b for b in description.bodies if b.joint_name == name)
    field = "mass" if body.joint_type == "prismatic" else "inertia"
    raise _Context(description.source).error(
        f"{text}; joint {body.joint_name!r} moves too little mass or inertia (give body "
        f"{body.name!r} or the bodies it carries mass / inertia)",
        body.name,
        field,
    )


def check_integrable(robot, dt: float, q=None) -> None:
    """RobotDescriptionError naming the body and field if a fixed-step plant with step `dt`
    (s) cannot integrate `robot` at q (default: the reference configuration): see
    validation.integration_problem.  Robots without a description (the closed form) are
    checked alike and named by their joint."""
    q = reference_configuration(robot) if q is None else q
    problem = integration_problem(robot, q, dt)
    if problem is None:
        return
    description = getattr(robot, "description", None)
    if description is not None:
        _usable(robot, description, problem)
    raise RobotDescriptionError(f"{robot.joint_names[problem[0]]}: {problem[1]}")


def load_robot(path, **urdf_options):
    """Read, validate and build the TreeRobot of a YAML description or a ``.urdf`` file.

    ``urdf_options`` (URDF only): ``gravity`` (default (0, 0, -9.81), root link frame) and
    ``mimic`` ("couple", the default, "fixed" or "refuse"); see ``rhothetaphi_model.urdf``.
    A description with mimic joints gives a ``CoupledRobot`` (same API, independent joints).
    Also refuses (RobotDescriptionError naming the body and field) a description whose A(q)
    is singular or not finite at the reference configuration (q = 0 clamped into the ranges).
    """
    from .coupled import build_robot  # coupled builds on TreeRobot

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".xacro":
        raise RobotDescriptionError(
            f"{path}: an unexpanded xacro file; expand it first (xacro {path.name} > robot.urdf)"
        )
    if suffix == ".urdf":
        description = read_urdf_description(path, **urdf_options)
    elif urdf_options:
        raise TypeError(f"{sorted(urdf_options)}: options of URDF files only (got {path})")
    else:
        description = read_robot_description(path)
    return _usable(build_robot(description), description)


def robot_from_urdf(text: str, source: str = "<urdf>", **urdf_options):
    """The model of a URDF document given as a string (as ``load_robot`` builds it)."""
    from .coupled import build_robot

    description = urdf_description(text, source=source, **urdf_options)
    return _usable(build_robot(description), description)
