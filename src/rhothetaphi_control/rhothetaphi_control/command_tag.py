"""Answer tags: which joint state an effort command answers (writing side, the controller).

The command's one layout dimension is labelled ``answers:<sec>.<nanosec>`` with the header
stamp of the JointState it answers, so the lockstep simulator can tell the answer to its
latest state from a late answer to an older one.  The reading side is
rhothetaphi_sim/command_tag.py; test/nodes checks that both agree.
"""

TAG_PREFIX = "answers:"


def format_answer_tag(sec: int, nanosec: int) -> str:
    """The label for a command answering the state stamped (sec, nanosec)."""
    return f"{TAG_PREFIX}{int(sec)}.{int(nanosec):09d}"
