"""The reach study at scale: N Panda targets on 1 and on 2 Dask workers (issue 21 item 5).

    nice -n 10 python benchmarks/bench_study_scale.py [--targets 40] [--workers 1,2]
        [--robot panda] [--seed 1] [--duration 10] [--serial] [--keep DIR]

    make bench-study-scale BENCH_ARGS="--targets 2000"      # the issue's size: ~1 h on 2 idle cores

Each backend runs the same study (`study reach`'s tasks and reach_core.reach_row, into a file
of its own) through study_runner.run_study, which measures every task where it ran
(TaskTiming: the task's own thread CPU and wall).  Per backend, with W its worker count:

- wall: from the call of run_study (the LocalCluster's start included) to its return;
- speed-up: the 1-worker wall over this wall (measured in the same run, one after the other);
- task CPU per task: the tasks' own CPU / N, the compute (with its median and maximum: a
  target's cost varies; the first task of each worker process also builds its model);
- start: from the call of run_study to the start of its first task (TaskTiming.started): the
  cluster's start, what every study pays once;
- overhead per task: (W x wall - the tasks' own CPU) / N, the worker-seconds not spent
  computing, = the start-up's share (W x start / N) + the runner's (scheduling, moving tasks
  and rows, idle workers at the end, the cluster's stop: W x (wall - start) - the tasks' wall,
  / N)
  + the tasks' wait for a core (their wall - their CPU, / N: the machine's load);
- CPU of all processes: this process and its reaped children (the LocalCluster's workers), by
  getrusage; "other CPU per task" is what of it is not the tasks' own (the workers' start and
  imports, the scheduler, the heartbeats, this process), / N;
- the files of every backend must be byte-identical (printed: a benchmark that found them
  different exits 1).

The table is Markdown for docs/PERFORMANCE.md ("Studies on Dask"), headed by the machine, the
date and the load average before and after each backend (a shared machine's load changes the
numbers: compare the rows of one run only).  The extrapolation line below it is arithmetic on
the measured task CPU, not a measurement.  Never a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one BLAS thread per process, workers included
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from run_all import machine_description  # noqa: E402
from study_setup import source_packages  # noqa: E402

source_packages()

from rhothetaphi_bringup.reach_core import REACH_COLUMNS, reach_row  # noqa: E402
from rhothetaphi_bringup.study import ROBOTS, reach_tasks  # noqa: E402
from rhothetaphi_bringup.study_runner import Backend, run_study  # noqa: E402


@dataclass(frozen=True)
class Measured:
    """One backend's run of the study (seconds; see the module docstring)."""

    label: str
    workers: int
    targets: int
    wall: float
    startup: float  # from run_study's call to its first task's start
    task_cpu: float  # sum over the tasks
    task_wall: float  # sum over the tasks
    task_cpu_median: float
    task_cpu_max: float
    processes: int
    cpu_all: float  # this process + reaped children, user + system
    load_before: float
    load_after: float
    identical: bool

    @property
    def overhead(self) -> float:
        return (self.workers * self.wall - self.task_cpu) / self.targets

    @property
    def startup_share(self) -> float:
        return self.workers * self.startup / self.targets

    @property
    def runner(self) -> float:
        return (self.workers * (self.wall - self.startup) - self.task_wall) / self.targets

    @property
    def other_cpu(self) -> float:
        return (self.cpu_all - self.task_cpu) / self.targets

    @property
    def waited(self) -> float:
        return (self.task_wall - self.task_cpu) / self.targets


