"""Every make target the README names exists and runs what it says (dry run)."""

import os
import re
import shutil
import subprocess
import time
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
    if target not in ("setup", "build"):  # only their up-to-date stamps when nothing changed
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
        ("bench-study-scale", "benchmarks/bench_study_scale.py"),
        ("lint", "ruff check"),
    ],
)
def test_target_runs_its_command(target, runs):
    assert runs in dry_run(target).stdout


# --- make does nothing when nothing changed -----------------------------------------------
# A scratch tree with this Makefile, one package and the stamps: `make -n build` shows whether
# colcon would run, without running it.


def make_tree(root: Path) -> Path:
    shutil.copy(REPO / "Makefile", root / "Makefile")
    for name in ("requirements.txt", "requirements-standalone.txt"):
        (root / name).write_text("")
    package = root / "src" / "pkg"
    (package / "pkg").mkdir(parents=True)
    (package / "pkg" / "module.py").write_text("")
    (package / "config").mkdir()
    (package / "config" / "a.yaml").write_text("")
    (package / "package.xml").write_text("<package/>")
    (package / "setup.py").write_text("")
    (root / ".venv").mkdir()
    (root / "install").mkdir()
    return package


def settle(root: Path) -> None:
    """The state right after a build: both stamps newer than every input."""
    later = time.time() + 2
    os.utime(root / ".venv" / ".rhothetaphi-requirements", (later, later))
    (root / "install" / ".rhothetaphi-build").touch()
    os.utime(root / "install" / ".rhothetaphi-build", (later + 1, later + 1))


def colcon_would_run(root: Path) -> bool:
    result = subprocess.run(
        ["make", "-n", "build"], cwd=root, capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    return "colcon build" in result.stdout


def touch_later(path: Path) -> None:
    later = time.time() + 10
    os.utime(path, (later, later))


def test_unchanged_build_runs_no_colcon_and_no_pip(tmp_path):
    make_tree(tmp_path)
    (tmp_path / ".venv" / ".rhothetaphi-requirements").touch()
    assert colcon_would_run(tmp_path)  # never built
    settle(tmp_path)
    result = subprocess.run(
        ["make", "-n", "build"], cwd=tmp_path, capture_output=True, text=True, timeout=60
    )
    assert "colcon" not in result.stdout and "pip install" not in result.stdout, result.stdout


@pytest.mark.parametrize(
    "change",
    [
        "edit module",
        "new module",
        "delete module",
        "edit config",
        "new config",
        "package.xml",
        "setup.py",
        "requirements",
        "Makefile",
    ],
)
def test_build_reruns_colcon_exactly_when_an_input_changed(tmp_path, change):
    package = make_tree(tmp_path)
    (tmp_path / ".venv" / ".rhothetaphi-requirements").touch()
    settle(tmp_path)
    assert not colcon_would_run(tmp_path)
    python_only = change in ("edit module", "new module", "delete module")
    if change == "edit module":
        touch_later(package / "pkg" / "module.py")
    elif change == "new module":
        (package / "pkg" / "other.py").write_text("")
        touch_later(package / "pkg" / "other.py")
        touch_later(package / "pkg")
    elif change == "delete module":
        (package / "pkg" / "module.py").unlink()
        touch_later(package / "pkg")
    elif change == "edit config":
        touch_later(package / "config" / "a.yaml")
    elif change == "new config":
        (package / "config" / "b.yaml").write_text("")
        touch_later(package / "config")
    elif change == "requirements":
        touch_later(tmp_path / "requirements.txt")
    else:
        touch_later(package / change if change != "Makefile" else tmp_path / "Makefile")
    # --symlink-install links the Python package folders: their modules need no build
    assert colcon_would_run(tmp_path) is not python_only


def test_pip_shows_its_progress():
    recipe = dry_run("-B", "setup").stdout
    assert "pip install" in recipe
    assert "--quiet" not in recipe and "-q " not in recipe
