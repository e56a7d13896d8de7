"""The study runner (rhothetaphi_bringup.study_runner): task order, resume, backends.

The task function of these tests is cheap and records every task it computes (a file per
task in a folder named by the task), so "nothing recomputed" is counted, not assumed.
"""

import csv
import io
import math
import os
import time
from pathlib import Path

import pytest
from rhothetaphi_bringup.reach_core import REACH_COLUMNS, reach_row
from rhothetaphi_bringup.study import reach_tasks
from rhothetaphi_bringup.study_runner import (
    Backend,
    StudyError,
    TaskTiming,
    add_backend_options,
    backend_from_options,
    read_rows,
    run_study,
    study_pool,
)

COLUMNS = ("index", "seed", "value", "flag", "missing")


def square(task: dict) -> dict:
    """Record the computation in task["log"]/<index>, return a row of COLUMNS."""
    log = Path(task["log"])
    log.mkdir(parents=True, exist_ok=True)
    (log / str(task["index"])).write_text("x")
    if task["index"] == task.get("fail_at", -1):
        raise RuntimeError(f"task {task['index']} failed on purpose")
    value = math.sqrt(task["index"] + task["seed"])  # a float whose repr has 17 digits
    return {
        "index": task["index"],
        "seed": task["seed"],
        "value": value,
        "flag": task["index"] % 2 == 0,
        "missing": None,
    }


def tasks(log, n=12, seed=5, **extra):
    return [{"index": i, "seed": seed, "log": str(log), **extra} for i in range(n)]


def computed(log) -> set[int]:
    return {int(p.name) for p in Path(log).iterdir()} if Path(log).exists() else set()


def test_rows_are_written_in_task_order_with_exact_floats(tmp_path):
    out = tmp_path / "s.csv"
    rows = run_study(square, tasks(tmp_path / "log"), out, COLUMNS, Backend(serial=True), False)
    lines = out.read_text().splitlines()
    assert lines[0] == "index,seed,value,flag,missing"
    assert lines[1] == f"0,5,{math.sqrt(5)!r},true,"
    assert [r["index"] for r in rows] == [str(i) for i in range(12)]
    assert float(rows[7]["value"]) == math.sqrt(12)  # repr round-trips exactly


def test_a_failed_study_resumes_without_recomputing(tmp_path):
    reference = tmp_path / "reference.csv"
    run_study(square, tasks(tmp_path / "ref"), reference, COLUMNS, Backend(serial=True), False)
    out, log = tmp_path / "s.csv", tmp_path / "log"
    with pytest.raises(RuntimeError, match="task 7 failed"):
        run_study(square, tasks(log, fail_at=7), out, COLUMNS, Backend(serial=True), False)
    assert len(read_rows(out)[1]) == 7  # rows 0..6 kept
    first = computed(log)
    for p in Path(log).iterdir():
        p.unlink()
    run_study(square, tasks(log), out, COLUMNS, Backend(serial=True), False)
    assert first == set(range(8)) and computed(log) == set(range(7, 12))
    assert out.read_bytes() == reference.read_bytes()


def test_a_partial_last_line_is_dropped_and_recomputed(tmp_path):
    reference = tmp_path / "reference.csv"
    run_study(square, tasks(tmp_path / "ref"), reference, COLUMNS, Backend(serial=True), False)
    out, log = tmp_path / "s.csv", tmp_path / "log"
    text = reference.read_text()
    lines = text.splitlines(keepends=True)
    out.write_text("".join(lines[:5]) + lines[5][:9])  # killed while writing row 4
    run_study(square, tasks(log), out, COLUMNS, Backend(serial=True), False)
    assert computed(log) == set(range(4, 12))
    assert out.read_bytes() == reference.read_bytes()


def test_another_studys_file_is_refused_naming_row_and_column(tmp_path):
    out = tmp_path / "s.csv"
    run_study(square, tasks(tmp_path / "a", n=3), out, COLUMNS, Backend(serial=True), False)
    before = out.read_bytes()
    with pytest.raises(StudyError, match=r"row 1 is another study's \(column seed: '5'.*'6'"):
        run_study(square, tasks(tmp_path / "b", seed=6), out, COLUMNS, Backend(serial=True))
    (tmp_path / "other.csv").write_text("t,q\n0,1\n")
    with pytest.raises(StudyError, match="other.csv: not this study's file"):
        run_study(square, tasks(tmp_path / "b"), tmp_path / "other.csv", COLUMNS, Backend())
    assert out.read_bytes() == before  # nothing lost


def busy_or_idle(task: dict) -> dict:
    """0.1 s of this thread's CPU (busy) or 0.2 s asleep (idle): a row of COLUMNS."""
    if task["flag"]:
        end = time.thread_time() + 0.1
        while time.thread_time() < end:
            pass
    else:
        time.sleep(0.2)
    return {"index": task["index"], "seed": 0, "value": 0.0, "flag": task["flag"], "missing": None}


