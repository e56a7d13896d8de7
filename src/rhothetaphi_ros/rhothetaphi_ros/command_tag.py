"""Answer tags: which joint state an effort command answers (both sides, one definition).

The controller node labels the one layout dimension of its std_msgs/Float64MultiArray command
``answers:<sec>.<nanosec>`` with the header stamp of the JointState it computed the command
from (ros2_control's JointGroupEffortController only reads ``data``, so the label is harmless
there).  The lockstep simulator (rhothetaphi_sim; both nodes depend on this package) reads it to
tell the answer to its latest state from a late answer to an older one; a command without a
tag is taken as the answer when it arrives after the publish, a command whose label starts with
``answers:`` but is malformed (INVALID_TAG) never is.
"""

from __future__ import annotations

TAG_PREFIX = "answers:"
#: What parse_answer_tag returns for a label that starts with TAG_PREFIX but is not a well-formed
#: tag: never a stamp (stamps are >= 0), so the lockstep gate counts such a command as stale and
#: never takes it for the answer (as it would an untagged command).
INVALID_TAG = -1
#: builtin_interfaces/Time: sec is an int32 (the simulator's stamps are >= 0), nanosec < 1e9.
MAX_SECONDS = 2**31 - 1
_MAX_SECONDS_DIGITS = len(str(MAX_SECONDS))
_NANOSECONDS_DIGITS = 9


def format_answer_tag(sec: int, nanosec: int) -> str:
    """The label for a command answering the state stamped (sec, nanosec)."""
    return f"{TAG_PREFIX}{int(sec)}.{int(nanosec):09d}"


def _ascii_digits(text: str, max_length: int) -> bool:
    return 0 < len(text) <= max_length and text.isascii() and text.isdigit()


def parse_answer_tag(label: str) -> int | None:
    """Stamp in nanoseconds named by `label`; None if it is no answer tag (untagged);
    INVALID_TAG if it starts with ``answers:`` but is malformed.

    Well formed: ASCII digits only, seconds 0..MAX_SECONDS (at most 10 digits, so int() never
    sees a huge or non-ASCII number), nanoseconds exactly 9 digits.
    """
    if not label.startswith(TAG_PREFIX):
        return None
    seconds, _, nanoseconds = label[len(TAG_PREFIX) :].partition(".")
    if not (
        _ascii_digits(seconds, _MAX_SECONDS_DIGITS)
        and _ascii_digits(nanoseconds, _NANOSECONDS_DIGITS)
        and len(nanoseconds) == _NANOSECONDS_DIGITS
    ):
        return INVALID_TAG
    sec = int(seconds)
    if sec > MAX_SECONDS:
        return INVALID_TAG
    return sec * 1_000_000_000 + int(nanoseconds)


def command_answer_tag(layout) -> int | None:
    """The answered stamp (ns) of a Float64MultiArray's layout: None if untagged, INVALID_TAG
    if the label is a malformed tag."""
    dims = layout.dim
    return parse_answer_tag(dims[0].label) if len(dims) == 1 else None
