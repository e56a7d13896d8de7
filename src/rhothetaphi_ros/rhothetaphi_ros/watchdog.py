"""A wall-clock timeout on incoming messages, as both nodes keep one (ROS-free).

The controller watches the joint states (control_loop.StateWatchdog: state_timeout), the
simulator the commands (timing.CommandWatchdog: command_timeout).  Nothing fires before the
first message; after `timeout` seconds without one, check() is True exactly once (the caller
warns and applies its safe action); the next message ends the timeout (arrived() is then
True: "resumed").
"""

from __future__ import annotations

import math


class Watchdog:
    """Fires once when nothing arrived for `timeout` seconds; re-arms when something arrives."""

    def __init__(self, timeout: float):
        self.timeout = timeout
        self.last: float | None = None  # wall time of the last message (None: none yet)
        self.timed_out = False
        self.timeouts = 0

    def arrived(self, now: float) -> bool:
        """Record a message; True when it ends a timeout (messages resumed)."""
        self.last = now
        resumed = self.timed_out
        self.timed_out = False
        return resumed

    def check(self, now: float) -> bool:
        """True exactly once when the timeout starts."""
        if self.timed_out or self.last is None:
            return False
        if now - self.last > self.timeout:
            self.timed_out = True
            self.timeouts += 1
            return True
        return False

    def remaining(self, now: float) -> float:
        """Seconds until check() could fire (inf while timed out or before the first message)."""
        if self.timed_out or self.last is None:
            return math.inf
        return max(self.last + self.timeout - now, 0.0)
