"""Transient metrics of a closed-loop run: settling time (2 %), overshoot, effort.

For a task variable v with goal v^f and initial error e0 = v(0) - v^f (|e0| > 0):
  - settling time: the first sample time after which |v - v^f| <= 2 % |e0| for good
    (None if the last sample is still outside the band);
  - overshoot: max(0, max_t -sign(e0) (v(t) - v^f)) / |e0| in percent (how far v goes past
    its goal, relative to the step).
A variable that starts on its goal is left out.

Several variables that measure one vector (the x, y, z rows of a point, an axis or an
orientation; ``groups``) are measured as that vector, e(t) = v(t) - v^f in R^k:
  - settling time on the distance |e(t)| (band 2 % of |e(0)|);
  - overshoot along the line from the start to the goal: with s(t) = e(t) . e(0) / |e(0)|, the
    signed distance still to go, max(0, max_t -s(t)) / |e(0)| in percent.
For one variable these are the definitions above.  Measured per coordinate instead, a
coordinate that starts almost on its goal divides a small excursion by a tiny step (76 % for
a 3-D goal of the issue where the arm ran straight to its target).
The run's settling time and overshoot are the worst over the variables (groups) that have a
step.  The effort integral is sum_k tau_k^T tau_k h for
the sample-and-hold efforts tau_k applied over each control period h (exact for the applied
piecewise-constant effort).
"""

from __future__ import annotations

import numpy as np

SETTLING_BAND = 0.02


def settling_time(t: np.ndarray, error: np.ndarray, band: float = SETTLING_BAND):
    """First time after which |error| stays within band * |error[0]| (None: never)."""
    limit = band * abs(error[0])
    outside = np.flatnonzero(np.abs(error) > limit)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == len(t) - 1:
        return None
    return float(t[outside[-1] + 1])


def overshoot_percent(error: np.ndarray) -> float:
    """Largest excursion past the goal, in percent of the initial error."""
    sign = np.sign(error[0])
    return float(max(0.0, np.max(-sign * error)) / abs(error[0]) * 100.0)


def vector_metrics(t: np.ndarray, error: np.ndarray) -> dict | None:
    """Settling time on |e| and overshoot along e(0) of a vector error e (samples, k);
    None when the vector starts on its goal (|e(0)| <= 1e-12)."""
    error = np.asarray(error, dtype=float).reshape(len(error), -1)
    start = float(np.linalg.norm(error[0]))
    if start <= 1e-12:
        return None
    along = error @ (error[0] / start)  # s(t): distance still to go along the start's line
    return {
        "settling_time": settling_time(t, np.linalg.norm(error, axis=1)),
        "overshoot_percent": float(max(0.0, np.max(-along)) / start * 100.0),
    }


def transient_metrics(
    t, values: np.ndarray, goals: np.ndarray, effort: np.ndarray, period: float, names, groups=None
) -> dict:
    """Per-variable and overall settling time / overshoot, peak effort, integral of tau^T tau.

    values: (samples, variables) task values; goals: (variables,); effort: (samples, n).
    groups: lists of column indices measured as one vector each (module docstring; default:
    every column alone), reported under their names joined by ','.
    The last effort sample is not applied over a period (the run ends there).
    """
    if groups is None:
        groups = [[column] for column in range(len(names))]
    per_variable = {}
    for group in groups:
        error = values[:, group] - np.asarray(goals)[group]
        measured = vector_metrics(t, error)
        if measured is not None:
            per_variable[",".join(names[column] for column in group)] = measured
    settling = [v["settling_time"] for v in per_variable.values()]
    overall_settling = None if any(s is None for s in settling) else max(settling, default=0.0)
    return {
        "settling_time": overall_settling,
        "overshoot_percent": max(
            (v["overshoot_percent"] for v in per_variable.values()), default=0.0
        ),
        "per_variable": per_variable,
        "peak_effort": np.max(np.abs(effort), axis=0).tolist(),
        "effort_integral": float(np.sum(effort[:-1] ** 2) * period),
    }
