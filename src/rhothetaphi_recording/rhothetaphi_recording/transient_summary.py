"""Summary numbers of a recorded transient (ROS-free): settling, overshoot, effort, final errors.

The metrics themselves are the model package's (:mod:`rhothetaphi_model.metrics`), the
same ones the offline closed loop reports, so a recorded run and an offline run are judged
alike.  A recording may re-target the goal mid-run (the demo changes Y^f at t = 10 s), so the
run is cut into segments of constant goal (Y^f, Z^f) and each segment is measured from its
own start, against its own goal.
"""

from __future__ import annotations

import numpy as np
from rhothetaphi_model.metrics import transient_metrics

from rhothetaphi_recording.transient import Transient

#: Goal components closer than this are the same goal (goals come from parameters).
GOAL_CHANGE_TOLERANCE = 1e-12


def goal_segments(goals: np.ndarray) -> list[tuple[int, int]]:
    """``[(start, stop), ...]`` index ranges over which every goal column stays constant."""
    if len(goals) == 0:
        return []
    changed = np.any(np.abs(np.diff(goals, axis=0)) > GOAL_CHANGE_TOLERANCE, axis=1)
    starts = [0, *(np.flatnonzero(changed) + 1).tolist()]
    stops = [*starts[1:], len(goals)]
    return list(zip(starts, stops, strict=True))


def _floats(values) -> list[float]:
    return [float(v) for v in np.atleast_1d(values)]


def summarise(transient: Transient, groups=None) -> dict:
    """JSON-ready summary of a run.

    - ``final``: last y, Y^f, y - Y^f, z, Z^f, z - Z^f, V, T and the converged flag;
    - ``segments``: for each constant-goal stretch, its start time, goals and the control
      package's metrics (settling time (2 %) and overshoot per variable and overall, both
      relative to the segment's start; peak effort; integral of tau^T tau).  The first
      segment measures every variable with a step, a later one the variables whose goal
      changed at its start;
    - ``brake_intervals``: [start, end] s of each safe stop of the simulator (none: []);
    - ``start_holds``: [start, end] s of each start-up hold (braked from the start or a reset
      until the first valid command; lockstep: [[0.0, 0.0]], the first command comes first);
    - ``peak_effort``: max |Q| per joint over the run (commanded, after clamping), by name.

    ``groups``: lists of columns of (y, z) stacked that measure one vector (the x, y, z rows
    of a point or an orientation: rhothetaphi_control.tasks.task_groups), measured as a
    vector (metrics.py); default: every variable alone.  A later segment measures a group
    when any of its goals moved.  Segments are cut where a goal of a measured column changes,
    only there: a goal the summary does not measure (Z^f with goal_posture 'ik', solved in a
    worker thread and set ~50 ms after each Y^f change; z in prioritized mode) starts no step
    of its own, which would end the real step after 50 ms with its settling "n/a".
    """
    tr = transient
    names = [f"y{j + 1}" for j in range(tr.y.shape[1])]
    names += [f"z{k + 1}" for k in range(tr.z.shape[1])]
    values = np.hstack([tr.y, tr.z])
    goals = np.hstack([tr.y_goal, tr.z_goal])
    period = float(np.median(np.diff(tr.state_time))) if len(tr.state_time) > 1 else 0.0

    groups = [[i] for i in range(len(names))] if groups is None else [list(g) for g in groups]
    measured_columns = sorted({column for group in groups for column in group})
    segments = []
    for index, (start, stop) in enumerate(goal_segments(goals[:, measured_columns])):
        # The first segment measures every variable; a later one only those whose goal moved
        # (the others start on their goal, where a relative overshoot is noise over noise).
        if index == 0:
            measured = groups
        else:
            moved = np.abs(goals[start] - goals[start - 1]) > GOAL_CHANGE_TOLERANCE
            measured = [g for g in groups if moved[g].any()]
        t = tr.state_time[start:stop] - tr.state_time[start]
        metrics = transient_metrics(
            t,
            values[start:stop],
            goals[start],
            tr.effort[start:stop],
            period,
            names,
            measured,
        )
        segments.append(
            {
                "start_time": float(tr.state_time[start]),
                "end_time": float(tr.state_time[stop - 1]),
                "y_goal": _floats(tr.y_goal[start]),
                "z_goal": _floats(tr.z_goal[start]),
                **metrics,
            }
        )

    return {
        "time_source": tr.time_source,
        "duration": float(max(tr.state_time[-1], tr.joint_time[-1])),
        "joint_names": list(tr.joint_names),
        "messages": {"joint_states": len(tr.joint_time), "controller_state": len(tr.state_time)},
        "final": {
            "y": _floats(tr.y[-1]),
            "y_goal": _floats(tr.y_goal[-1]),
            "y_error": _floats(tr.y[-1] - tr.y_goal[-1]),
            "z": _floats(tr.z[-1]),
            "z_goal": _floats(tr.z_goal[-1]),
            "z_error": _floats(tr.z[-1] - tr.z_goal[-1]),
            "potential": float(tr.potential[-1]),
            "kinetic_energy": float(tr.kinetic_energy[-1]),
            "converged": bool(tr.converged[-1]),
        },
        "segments": segments,
        "brake_intervals": [[float(a), float(b)] for a, b in tr.brake_intervals],
        "start_holds": [[float(a), float(b)] for a, b in tr.start_holds],
        "peak_effort": dict(
            zip(tr.joint_names, _floats(np.max(np.abs(tr.effort), axis=0)), strict=True)
        ),
    }
