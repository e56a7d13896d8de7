"""Real-time scheduling by default, and what a node does without the privilege.

Run as a process without CAP_SYS_NICE / CAP_IPC_LOCK and with rtprio 0 (setpriv, prlimit),
a node must say once what it could not get and how to grant it, and run on.
"""

import os
import shutil
import sys
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

from procutil import ManagedProcess  # noqa: E402
from rosutil import SIMULATOR_YAML, start_simulator, stop_cleanly  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def scheduler_of(pid: int) -> str:
    for line in Path(f"/proc/{pid}/sched").read_text().splitlines():
        if line.startswith("policy"):
            return line.split(":")[1].strip()
    return "?"


@pytest.mark.skipif(os.geteuid() != 0, reason="SCHED_FIFO needs the privilege this test has")
def test_the_simulator_runs_under_sched_fifo_50_with_memory_locked_by_default():
    simulator = start_simulator()
    try:
        ready = simulator.last_json(lambda r: r.get("event") == "ready")
        assert ready["scheduling"].startswith("SCHED_FIFO priority 50")
        assert ready["memory"] == "memory locked"
        assert scheduler_of(simulator.proc.pid) == "1"  # SCHED_FIFO
        status = Path(f"/proc/{simulator.proc.pid}/status").read_text()
        locked_kb = int(next(li for li in status.splitlines() if li.startswith("VmLck")).split()[1])
        assert locked_kb > 10_000
    finally:
        stop_cleanly(simulator)


@pytest.mark.skipif(
    os.geteuid() != 0 or not (shutil.which("setpriv") and shutil.which("prlimit")),
    reason="needs root, setpriv and prlimit to drop the privilege",
)
def test_without_the_privilege_the_node_warns_once_with_the_fix_and_runs():
    argv = [
        "prlimit",
        "--rtprio=0",
        "--memlock=65536",  # 64 KiB
        "setpriv",
        "--inh-caps=-sys_nice,-ipc_lock",
        "--bounding-set=-sys_nice,-ipc_lock",
        sys.executable,
        "-m",
        "rhothetaphi_sim.simulator_node",
        "--ros-args",
        "--params-file",
        SIMULATOR_YAML,
    ]
    simulator = ManagedProcess(argv, name="simulator-unprivileged")
    try:
        ready = simulator.wait_for_json(lambda r: r.get("event") == "ready", timeout=60)
        assert ready["scheduling"] == "normal scheduling"
        assert ready["memory"] == "memory not locked"
        output = "\n".join(simulator.lines)
        assert output.count("SCHED_FIFO 50 refused") == 1
        assert "rtprio" in output and "CAP_SYS_NICE" in output
        assert "mlockall" in output and "CAP_IPC_LOCK" in output
        assert scheduler_of(simulator.proc.pid) == "0"  # SCHED_OTHER
    finally:
        stop_cleanly(simulator)


@pytest.mark.skipif(os.geteuid() != 0, reason="SCHED_FIFO needs the privilege this test has")
def test_the_recorder_runs_below_the_loop(tmp_path):
    from procutil import python_process

    recorder = python_process(
        ["-m", "rhothetaphi_recording.recorder", "--all", "-o", str(tmp_path / "bag"), "-d", "1"],
        name="recorder",
    )
    line = recorder.wait_for_line(lambda text: text.startswith("recorder: "), timeout=60)
    assert line.startswith("recorder: SCHED_FIFO priority 40"), line
    recorder.proc.wait(timeout=30)
    assert recorder.stop() == 0