def cpu_seconds() -> float:
    """User + system CPU of this process and of its children that have ended."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def measure(
    label, backend, workers, tasks, out: Path, reference: bytes | None, keep_timings=False
) -> Measured:
    timings: list = []
    load_before = os.getloadavg()[0]
    cpu = cpu_seconds()
    wall, called = time.perf_counter(), time.time()
    run_study(reach_row, tasks, out, REACH_COLUMNS, backend, False, timings)
    wall = time.perf_counter() - wall
    cpu = cpu_seconds() - cpu
    if keep_timings:
        with open(out.with_suffix(".timings.csv"), "w") as handle:
            handle.write("index,cpu_s,wall_s,started_epoch_s,process\n")
            for t in timings:
                handle.write(f"{t.index},{t.cpu!r},{t.wall!r},{t.started!r},{t.process}\n")
    cpus = [t.cpu for t in timings]
    data = out.read_bytes()
    return Measured(
        label=label,
        workers=workers,
        targets=len(tasks),
        wall=wall,
        startup=min(t.started for t in timings) - called,
        task_cpu=sum(t.cpu for t in timings),
        task_wall=sum(t.wall for t in timings),
        task_cpu_median=statistics.median(cpus),
        task_cpu_max=max(cpus),
        processes=len({t.process for t in timings}),
        cpu_all=cpu,
        load_before=load_before,
        load_after=os.getloadavg()[0],
        identical=reference is None or data == reference,
    )


def table(rows: list[Measured], one_worker: Measured | None) -> list[str]:
    lines = [
        "| backend | wall (s) | speed-up over 1 worker | task CPU per task (s): mean (median, "
        "max) | start (s) | overhead per task (s) = start-up + runner + waiting for a "
        "core | other CPU per task (s) | CPU of all processes (s) | load before / after | file |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        speedup = f"{one_worker.wall / r.wall:.2f}" if one_worker else "-"
        lines.append(
            f"| {r.label} (tasks ran in {r.processes} process{'es' if r.processes > 1 else ''}) | "
            f"{r.wall:.1f} | {speedup} | {r.task_cpu / r.targets:.2f} "
            f"({r.task_cpu_median:.2f}, {r.task_cpu_max:.2f}) | "
            f"{r.startup:.1f} | {r.overhead:.3f} = {r.startup_share:.3f} + {r.runner:.3f} + "
            f"{r.waited:.3f} | "
            f"{r.other_cpu:.2f} | "
            f"{r.cpu_all:.1f} | "
            f"{r.load_before:.1f} / {r.load_after:.1f} | "
            f"{'identical' if r.identical else 'DIFFERENT'} |"
        )
    return lines


def parse_workers(text: str) -> list[int]:
    try:
        counts = [int(w) for w in text.split(",") if w.strip()]
    except ValueError:
        counts = []
    if not counts or min(counts) < 1:
        raise argparse.ArgumentTypeError(f"--workers {text!r}: expected counts like 1,2")
    return counts


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--targets", type=int, default=40, help="N (the issue: 2000)")
    parser.add_argument("--workers", type=parse_workers, default=[1, 2], help="e.g. 1,2")
    parser.add_argument("--robot", default="panda")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--duration", type=float, default=10.0, help="simulated s per target")
    parser.add_argument("--serial", action="store_true", help="also run it with no Dask")
    parser.add_argument(
        "--keep", default="", help="keep the study files and per-task timings in this folder"
    )
    args = parser.parse_args(argv)
    if args.targets < 1:
        parser.error("--targets must be >= 1")

    if args.robot not in ROBOTS:
        parser.error(f"--robot {args.robot!r}: expected one of {', '.join(ROBOTS)}")
    goal = ROBOTS[args.robot].goals[0]  # as `study reach` (pose; rhothetaphi: plane)
    tasks = reach_tasks(args.robot, goal, args.targets, args.seed, args.duration)
    plan = [("serial (no Dask)", Backend(serial=True), 1)] if args.serial else []
    for w in args.workers:
        plan.append((f"LocalCluster, {w} worker{'s' if w > 1 else ''}", Backend(workers=w), w))
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    load = " ".join(Path("/proc/loadavg").read_text().split()[:3])
    rows: list[Measured] = []
    with tempfile.TemporaryDirectory(prefix="study-scale-") as scratch:
        folder = Path(args.keep or scratch)
        folder.mkdir(parents=True, exist_ok=True)
        first_file = None
        for k, (label, backend, workers) in enumerate(plan):
            out = folder / f"reach-{k}-{workers}.csv"
            out.unlink(missing_ok=True)  # a benchmark computes everything: never resumed
            print(f"# {label}: {args.targets} targets ...", file=sys.stderr, flush=True)
            reference = first_file.read_bytes() if first_file else None
            rows.append(measure(label, backend, workers, tasks, out, reference, bool(args.keep)))
            first_file = first_file or out
    one = next((r for r in rows if r.workers == 1 and "LocalCluster" in r.label), None)
    print(f"# study scale: {args.robot}, {args.targets} targets, {args.duration:g} s simulated")
    print(f"# started {started}, load average (1, 5, 15 min) at the start {load}")
    for line in machine_description():
        print("# " + line.removeprefix("- "))
    print()
    print("\n".join(table(rows, one)))
    if one:
        per_task = one.task_cpu / one.targets
        print(
            f"\nExtrapolation (arithmetic on this run, not measured): 2,000 targets x "
            f"{per_task:.2f} s of task CPU = {2000 * per_task / 3600:.2f} core-hours: on k free "
            f"cores about {2000 * per_task / 3600:.2f} h / k, plus the cluster's start "
            f"({one.startup:.1f} s here) and the runner's {one.runner:.3f} s per task / k."
        )
    return 0 if all(r.identical for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
