"""The fast test loop (`make test`) and the full one (`make test-all`): what each runs, and the
test-run settings that make them fast without hiding anything from CI.

- `make test` leaves out exactly the `heavy` cases listed in fast_loop.HEAVY, every one of which
  names a test that exists; `make test-all` and CI run them.
- Both run on pytest-xdist workers, each on a ROS domain of its own.
- A test run skips the nodes' 1 s watch for a duplicate name (its domain is private), while
  the nodes' default stays 1 s.
"""

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import fast_loop
import pytest

REPO = Path(__file__).resolve().parents[2]


def dry_run(*args: str) -> str:
    # not the variables of a make that runs this test (`make test-all TEST_JOBS=0` passes
    # TEST_JOBS on to every make below it through MAKEFLAGS)
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "TEST_JOBS")}
    env.pop("MAKELEVEL", None)
    result = subprocess.run(
        ["make", "-n", *args], cwd=REPO, capture_output=True, text=True, timeout=60, env=env
    )
    assert result.returncode == 0, result.stderr
    return result.stdout


def pytest_line(make_output: str) -> str:
    (line,) = [line for line in make_output.splitlines() if "-m pytest" in line]
    return line


def test_every_heavy_entry_names_a_test_that_exists():
    assert fast_loop.HEAVY, "make test would be the whole suite"
    for nodeid in sorted(fast_loop.HEAVY):
        path, _, name = nodeid.partition("::")
        source = REPO / path
        assert source.is_file(), f"{nodeid}: no file {path}"
        functions = {
            node.name
            for node in ast.walk(ast.parse(source.read_text()))
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        }
        assert name.split("[", 1)[0] in functions, f"{nodeid}: no test {name} in {path}"


def test_every_heavy_entry_says_why_it_may_wait_for_test_all():
    for nodeid, reason in fast_loop.HEAVY.items():
        assert len(reason.split()) >= 4, f"{nodeid}: say what faster test covers it"


def test_make_test_leaves_out_the_heavy_cases_and_make_test_all_runs_everything():
    fast = pytest_line(dry_run("test"))
    full = pytest_line(dry_run("test-all"))
    assert '-m "not heavy"' in fast
    assert "-m " not in full.replace("python -m pytest", "")
    for line in (fast, full):
        # a worker per core, as `nproc` counts them here (it honours OMP_NUM_THREADS, which
        # a test worker may have set for its numerical libraries)
        cores = subprocess.run(["nproc"], capture_output=True, text=True, check=True).stdout
        assert f"-n {cores.strip()} --dist loadgroup" in line, line
    assert "-n " not in pytest_line(dry_run("test", "TEST_JOBS=0"))


def test_ci_runs_the_full_suite_one_test_at_a_time_and_the_load_tests():
    ci = (REPO / ".ci" / "run").read_text()
    commands = re.findall(r"^timeout [^\n]* make ([a-z-]+)", ci, re.MULTILINE)
    assert commands == ["test-all", "test-load"], commands
    assert "make test-all TEST_JOBS=0" in ci  # the fast subset is in it


def test_this_run_skips_the_duplicate_watch_and_the_nodes_default_stays_one_second(
    monkeypatch,
):
    from rhothetaphi_ros.ros_parameters import DUPLICATE_NODE_WAIT, discovery_wait

    assert os.environ["RHOTHETAPHI_DISCOVERY_WAIT"] == fast_loop.TEST_DISCOVERY_WAIT == "0"
    assert discovery_wait() == 0.0
    monkeypatch.delenv("RHOTHETAPHI_DISCOVERY_WAIT")
    assert discovery_wait() == DUPLICATE_NODE_WAIT == 1.0


PROBE_DIR = "RHOTHETAPHI_TEST_DOMAIN_PROBE"


def test_domain_probe():
    """Run by the next test on every xdist worker: writes this worker's domain."""
    folder = os.environ.get(PROBE_DIR)
    if not folder:
        pytest.skip("a probe of test_each_xdist_worker_reserves_a_domain_of_its_own")
    worker = os.environ.get("PYTEST_XDIST_WORKER", "none")
    (Path(folder) / worker).write_text(os.environ["ROS_DOMAIN_ID"])


