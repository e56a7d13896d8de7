"""benchmarks/bench_study_scale.py (issue 21 item 5): its arithmetic, and a tiny run end to end.

No time is asserted (a benchmark measures; the tests check what it computes from what it
measured, and that a run prints its table with the files of every backend identical).
"""

import importlib
import sys
from pathlib import Path

import pytest

BENCHMARKS = str(Path(__file__).resolve().parents[2] / "benchmarks")


@pytest.fixture
def bench(monkeypatch):
    monkeypatch.syspath_prepend(BENCHMARKS)  # the LocalCluster's workers import by name too
    module = importlib.import_module("bench_study_scale")
    yield module
    monkeypatch.delitem(sys.modules, "bench_study_scale")


def test_the_overhead_per_task_is_start_up_plus_runner_plus_waiting(bench):
    """2 workers, 10 s of wall, 2 s of it the cluster's start and stop; 4 tasks of 12 s CPU and
    14 s wall in all: 2 x 10 - 12 = 8 worker-seconds not computing, 2 per task = 2 x 2 / 4
    start-up + (2 x 8 - 14) / 4 runner + (14 - 12) / 4 waiting for a core."""
    measured = bench.Measured(
        label="x",
        workers=2,
        targets=4,
        wall=10.0,
        startup=2.0,
        task_cpu=12.0,
        task_wall=14.0,
        task_cpu_median=3.0,
        task_cpu_max=3.0,
        processes=2,
        cpu_all=16.0,
        load_before=0.0,
        load_after=0.0,
        identical=True,
    )
    assert (measured.overhead, measured.startup_share) == (2.0, 1.0)
    assert (measured.runner, measured.waited) == (0.5, 0.5)
    assert measured.other_cpu == 1.0  # 16 s of CPU in all, 12 of it the tasks'


def test_a_tiny_run_prints_the_table_with_identical_files(bench, capsys, tmp_path):
    argv = ["--robot", "rhothetaphi", "--targets", "3", "--duration", "0.2", "--serial"]
    assert bench.main([*argv, "--workers", "1", "--keep", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith(("| serial", "| LocalCluster"))]
    assert len(rows) == 2 and all(row.endswith("| identical |") for row in rows), out
    assert "rhothetaphi, 3 targets" in out and "load average" in out and "# CPU: " in out
    assert "Extrapolation (arithmetic on this run, not measured)" in out
    files = sorted(f for f in tmp_path.glob("reach-*.csv") if "timings" not in f.name)
    assert len(files) == 2 and files[0].read_bytes() == files[1].read_bytes()
    timings = sorted(tmp_path.glob("reach-*.timings.csv"))
    assert [len(t.read_text().splitlines()) for t in timings] == [4, 4]  # header + 3 tasks


def test_bad_worker_counts_are_refused_in_one_line(bench, capsys):
    with pytest.raises(SystemExit):
        bench.main(["--workers", "0,2"])
    assert "--workers '0,2': expected counts like 1,2" in capsys.readouterr().err
