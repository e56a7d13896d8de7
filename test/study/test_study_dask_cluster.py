"""The study on a real Dask cluster, and a killed study process resumed (issue 21 item 4).

`dask scheduler` and two `dask worker` processes (no nanny: a killed worker stays dead), placed
two ways: all on RHOTHETAPHI_DASK_TEST_HOST (default 127.0.0.1) with free ports, and on two
hosts (network namespaces joined by a veth pair, test/integration/netns.py): the scheduler and
one worker on host a, the other worker and the study itself on host b, every address one the
test assigns on the pair (skipped, saying why, where namespaces cannot be made).  Every process
is started by this test, known by its PID and killed on every exit path (the namespaces are
deleted with what still runs in them); every wait is bounded.  The study is 40 reach runs of
RHOTHETAPHI's plane goals, 0.5 s each (cheap); it must equal the serial run byte for byte, also
when one worker is killed mid-way (its tasks rerun on the other).
"""

import json
import os
import re
import signal
import socket
import sys
import time
from pathlib import Path

import pytest
from procutil import ManagedProcess
from rhothetaphi_bringup.reach_core import REACH_COLUMNS, reach_row
from rhothetaphi_bringup.study import reach_tasks, summary_table
from rhothetaphi_bringup.study_runner import Backend, read_rows, run_study

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "integration"))
import netns  # noqa: E402  (the two hosts of test_two_hosts.py: one home, test/integration)

pytestmark = [pytest.mark.slow, pytest.mark.timeout(900)]

HOST = os.environ.get("RHOTHETAPHI_DASK_TEST_HOST", "127.0.0.1")
DASK = Path(sys.executable).parent / "dask"
TARGETS, SEED, DURATION = 40, 11, 0.5
STUDY = ["reach", "--robot", "rhothetaphi", "--targets", str(TARGETS), "--seed", str(SEED)]
STUDY += ["--duration", str(DURATION)]
#: The Dask scheduler's port on host a: the namespace is the test's own, so nothing holds it.
NETNS_PORT = 8786


def source_env() -> dict:
    """The src/ packages on PYTHONPATH (as conftest puts them on sys.path), one BLAS thread."""
    paths = [p for p in sys.path if Path(p).name.startswith("rhothetaphi_") and "src" in p]
    return {
        "PYTHONPATH": os.pathsep.join([*paths, os.environ.get("PYTHONPATH", "")]),
        "OMP_NUM_THREADS": "1",
        "OPENBLAS_NUM_THREADS": "1",
    }


def free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


class Placement:
    """Where the scheduler, the workers w1 and w2 and the study client run: all on HOST of
    this machine (hosts None), or on the two hosts of `hosts` (netns.TwoHosts) as ON says."""

    ON = {"scheduler": "a", "w1": "a", "w2": "b", "study": "b"}

    def __init__(self, hosts: netns.TwoHosts | None = None, port: int = 0):
        self.hosts = hosts
        self.port = port  # the scheduler's

    def address(self, role: str) -> str:
        return self.hosts.address[self.ON[role]] if self.hosts else HOST

    @property
    def scheduler(self) -> str:
        return f"tcp://{self.address('scheduler')}:{self.port}"

    def start(self, role: str, argv: list[str], name: str) -> ManagedProcess:
        if self.hosts is None:
            return ManagedProcess(argv, env=source_env(), name=name)
        return self.hosts.process(self.ON[role], argv, name, env=source_env())


LOOPBACK = Placement()


@pytest.fixture(scope="module")
def serial_reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial") / "reach.csv"
    study = reach_tasks("rhothetaphi", "plane", TARGETS, SEED, DURATION)
    rows = run_study(reach_row, study, out, REACH_COLUMNS, Backend(serial=True), False)
    return out.read_bytes(), summary_table(rows)


@pytest.fixture(params=["loopback", pytest.param("two-hosts", marks=pytest.mark.twohost)])
def placement(request):
    """A Placement; the two hosts' namespaces removed, with what runs there, on every exit."""
    if request.param == "loopback":
        yield Placement(port=free_port())
        return
    reason = netns.available()
    if reason:
        pytest.skip(f"a cluster on two hosts needs network namespaces: {reason}")
    hosts = netns.TwoHosts(tag=f"d{os.getpid()}")
    try:
        yield Placement(hosts, NETNS_PORT)
    finally:
        hosts.close()


@pytest.fixture
def cluster(placement):
    """(placement, {name: worker ManagedProcess}); all stopped by PID afterwards."""
    if not DASK.is_file():
        pytest.skip(f"no dask command at {DASK} (requirements.txt: distributed)")
    processes: list[ManagedProcess] = []
    try:
        scheduler = placement.start(
            "scheduler",
            [
                str(DASK),
                "scheduler",
                "--host",
                placement.address("scheduler"),
                "--port",
                str(placement.port),
                "--no-dashboard",
            ],
            "dask-scheduler",
        )
        processes.append(scheduler)
        scheduler.wait_for_line(lambda line: "Scheduler at:" in line, timeout=60)
        workers = {}
        for name in ("w1", "w2"):
            worker = placement.start(
                name,
                [
                    str(DASK),
                    "worker",
                    placement.scheduler,
                    "--name",
                    name,
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--no-dashboard",
                    "--host",
                    placement.address(name),
                ],
                f"dask-worker-{name}",
            )
            processes.append(worker)
            workers[name] = worker
        for worker in workers.values():
            worker.wait_for_line(lambda line: "Registered to:" in line, timeout=60)
        yield placement, workers
    finally:
        for process in reversed(processes):
            process.stop(signal.SIGKILL, timeout=10)