def test_each_xdist_worker_reserves_a_domain_of_its_own(tmp_path):
    pytest.importorskip("xdist")
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")}  # not a worker
    env[PROBE_DIR] = str(tmp_path)
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-n",
            "2",
            "--dist",
            "each",
            "-q",
            "-p",
            "no:cacheprovider",
            f"{Path(__file__).relative_to(REPO)}::test_domain_probe",
        ],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    domains = {path.name: path.read_text() for path in tmp_path.iterdir()}
    assert sorted(domains) == ["gw0", "gw1"], result.stdout
    assert len(set(domains.values())) == 2, domains
    assert os.environ["ROS_DOMAIN_ID"] not in domains.values(), domains


def test_the_tests_of_sched_fifo_loops_share_one_worker_and_the_rest_do_not():
    assert fast_loop.xdist_group("test/integration/test_lockstep.py::test_x") == (
        fast_loop.SCHED_FIFO_GROUP
    )
    assert fast_loop.xdist_group("test/demo/test_demo.py::test_x[a]") == fast_loop.SCHED_FIFO_GROUP
    assert fast_loop.xdist_group("test/model/test_urdf.py::test_x") is None
    assert fast_loop.xdist_group("test/nodes/test_param_set_cli.py::test_x") is None
    assert fast_loop.xdist_group("test/nodes/test_watch.py::test_x") == fast_loop.SCHED_FIFO_GROUP
    for path in fast_loop.SCHED_FIFO_PATHS:  # a folder, or a file: renamed, it would fall out
        assert (REPO / path).is_dir() if path.endswith("/") else (REPO / path).is_file(), path


def test_every_test_file_that_starts_a_sched_fifo_process_is_in_the_group():
    """A test file outside the group that starts the simulator, the controller, the composed
    process or the recorder as a process (each at SCHED_FIFO by default) is a busy neighbour
    for the group's realtime loops (issue 19: 165 ticks missed beside test_watch.py)."""
    starts = re.compile(  # a module run as a process (quoted), an rtp_run line, a helper call
        r"[\"'](?:rhothetaphi_sim\.simulator_node|rhothetaphi_control\.controller_node|"
        r"rhothetaphi_bringup\.composed|rhothetaphi_recording\.recorder)[\"']|"
        r"rtp_run rhothetaphi_(?:sim simulator|control controller|bringup composed)|"
        r"start_(?:simulator|controller|composed)\("
    )
    #: start only nodes that refuse their start or run at normal scheduling (the reason)
    exempt = {
        "test/nodes/test_parameter_file_checks.py": "bad files: exit 2; realtime_priority:=0",
        "test/bag/test_recorder_cli.py": "a recorder that refuses its output folder: exit 1",
        "test/workspace/test_env_sh.py": "a simulator held at t = 0 (hold_at:=0.0): no loop runs",
        "test/description/test_description_package.py": "imports the node modules only",
    }
    outside = []
    for path in sorted((REPO / "test").rglob("test_*.py")):
        nodeid = str(path.relative_to(REPO))
        grouped = fast_loop.xdist_group(nodeid + "::x") is not None
        if not grouped and nodeid not in exempt and starts.search(path.read_text()):
            outside.append(nodeid)
    assert outside == [], outside


def test_a_node_that_never_gets_ready_is_stopped_not_left_running(monkeypatch):
    """A failed start used to leave the node running (at SCHED_FIFO, for ever without a
    duration): 4 such nodes of failed tests took a core of this machine for 8 minutes."""
    sys.path.insert(0, str(REPO / "test" / "integration"))
    import procutil
    import rosutil

    started = []

    def hung(args, name=None, **kwargs):
        process = procutil.ManagedProcess(
            [sys.executable, "-c", "import time; time.sleep(120)"], name=name
        )
        started.append(process)
        return process

    monkeypatch.setattr(rosutil, "python_process", hung)
    with pytest.raises(TimeoutError):
        rosutil.start_node("no.module", "none.yaml", "hung", {}, timeout=0.5)
    (process,) = started
    assert process.proc.poll() is not None, "the node was left running"
