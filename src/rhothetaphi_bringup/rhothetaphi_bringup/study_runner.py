"""The study runner: independent closed-loop runs as Dask tasks, one CSV row each, in order.

    rows = run_study(function, tasks, "out.csv", columns, Backend(workers=2))

``function(task) -> dict`` runs one task (a dict of plain values, pickled to a worker) and
returns its row (the keys of ``columns``).  Where it runs is the Backend's choice:
    Backend()                          a Dask LocalCluster (distributed.Client()) of this machine
    Backend(workers=N)                 ... with N worker processes (one thread each)
    Backend(scheduler="tcp://H:P")     a running Dask cluster (`dask scheduler`, `dask worker`)
    Backend(serial=True)               no Dask: one task after the other in this process

Guarantees, whatever the backend:
- the file is written in task order, one line per finished task, flushed to disk as soon as
  it and every task before it are done: it is byte-identical to a serial run and to any number
  of workers, provided ``function`` depends on its task alone (seed it from the task: see
  reach_core.target_rng);
- a killed study resumes: run_study reads the rows already in the file (a partial last line
  is dropped), checks that they are the same tasks (every column the task and the row share),
  and computes only the rest;
- a worker lost mid-study costs only its tasks: the Dask scheduler reruns them elsewhere (its
  ``distributed.scheduler.allowed-failures``, 3 by default); a task that raises is retried once,
  then the study stops with the task's error, the rows before it kept;
- progress: one terminal line (stderr), rewritten in place on a terminal, else printed at
  every tenth of the study;
- measured: given a list ``timings``, run_study appends a TaskTiming per task it computes (the
  task's own CPU and wall seconds, taken where it ran), so a study's wall time splits into the
  tasks' compute and the runner's overhead (benchmarks/bench_study_scale.py).

Values are written as text: floats with repr (round-trip exact), None as "", bools as
"true"/"false".  ``read_rows`` reads such a file back (every value a string).
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class TaskTiming:
    """One computed task (``index``: its place in the study, 0-based), measured where it ran,
    from the call of the task function to its return: ``cpu`` s of the calling thread's CPU
    time (time.thread_time: the task's own, not the Dask worker's other threads), ``wall`` s
    (time.perf_counter); ``started`` its start (time.time(), s since the epoch: comparable
    across the processes of one machine); ``process`` the worker's "host:pid"."""

    index: int
    cpu: float
    wall: float
    started: float
    process: str


@dataclass(frozen=True)
class _Timed:
    """``function`` measured: task -> (row, cpu s, wall s, start, "host:pid"); picklable (a
    worker imports this module)."""

    function: Callable[[dict], dict]

    def __call__(self, task: dict):
        import socket

        started = time.time()
        cpu, wall = time.thread_time(), time.perf_counter()
        row = self.function(task)
        cpu, wall = time.thread_time() - cpu, time.perf_counter() - wall
        return row, cpu, wall, started, f"{socket.gethostname()}:{os.getpid()}"


class StudyError(ValueError):
    """A study that cannot run or resume as asked (the message names the file or option)."""


@dataclass(frozen=True)
class Backend:
    """Where the tasks run (see the module docstring)."""

    scheduler: str = ""
    workers: int | None = None
    serial: bool = False

    def __post_init__(self):
        if self.serial and (self.scheduler or self.workers):
            raise StudyError("--serial runs without Dask: it takes no --scheduler or --workers")
        if self.scheduler and self.workers:
            raise StudyError(
                "--workers sizes the local cluster; a --scheduler's cluster has its own workers"
            )
        if self.workers is not None and (isinstance(self.workers, bool) or self.workers < 1):
            raise StudyError(f"--workers must be a whole number >= 1, got {self.workers!r}")
        if self.scheduler and not self.scheduler.startswith(("tcp://", "tls://", "inproc://")):
            raise StudyError(
                f"--scheduler {self.scheduler!r}: expected an address like tcp://HOST:PORT"
            )

    def describe(self) -> str:
        if self.serial:
            return "serial"
        if self.scheduler:
            return f"Dask cluster {self.scheduler}"
        return f"Dask LocalCluster, {self.workers or 'default'} workers"


def add_backend_options(parser, default_workers: int | None = None) -> None:
    """The options that choose the Backend, on an argparse parser: --serial | --scheduler
    tcp://HOST:PORT, and --workers N (the LocalCluster's; `default_workers` when none of the
    three is given).  ``backend_from_options(args)`` makes the Backend."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--serial", action="store_true", help="no Dask: run in this process")
    where.add_argument("--scheduler", default="", help="a Dask cluster, tcp://HOST:PORT")
    default = f" (default {default_workers})" if default_workers else ""
    parser.add_argument("--workers", type=int, default=None, help="LocalCluster workers" + default)
    parser.set_defaults(default_workers=default_workers)


def backend_from_options(args) -> Backend:
    """The Backend of the options add_backend_options put on the parser."""
    workers = args.workers
    if workers is None and not (args.scheduler or args.serial):
        workers = getattr(args, "default_workers", None)
    return Backend(scheduler=args.scheduler, workers=workers, serial=args.serial)


@contextlib.contextmanager
def dask_client(backend: Backend):
    """A distributed.Client for the backend (closed, with its LocalCluster, on exit)."""
    from distributed import Client, LocalCluster

    if backend.scheduler:
        try:
            client = Client(backend.scheduler, timeout="10s")
        except OSError as error:
            raise StudyError(f"--scheduler {backend.scheduler}: cannot connect: {error}") from error
        with client:
            yield client
        return
    cluster = LocalCluster(
        n_workers=backend.workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",  # a free port: several studies on one machine never clash
        silence_logs=40,  # logging.ERROR: no worker chatter on the study's terminal
    )
    with cluster, Client(cluster) as client:
        yield client


class StudyPool:
    """map(function, items) on the backend, results in the items' order (the existing
    studies' pool: benchmarks/study_control.py, study_pose.py)."""

    def __init__(self, backend: Backend, client=None):
        self.backend = backend
        self.client = client

    def map(self, function: Callable, items: Iterable, chunksize: int | None = None) -> list:
        items = list(items)
        if self.client is None:
            return [function(item) for item in items]
        futures = self.client.map(function, items, pure=False, retries=1)
        return self.client.gather(futures)


