"""The demo's robots: which parameter files of config/ each one runs, and its experiment
(duration, the live re-target: when and to which goal).  ROS-free."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class DemoRobot:
    """One experiment of `demo --robot NAME`."""

    name: str
    #: folder of its parameter files under the package's config/ ("" = config/ itself)
    config: str
    title: str
    duration: float  # s of simulation time
    retarget_time: float  # s
    retarget_goal: tuple[float, ...]  # the new y_goal (as many values as y_tasks)

    def parameter_file(self, node: str) -> str:
        """config/[<folder>/]<node>.yaml, relative to the package's config/."""
        return f"{self.config}/{node}.yaml" if self.config else f"{node}.yaml"


ROBOTS = {
    # The paper's section 5: RHOTHETAPHI, y1 = the end point's y coordinate, 0.5 m then 0.6 m.
    "rhothetaphi": DemoRobot("rhothetaphi", "", "RHOTHETAPHI, paper section 5", 20.0, 10.0, (0.6,)),
    # The Franka Panda (example-robot-data): a panda_hand_tcp pose goal in the weighted sum,
    # every joint pulled to the goal configuration (goal_posture 'ik', config/panda/: the
    # reach study's measured best); then the TCP pose of
    # q = [-0.3, -0.1, -0.2, -1.9, -0.1, 1.7, 1.0] (x, y, z m; roll, pitch, yaw rad).
    "panda": DemoRobot(
        "panda",
        "panda",
        "Franka Panda, panda_hand_tcp pose goal (weighted sum, goal posture)",
        14.0,
        7.0,
        (0.4376, -0.2632, 0.4302, 3.0437, 0.0834, -0.6988),
    ),
}
