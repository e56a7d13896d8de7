"""Answer tags: which joint state an effort command answers (both sides, one definition).

The controller node labels the one layout dimension of its std_msgs/Float64MultiArray command
``answers:<sec>.<nanosec>`` with the header stamp of the JointState it computed the command
from (ros2_control's JointGroupEffortController only reads ``data``, so the label is harmless
there).  The lockstep simulator (rhothetaphi_sim, which depends on this package) reads it to
tell the answer to its latest state from a late answer to an older one; a command without a
tag is taken as the answer when it arrives after the publish.
"""

from __future__ import annotations

TAG_PREFIX = "answers:"


def format_answer_tag(sec: int, nanosec: int) -> str:
    """The label for a command answering the state stamped (sec, nanosec)."""
    return f"{TAG_PREFIX}{int(sec)}.{int(nanosec):09d}"


def parse_answer_tag(label: str) -> int | None:
    """Stamp in nanoseconds named by `label`, or None if it is not an answer tag."""
    if not label.startswith(TAG_PREFIX):
        return None
    seconds, _, nanoseconds = label[len(TAG_PREFIX) :].partition(".")
    if not (seconds.isdigit() and nanoseconds.isdigit() and len(nanoseconds) == 9):
        return None
    return int(seconds) * 1_000_000_000 + int(nanoseconds)


def command_answer_tag(layout) -> int | None:
    """The answered stamp (ns) of a Float64MultiArray's layout, None if untagged."""
    dims = layout.dim
    return parse_answer_tag(dims[0].label) if len(dims) == 1 else None
