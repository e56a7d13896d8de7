"""What the controller and the plant need from a robot model: the RobotModel protocol.

Four classes satisfy it (test/model/test_model_interface.py checks each, and that the
control law, the simulator's plant and the integrator use nothing else): TreeRobot (the
generic Lagrange model of a description), CoupledRobot (a description with mimic joints,
q_full = G q + b eliminated), RhothetaphiClosedForm (the paper's eqs. (12)-(13)) and
PinocchioRobot (the same description by Pinocchio's algorithms, where it is installed);
rhothetaphi_model.backends.build_model chooses among them (the model_backend parameter).

Units: q in rad (revolute) or the joint's length unit (prismatic, the paper's x_i), forces
in N m or N; every method returns a new array the caller may keep or change.

The kinematics cache.  Evaluating a model at q starts with per-q kinematics (TreeRobot: the
body placements T_i(q), joint motion vectors s_j and composite inertias I^c_j; CoupledRobot:
those of its full tree at q_full; PinocchioRobot: oMi and the joint Jacobians in a pin.Data of
their own).  TreeRobot (and PinocchioRobot alike) keeps the kinematics of the *last* q it was
asked about, keyed by q's bytes, in one attribute swapped at once (``_cached``: no partial
state is ever visible): the calls of one control step at the same q (inertia, gravity, point,
point_jacobian: Controller.compute) share one kinematics pass, and any other q, a q changed
in place included, is computed afresh.  So the cache never changes a result (pinned by the
tests), and a model is not to be shared between threads that evaluate it at different q at
the same time (each node has its own).  The closed form has no per-q state.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class RobotModel(Protocol):
    """The model interface of the controller (rhothetaphi_control) and the plant
    (rhothetaphi_sim.plant, rhothetaphi_model.integration)."""

    n: int  # number of (independent) joints
    joint_names: tuple[str, ...]  # description order: the order of q, qd, efforts, commands
    joint_types: tuple[str, ...]  # "revolute" | "prismatic" per joint
    body_names: tuple[str, ...]
    frame_names: tuple[str, ...]  # what point() and point_jacobian() accept
    lower_limits: np.ndarray  # (n,) joint range (hard stops), -inf/inf = none
    upper_limits: np.ndarray
    effort_limits: np.ndarray  # (n,) |tau_i| <= effort_limits_i (inf = none)

    def inertia(self, q) -> np.ndarray:
        """A(q), (n, n), symmetric positive definite: T = 1/2 qd^T A(q) qd (eq. 3)."""

    def coriolis(self, q, qd) -> np.ndarray:
        """(n,) velocity terms of the Lagrange equations: sum_jk b^{l,jk} qd_j qd_k."""

    def gravity(self, q) -> np.ndarray:
        """(n,) dU_g/dq (eq. 4's gravity terms), N m or N."""

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """qdd = A(q)^-1 (tau - coriolis - gravity); LinAlgError when A(q) is singular."""

    def point(self, q, body, offset) -> np.ndarray:
        """(3,) base-frame position of `offset` (body coordinates) on `body` (a frame name)."""

    def point_jacobian(self, q, body, offset) -> np.ndarray:
        """(3, n) d point / dq."""

    def points(self, qs, body, offset) -> np.ndarray:
        """(B, 3) ``point`` at B configurations qs (B, n) at once (workspace sampling)."""

    def frame_transform(self, q, frame) -> np.ndarray:
        """(4, 4) placement of a body or named frame in the base frame."""

    def frame_rotation(self, q, frame) -> np.ndarray:
        """(3, 3) R of a body or named frame in the base frame (columns: its axes)."""

    def frame_angular_jacobian(self, q, frame) -> np.ndarray:
        """(3, n) J_w = d omega / d qd of a body or named frame: dR/dt = [J_w qd]x R."""

    def frame_jacobians(self, q, frames) -> tuple[list, list, np.ndarray]:
        """(rotations R_f (3, 3), origins o_f (3,), J (6 F, n)) of the frames (a tuple of
        names) at q, J's rows 6 f .. 6 f + 5 the [J_v; J_w] of frame f (J_v: its origin's
        velocity, base axes): what the control law's tasks read (rhothetaphi_control.tasks).
        PinocchioRobot places them in one pass (and says so: ``frames_in_one_pass = True``,
        an optional flag the tasks read with getattr); the native models by
        frame_jacobians_by_calls.
        """


def frame_jacobians_by_calls(robot, q, frames) -> tuple[list, list, np.ndarray]:
    """RobotModel.frame_jacobians from the model's frame_transform, point_jacobian (offset 0)
    and frame_angular_jacobian (TreeRobot, CoupledRobot, the closed form: their kinematics
    cache makes the calls at one q share one pass)."""
    rotations, origins, blocks = [], [], []
    zero = np.zeros(3)
    for frame in frames:
        placement = robot.frame_transform(q, frame)
        rotations.append(placement[:3, :3])
        origins.append(placement[:3, 3])
        blocks.append(robot.point_jacobian(q, frame, zero))
        blocks.append(robot.frame_angular_jacobian(q, frame))
    return rotations, origins, (np.vstack(blocks) if blocks else np.zeros((0, robot.n)))
