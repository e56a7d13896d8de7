"""Control study on the paper's experiment (docs/CONTROL.md): damping table, basin, prioritized.

    .venv/bin/python benchmarks/study_control.py [--workers 2 | --scheduler tcp://HOST:PORT |
        --serial] [--starts 200] [--quick] [--output docs]

1. Damping table: diagonal gains (a naive choice and the best of a coarse-to-fine grid search
   on the settling time) against critical damping at zeta 0.7, 0.85, 1 on the paper's §5
   experiment: settling time (2 %), overshoot, peak effort, integral of tau^T tau.
2. Basin: random starts at rest, uniform in the joint ranges; per damping mode the fraction
   that converges to the minimum on the start's side of alpha1 (the "goal" the paper's start
   reaches), to the mirror minimum, or to neither within 20 s.
3. Prioritized vs weighted sum on a conflicting goal (z2^f = 0.2 with y1^f = 0.5).

Plant and controller are RhothetaphiClosedForm (equal to the YAML TreeRobot to 1e-12, see the
model tests, and ~30x faster) with integrate_step and the Controller, exactly as the offline
loop.  Writes docs/img/control_*.png and docs/control_study.json, prints Markdown tables.
The runs are tasks of the study runner (rhothetaphi_bringup.study_runner): a Dask
LocalCluster of --workers processes by default, a running cluster with --scheduler, or none
with --serial; results come back in submission order, so the outputs do not depend on it.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from study_setup import REPO, source_packages

source_packages()

from rhothetaphi_bringup.offline import run_closed_loop, summarize  # noqa: E402
from rhothetaphi_bringup.study_runner import (  # noqa: E402
    add_backend_options,
    backend_from_options,
    study_pool,
)
from rhothetaphi_model.integration import integrate_step  # noqa: E402
from rhothetaphi_ros.parameter_files import (  # noqa: E402
    packaged_config_file,
    read_ros_parameters,
)

from rhothetaphi_control import Controller, ControllerParameters  # noqa: E402
from rhothetaphi_model import RhothetaphiClosedForm  # noqa: E402

#: the paper's experiment (the built-in defaults hold no task)
PAPER = read_ros_parameters(packaged_config_file("controller.yaml"), "controller")

START = [-math.pi / 2, 0.0, 0.5]
SIM = {
    "dt": 0.001,
    "integrator": "rk4",
    "initial_positions": START,
    "initial_velocities": [0.0, 0.0, 0.0],
}
ALPHA1_MINIMUM = math.acos(0.5 / ((0.634 + 0.29) * math.cos(math.pi / 4)))
NAIVE_GAINS = [1.0, 1.0, 1.0]
IMG = REPO / "docs" / "img"

_robot = None


def robot():
    global _robot
    if _robot is None:
        _robot = RhothetaphiClosedForm()
    return _robot


def paper_run(change: dict, duration: float = 20.0) -> dict:
    p = ControllerParameters.from_dict(robot(), {**PAPER, **change})
    trajectory = run_closed_loop(robot(), p, SIM, duration)
    summary = summarize(trajectory, p, robot())
    summary["y_overshoot_percent"] = summary["per_variable"]["y_1"]["overshoot_percent"]
    summary["trajectory"] = {
        "t": trajectory.t[::10].tolist(),
        "y": trajectory.y[::10, 0].tolist(),
        "q": trajectory.q[::10].tolist(),
    }
    return summary


def grid_score(gains) -> tuple:
    summary = paper_run({"damping.mode": "diagonal", "damping.gains": list(gains)}, 8.0)
    settle = summary["settling_time"]
    return (math.inf if settle is None else settle, tuple(gains))


def grid_search(pool, quick: bool) -> tuple[list, list]:
    """Coarse 4x4x4 grid, then a 3x3x3 refinement around the best (minimum settling time)."""
    coarse = [1.0, 2.0, 4.0, 8.0] if not quick else [2.0, 4.0]
    coarse3 = [2.0, 4.0, 8.0, 16.0] if not quick else [4.0, 8.0]
    candidates = list(itertools.product(coarse, coarse, coarse3))
    scores = list(pool.map(grid_score, candidates))
    best = min(scores)[1]
    factors = (0.7, 1.0, 1.4)
    refined = list(
        {
            tuple(round(g * f, 3) for g, f in zip(best, combo, strict=True))
            for combo in itertools.product(factors, repeat=3)
        }
    )
    scores += list(pool.map(grid_score, refined))
    return list(min(scores)[1]), scores


def basin_run(args) -> dict:
    """Converge from one start at rest (dt 2 ms, control every step); classify the end."""
    change, start = args
    p = ControllerParameters.from_dict(
        robot(), {**PAPER, **change, "control_rate": 500.0, "convergence_tolerance": 1e-4}
    )
    controller = Controller(robot(), p)
    q, qd = np.array(start), np.zeros(3)
    dt, settled_for, steps = 0.002, 0, 0
    while steps < 10000:
        out = controller.compute(q, qd)
        settled_for = settled_for + 1 if out.converged else 0
        if settled_for >= 50:
            break
        q, qd = integrate_step(robot(), q, qd, out.effort, dt, "rk4")
        steps += 1
    t = steps * dt
    side = math.copysign(1.0, start[0]) if start[0] != 0 else 1.0
    at_goal_shape = abs(q[1] - math.pi / 4) < 1e-3 and abs(q[2] - 0.634) < 1e-3
    if settled_for >= 50 and at_goal_shape and abs(q[0] - side * ALPHA1_MINIMUM) < 1e-3:
        outcome = "goal"
    elif settled_for >= 50 and at_goal_shape and abs(q[0] + side * ALPHA1_MINIMUM) < 1e-3:
        outcome = "other"
    else:
        outcome = "neither"
    return {"start": list(start), "final": q.tolist(), "outcome": outcome, "time": t}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_backend_options(parser, default_workers=2)
    parser.add_argument("--starts", type=int, default=200)
    parser.add_argument("--quick", action="store_true", help="small grid, 20 starts")
    parser.add_argument(
        "--output",
        default=str(REPO / "docs"),
        help="folder for control_study.json and img/ (default docs/)",
    )
    args = parser.parse_args(argv)
    global IMG
    output = Path(args.output)
    IMG = output / "img"
    starts_count = 20 if args.quick else args.starts
    wall = time.perf_counter()
    results = {}
    backend = backend_from_options(args)
    with study_pool(backend) as pool:
        best_gains, scores = grid_search(pool, args.quick)
        results["grid"] = [{"gains": list(g), "settling_time": s} for s, g in scores]
        configs = {
            f"diagonal naive {NAIVE_GAINS}": {
                "damping.mode": "diagonal",
                "damping.gains": NAIVE_GAINS,
            },
            f"diagonal best {best_gains}": {
                "damping.mode": "diagonal",
                "damping.gains": best_gains,
            },
            "critical zeta 0.7": {"damping.mode": "critical", "damping.zeta": 0.7},
            "critical zeta 0.85": {"damping.mode": "critical", "damping.zeta": 0.85},
            "critical zeta 1": {"damping.mode": "critical", "damping.zeta": 1.0},
            "critical zeta 1, floor_ratio 0.3": {
                "damping.mode": "critical",
                "damping.zeta": 1.0,
                "damping.floor_ratio": 0.3,
            },
        }
        table = dict(zip(configs, pool.map(paper_run, configs.values()), strict=True))
        results["damping_table"] = table

        rng = np.random.default_rng(2024)
        r = robot()
        starts = rng.uniform(r.lower_limits, r.upper_limits, size=(starts_count, 3)).tolist()
        basin_modes = {
            name: configs[name]
            for name in list(configs)
            if not name.startswith("critical zeta 0.7")
        }
        basin = {}
        for name, change in basin_modes.items():
            basin[name] = list(pool.map(basin_run, [(change, s) for s in starts], chunksize=10))
        results["basin"] = basin

        conflict = {"z_goal": [math.pi / 4, 0.2]}
        prioritized = dict(
            zip(
                ("weighted_sum", "prioritized"),
                pool.map(paper_run, [conflict, {**conflict, "task_mode": "prioritized"}]),
                strict=True,
            )
        )
        results["prioritized"] = prioritized

    print_tables(results)
    plot(results)
    light = json.loads(json.dumps(results))
    for section in ("damping_table", "prioritized"):
        for summary in light[section].values():
            summary.pop("trajectory")
    output.mkdir(parents=True, exist_ok=True)
    (output / "control_study.json").write_text(json.dumps(light, indent=1))
    print(f"\nstudy wall time {time.perf_counter() - wall:.0f} s, {backend.describe()}")
    return 0


def _fmt(value, digits=3):
    return "not settled" if value is None else f"{value:.{digits}f}"


def print_tables(results):
    print("## Damping on the paper's experiment (20 s, dt 1 ms RK4, control 500 Hz)\n")
    print(
        "| damping | settling 2 % (s) | overshoot y1 (%) | overshoot max y,z (%) | "
        "peak effort a1, a2, x3 (N m, N m, N) | int tau^T tau dt | final alpha1 (rad) |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, s in results["damping_table"].items():
        peaks = ", ".join(f"{v:.2f}" for v in s["peak_effort"].values())
        print(
            f"| {name} | {_fmt(s['settling_time'])} | {s['y_overshoot_percent']:.2f} | "
            f"{s['overshoot_percent']:.2f} | {peaks} | {s['effort_integral']:.1f} | "
            f"{s['final_q']['alpha1']:.5f} |"
        )
    print("\n## Basin: random starts at rest, uniform in the joint ranges\n")
    print("| damping | starts | goal (start's side) | other minimum | neither |")
    print("|---|---|---|---|---|")
    for name, runs in results["basin"].items():
        counts = {k: sum(r["outcome"] == k for r in runs) for k in ("goal", "other", "neither")}
        n = len(runs)
        print(
            f"| {name} | {n} | "
            + " | ".join(f"{counts[k] / n:.1%} ({counts[k]})" for k in ("goal", "other", "neither"))
            + " |"
        )
    print("\n## Conflicting goal: y1^f = 0.5, z1^f = pi/4, z2^f = 0.2\n")
    print("| task mode | final y1 | abs(y1 - y1^f) | final alpha2 | final x3 | converged |")
    print("|---|---|---|---|---|---|")
    for name, s in results["prioritized"].items():
        print(
            f"| {name} | {s['final_y'][0]:.9f} | {abs(s['y_error'][0]):.2e} | "
            f"{s['final_z'][0]:.5f} | {s['final_z'][1]:.5f} | {s['converged']} |"
        )


def plot(results):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    IMG.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    goals = [
        (None, 0.5, "y1 = end point y (m)"),
        (0, -ALPHA1_MINIMUM, "alpha1 (rad)"),
        (1, math.pi / 4, "alpha2 (rad)"),
        (2, 0.634, "x3 (1)"),
    ]
    for ax, (column, goal, label) in zip(axes.flat, goals, strict=True):
        for name, s in results["damping_table"].items():
            tr = s["trajectory"]
            values = tr["y"] if column is None else np.array(tr["q"])[:, column]
            ax.plot(tr["t"], values, label=name, lw=1.2)
        ax.axhline(goal, color="k", ls=":", lw=0.8)
        ax.set_ylabel(label)
        ax.set_xlim(0, 8)
        ax.grid(alpha=0.3)
    axes[1, 0].set_xlabel("t (s)")
    axes[1, 1].set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Paper's experiment (§5): diagonal vs critical damping (dotted: goal / minimum)")
    fig.tight_layout()
    fig.savefig(IMG / "control_damping.png", dpi=110)
    plt.close(fig)

    plot_basin(results["basin"])
    plot_prioritized(results["prioritized"])


def plot_basin(basin):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = 3
    rows = math.ceil(len(basin) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(13, 4.2 * rows), squeeze=False)
    colors = {"goal": "tab:green", "other": "tab:orange", "neither": "tab:red"}
    for ax in axes.flat[len(basin) :]:
        ax.set_visible(False)
    for ax, (name, runs) in zip(axes.flat, basin.items(), strict=False):
        for outcome, color in colors.items():
            pts = np.array([r["start"] for r in runs if r["outcome"] == outcome]).reshape(-1, 3)
            ax.scatter(pts[:, 0], pts[:, 1], s=10, c=color, label=f"{outcome} ({len(pts)})")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("alpha1 at start (rad)")
        ax.set_ylabel("alpha2 at start (rad)")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=3)
    fig.suptitle("Basin: outcome per start at rest (x3 random too, not shown)")
    fig.tight_layout()
    fig.savefig(IMG / "control_basin.png", dpi=100)
    plt.close(fig)


def plot_prioritized(prioritized):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for name, s in prioritized.items():
        tr = s["trajectory"]
        axes[0].plot(tr["t"], tr["y"], label=name)
        axes[1].plot(tr["t"], np.array(tr["q"])[:, 2], label=name)
    axes[0].axhline(0.5, color="k", ls=":", lw=0.8)
    axes[1].axhline(0.2, color="k", ls=":", lw=0.8)
    axes[0].set_ylabel("y1 (m), goal 0.5")
    axes[1].set_ylabel("x3, constraint 0.2")
    for ax in axes:
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Conflicting goal: weighted sum trades y1 off, prioritized meets it")
    fig.tight_layout()
    fig.savefig(IMG / "control_prioritized.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
