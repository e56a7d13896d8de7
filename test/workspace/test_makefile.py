"""Every make target the README names exists and runs what it says (dry run)."""

import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
README_TARGETS = sorted(set(re.findall(r"`make ([a-z][a-z-]*)", (REPO / "README.md").read_text())))


def dry_run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["make", "-n", *args], cwd=REPO, capture_output=True, text=True, timeout=60
    )


def test_readme_names_the_main_targets():
    assert {"demo", "test", "bench", "lint", "plot"} <= set(README_TARGETS)


@pytest.mark.parametrize("target", README_TARGETS)
def test_target_exists(target):
    args = [target, "BAG=some_bag"] if target == "plot" else [target]
    result = dry_run(*args)
    assert result.returncode == 0, result.stderr
    if target != "setup":  # setup is only its up-to-date stamp file when nothing changed
        assert "Nothing to be done" not in result.stdout + result.stderr


@pytest.mark.parametrize(
    ("target", "runs"),
    [
        ("demo", "rhothetaphi_bringup.demo"),
        ("test", "pytest"),
        ("bench", "benchmarks/run_all.py"),
        ("bench-model", "benchmarks/bench_model.py"),
        ("bench-controller", "benchmarks/bench_controller.py"),
        ("bench-loop", "benchmarks/bench_loop.py"),
        ("study-control", "benchmarks/study_control.py"),
        ("lint", "ruff check"),
    ],
)
def test_target_runs_its_command(target, runs):
    assert runs in dry_run(target).stdout
