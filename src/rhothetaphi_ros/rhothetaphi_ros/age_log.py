"""AgeLog: the ages of the messages a node acted on (ROS-free, used by both nodes)."""

from __future__ import annotations


class AgeLog:
    """Wall-clock ages (s) of the messages a node acted on: preallocated, bounded, cheap.

    Ages come from the DDS source timestamp of a message (CLOCK_REALTIME of the publishing
    process, the same clock on one machine) to the moment the node used it.
    """

    def __init__(self, capacity: int = 1 << 20):
        import numpy as np

        self._np = np
        self.samples = np.empty(capacity)
        self.count = 0

    def add(self, age_ns: int) -> float:
        """Record an age given in integer nanoseconds; returns it in seconds."""
        age = 1e-9 * age_ns
        if self.count < self.samples.size:
            self.samples[self.count] = age
            self.count += 1
        return age

    def summary(self) -> dict:
        values = self.samples[: self.count]
        if not values.size:
            return {"count": 0}
        p50, p99 = self._np.percentile(values, [50.0, 99.0])
        return {
            "count": int(values.size),
            "p50_ms": 1e3 * float(p50),
            "p99_ms": 1e3 * float(p99),
            "max_ms": 1e3 * float(values.max()),
        }