def study_cli(out, *extra, placement: Placement = LOOPBACK) -> ManagedProcess:
    argv = [sys.executable, "-m", "rhothetaphi_bringup.study", *STUDY, "--out", str(out)]
    return placement.start("study", [*argv, *extra], "study")


#: Run on a client of the cluster: {worker address: tasks it executed}.
EXECUTED = (
    "import json, sys\n"
    "from distributed import Client\n"
    "with Client(sys.argv[1], timeout='20s') as client:\n"
    "    print(json.dumps(client.run(lambda dask_worker: dask_worker.state.executed_count)))\n"
)


def executed_per_worker(placement: Placement) -> dict[str, int]:
    """{worker address: tasks executed}, asked of the scheduler from the study's host."""
    process = placement.start(
        "study", [sys.executable, "-c", EXECUTED, placement.scheduler], "executed"
    )
    try:
        wait_exit(process, timeout=60)
        return json.loads(process.wait_for_line(lambda line: line.startswith("{"), timeout=5))
    finally:
        process.stop(signal.SIGKILL)


def wait_exit(process: ManagedProcess, timeout: float) -> int:
    deadline = time.monotonic() + timeout
    while not process.exited(timeout=1.0):
        if time.monotonic() > deadline:
            process.stop(signal.SIGKILL)
            raise TimeoutError(f"{process.name} did not finish in {timeout} s\n{process.output()}")
        time.sleep(0.2)
    return process.proc.returncode


def rows_in(path) -> int:
    return len(read_rows(path)[1]) if Path(path).exists() else 0


def wait_rows(path, count, process, timeout) -> int:
    deadline = time.monotonic() + timeout
    while (n := rows_in(path)) < count:
        assert process.proc.poll() is None, f"{process.name} exited early\n{process.output()}"
        assert time.monotonic() < deadline, f"{n} rows after {timeout} s\n{process.output()}"
        time.sleep(0.05)
    return n


def table_of(output: str) -> str:
    lines = output.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| arm |"))
    return "\n".join(lines[start:]) + "\n"


def test_cluster_study_equals_serial_and_survives_a_killed_worker(
    cluster, serial_reference, tmp_path
):
    placement, workers = cluster
    reference, table = serial_reference

    out = tmp_path / "cluster.csv"
    process = study_cli(out, "--scheduler", placement.scheduler, placement=placement)
    try:
        assert wait_exit(process, timeout=400) == 0, process.output()
    finally:
        process.stop(signal.SIGKILL)
    assert out.read_bytes() == reference
    assert table_of(process.output()) == table
    executed = executed_per_worker(placement)
    print(f"tasks per worker: {executed}")
    hosts = {address.rsplit(":", 1)[0] for address in executed}
    assert hosts == {f"tcp://{placement.address(w)}" for w in workers}, executed
    assert len(executed) == 2 and sum(executed.values()) == TARGETS, executed
    assert min(executed.values()) > 0, f"a worker ran no task: {executed}"

    out = tmp_path / "killed.csv"
    process = study_cli(out, "--scheduler", placement.scheduler, placement=placement)
    try:
        at_kill = wait_rows(out, 3, process, timeout=240)
        workers["w2"].stop(signal.SIGKILL, timeout=10)  # mid-study, its tasks in flight
        assert wait_exit(process, timeout=400) == 0, process.output()
    finally:
        process.stop(signal.SIGKILL)
    assert at_kill < TARGETS  # it was killed mid-way
    assert out.read_bytes() == reference
    assert table_of(process.output()) == table


def test_killed_study_process_resumes_without_recomputing(serial_reference, tmp_path):
    reference, table = serial_reference
    out = tmp_path / "resumed.csv"
    process = study_cli(out, "--serial")
    try:
        wait_rows(out, 4, process, timeout=240)
        os.killpg(process.proc.pid, signal.SIGKILL)  # the study process, mid-write maybe
        process.proc.wait(timeout=10)
    finally:
        process.stop(signal.SIGKILL)
    kept = out.read_bytes()
    done = rows_in(out)
    assert 4 <= done < TARGETS
    process = study_cli(out, "--workers", "2")
    try:
        assert wait_exit(process, timeout=400) == 0, process.output()
    finally:
        process.stop(signal.SIGKILL)
    final = out.read_bytes()
    assert final == reference
    assert final.startswith(kept[: kept.rfind(b"\n") + 1])  # the done rows untouched
    resumed = re.findall(r"(\d+)/(\d+) \((\d+) resumed\)", process.output())
    assert resumed and resumed[-1] == (str(TARGETS), str(TARGETS), str(done))
    assert table_of(process.output()) == table