def test_timings_are_each_computed_tasks_own_cpu_and_wall(tmp_path):
    """The tasks' own CPU (a busy task >= its 0.1 s, a sleeping one near none) and wall (>= its
    CPU, >= the 0.2 s sleep), one TaskTiming per computed task: none for the resumed rows."""
    study = [{"index": i, "flag": i % 2 == 1} for i in range(6)]
    out = tmp_path / "s.csv"
    run_study(busy_or_idle, study[:2], out, COLUMNS, Backend(serial=True), False)
    timings: list = []
    run_study(busy_or_idle, study, out, COLUMNS, Backend(serial=True), False, timings)
    assert [t.index for t in timings] == [2, 3, 4, 5]
    starts = [t.started for t in timings]
    assert starts == sorted(starts) and all(
        b - a >= 0.1 for a, b in zip(starts, starts[1:], strict=False)
    )
    assert all(isinstance(t, TaskTiming) and t.process.endswith(f":{os.getpid()}") for t in timings)
    for t in timings:
        if study[t.index]["flag"]:
            assert t.cpu >= 0.1 and t.wall >= t.cpu
        else:
            assert t.cpu < 0.05 and t.wall >= 0.2


@pytest.mark.parametrize(
    "backend, message",
    [
        (dict(serial=True, workers=2), "--serial runs without Dask"),
        (dict(scheduler="tcp://127.0.0.1:1", workers=2), "--workers sizes the local cluster"),
        (dict(workers=0), "--workers must be a whole number >= 1"),
        (dict(scheduler="127.0.0.1:8786"), "expected an address like tcp://HOST:PORT"),
    ],
)
def test_contradictory_backends_are_refused(backend, message):
    with pytest.raises(StudyError, match=message):
        Backend(**backend)


@pytest.mark.parametrize(
    "argv, default, backend",
    [
        ([], None, Backend()),
        ([], 2, Backend(workers=2)),
        (["--workers", "3"], 2, Backend(workers=3)),
        (["--serial"], 2, Backend(serial=True)),
        (["--scheduler", "tcp://10.0.0.1:8786"], 2, Backend(scheduler="tcp://10.0.0.1:8786")),
    ],
)
def test_the_backend_options_of_every_study_make_its_backend(argv, default, backend):
    """`study reach`, benchmarks/study_pose.py, study_control.py, bench_study_scale.py: one
    set of options (study_runner.add_backend_options), a study's default worker count."""
    import argparse

    parser = argparse.ArgumentParser()
    add_backend_options(parser, default_workers=default)
    assert backend_from_options(parser.parse_args(argv)) == backend


def test_serial_and_a_scheduler_are_refused_together_by_the_options(capsys):
    import argparse

    parser = argparse.ArgumentParser(prog="study")
    add_backend_options(parser)
    with pytest.raises(SystemExit):
        parser.parse_args(["--serial", "--scheduler", "tcp://h:1"])
    assert "not allowed with argument --serial" in capsys.readouterr().err


def test_local_cluster_equals_serial_byte_for_byte(tmp_path):
    """The reach study of RHOTHETAPHI (cheap: 0.5 s each) serial and on a 2-worker
    LocalCluster; the same pool maps in order."""
    study = reach_tasks("rhothetaphi", "plane", 6, 3, 0.5)
    serial, cluster = tmp_path / "serial.csv", tmp_path / "cluster.csv"
    run_study(reach_row, study, serial, REACH_COLUMNS, Backend(serial=True), False)
    timings: list = []
    run_study(reach_row, study, cluster, REACH_COLUMNS, Backend(workers=2), False, timings)
    assert cluster.read_bytes() == serial.read_bytes()
    assert [t.index for t in timings] == list(range(6))  # measured on the workers:
    assert all(t.cpu > 0 and not t.process.endswith(f":{os.getpid()}") for t in timings)
    records = list(csv.DictReader(io.StringIO(serial.read_text())))
    assert [r["index"] for r in records] == [str(i) for i in range(6)]
    with study_pool(Backend(serial=True)) as pool:
        assert pool.map(abs, [-3, 2, -1]) == [3, 2, 1]


def test_the_control_studys_runs_map_alike_serial_and_on_dask(monkeypatch):
    """benchmarks/study_control.py's tasks on the runner's pool: the same results, in order."""
    import importlib
    import sys

    benchmarks = str(Path(__file__).resolve().parents[2] / "benchmarks")
    monkeypatch.syspath_prepend(benchmarks)  # the workers import it by name too
    study_control = importlib.import_module("study_control")
    monkeypatch.delitem(sys.modules, "study_control")
    minimum = [study_control.ALPHA1_MINIMUM, math.pi / 4, 0.634]  # near it: a short run
    starts = [({}, minimum), ({}, [0.75, 0.8, 0.6])]
    with study_pool(Backend(serial=True)) as pool:
        serial = pool.map(study_control.basin_run, starts)
    with study_pool(Backend(workers=2)) as pool:
        cluster = pool.map(study_control.basin_run, starts)
    assert cluster == serial and [r["start"] for r in serial] == [s for _, s in starts]