@contextlib.contextmanager
def study_pool(backend: Backend):
    """A StudyPool open for the duration of the with block."""
    if backend.serial:
        yield StudyPool(backend)
        return
    with dask_client(backend) as client:
        yield StudyPool(backend, client)


def format_value(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _line(values: Sequence[str]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(values)
    return buffer.getvalue()


def read_rows(path) -> tuple[list[str], list[dict]]:
    """(header, complete rows as {column: text}) of a study file; a partial last line
    (a study killed mid-write) is not a row."""
    text = Path(path).read_text()
    complete = text[: text.rfind("\n") + 1] if "\n" in text else ""
    records = list(csv.reader(io.StringIO(complete)))
    if not records:
        return [], []
    header = records[0]
    rows = [dict(zip(header, r, strict=False)) for r in records[1:] if len(r) == len(header)]
    return header, rows


def _resume(path: Path, tasks: Sequence[dict], columns: Sequence[str]) -> int:
    """Rows already done in `path` (validated against the tasks); the file is cut after them."""
    if not path.exists() or path.stat().st_size == 0:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(_line(columns))
        return 0
    header, rows = read_rows(path)
    if header != list(columns):
        raise StudyError(
            f"{path}: not this study's file (its header is {','.join(header)[:80]!r}); "
            "remove it or choose another --out"
        )
    if len(rows) > len(tasks):
        raise StudyError(f"{path}: has {len(rows)} rows, more than the study's {len(tasks)} tasks")
    for k, (row, task) in enumerate(zip(rows, tasks, strict=False)):
        for name in columns:
            if name in task and row[name] != format_value(task[name]):
                raise StudyError(
                    f"{path}: row {k + 1} is another study's (column {name}: "
                    f"{row[name]!r} in the file, {format_value(task[name])!r} asked); "
                    "remove it or choose another --out"
                )
    text = path.read_text()
    keep = sum(len(_line([r[c] for c in columns])) for r in rows) + len(_line(columns))
    if len(text) != keep:  # a partial last line: cut it
        with open(path, "r+") as handle:
            handle.truncate(keep)
    return len(rows)


class Progress:
    """One status line on stderr: done/total, resumed, rate, elapsed."""

    def __init__(self, total: int, resumed: int, label: str, stream=None):
        self.total, self.resumed, self.label = total, resumed, label
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start = time.monotonic()
        self.shown = -1

    def update(self, done: int, final: bool = False) -> None:
        step = max(1, self.total // 10)
        if final and done == self.shown:
            return
        if not (self.tty or final or done == self.total or done // step != self.shown // step):
            return
        self.shown = done
        elapsed = time.monotonic() - self.start
        computed = done - self.resumed
        rate = f", {elapsed / computed:.2f} s/task" if computed > 0 else ""
        width = 30
        filled = int(width * done / self.total) if self.total else width
        line = (
            f"study [{'#' * filled}{'.' * (width - filled)}] {done}/{self.total}"
            f" ({self.resumed} resumed), {elapsed:.1f} s{rate}, {self.label}"
        )
        end = "\r" if self.tty and not (final or done == self.total) else "\n"
        print(("\r" if self.tty else "") + line, end=end, file=self.stream, flush=True)


def run_study(
    function: Callable[[dict], dict],
    tasks: Sequence[dict],
    out,
    columns: Sequence[str],
    backend: Backend = Backend(),
    progress: bool = True,
    timings: list | None = None,
) -> list[dict]:
    """Run every task not yet in `out`, append the rows in task order; return all rows (text).
    `timings` (a list) gets a TaskTiming per computed task, in task order."""
    path = Path(out)
    if path.is_dir():
        raise StudyError(f"--out {out}: is a directory, expected a CSV file path")
    tasks = list(tasks)
    done = _resume(path, tasks, columns)
    bar = Progress(len(tasks), done, backend.describe()) if progress else None
    if bar:
        bar.update(done)
    with open(path, "a") as handle:

        def write(result) -> None:
            nonlocal done
            row, *measured = result
            if timings is not None:
                timings.append(TaskTiming(done, *measured))
            handle.write(_line([format_value(row[c]) for c in columns]))
            handle.flush()
            os.fsync(handle.fileno())
            done += 1
            if bar:
                bar.update(done)

        remaining = tasks[done:]
        timed = _Timed(function)
        if backend.serial:
            for task in remaining:
                write(timed(task))
        elif remaining:
            _run_dask(timed, remaining, backend, write)
    if bar:
        bar.update(done, final=True)
    return read_rows(path)[1]


def _run_dask(function, tasks, backend, write) -> None:
    from distributed import as_completed

    with dask_client(backend) as client:
        futures = client.map(function, tasks, pure=False, retries=1)
        order = {future.key: k for k, future in enumerate(futures)}
        finished: dict[int, dict] = {}
        next_row = 0
        try:
            for future in as_completed(futures):
                finished[order[future.key]] = future.result()  # raises the task's error
                future.release()
                while next_row in finished:
                    write(finished.pop(next_row))
                    next_row += 1
        finally:
            client.cancel([f for f in futures if not f.done()])
