"""`watch`: the running loop in a terminal, beside a real run (the composed executable,
realtime), on a pty (redrawn in place, Ctrl-C exits 0), on a pipe (plain lines) and `--once`."""

import os
import pty
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")

from procutil import python_process  # noqa: E402

from rhothetaphi_bringup import watch  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / "src/rhothetaphi_bringup/config"
WATCH = [sys.executable, "-m", "rhothetaphi_bringup.watch"]


# --- ROS-free -----------------------------------------------------------------------------


def test_missed_ticks_are_the_gaps_between_stamps():
    gaps = watch.TickGaps()
    for stamp in (0.002, 0.004, 0.006, 0.012, 0.014, 0.020):  # 2 + 2 ticks missed
        gaps.add(stamp)
    assert (gaps.received, gaps.missed, gaps.period) == (6, 4, pytest.approx(0.002))
    gaps.add(0.001)  # a new run (reset clock): starts over
    gaps.add(0.003)
    assert gaps.missed == 0


def test_the_stamp_is_read_from_the_serialized_joint_state():
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    message = JointState(name=["a"], position=[1.0])
    message.header.stamp.sec, message.header.stamp.nanosec = 12, 345_000_000
    assert watch.cdr_header_stamp(serialize_message(message)) == pytest.approx(12.345)


def test_the_view_shows_t_v_errors_converged_ticks_and_brakes():
    view = watch.View()
    assert view.lines() == ["waiting for /controller/state and /joint_states ..."]
    for stamp in (1.000, 1.002, 1.008):
        view.joint_state(stamp)
    view.controller_state(1.0, [0.5], [0.6], [0.1, 0.2], [0.1, 0.25], 2e-3, 1e-4, False)
    view.status("brake", True)
    head, y_row, z_row, ticks = view.lines()
    assert head.startswith("t = 1.008 s   V = 2.000e-03 J   T = 1.000e-04 J   converged: no")
    assert y_row == "y - Y^f  y1 -1.000e-01"
    assert z_row == "z - Z^f  z1 +0.000e+00  z2 -5.000e-02"
    assert ticks.startswith("ticks: 3 states received, 2 missed")
    assert "brakes: 1" in ticks and "braked: YES" in ticks


def test_once_without_a_run_says_so_in_one_line():
    """Before the module's run starts (the tests run in file order), on this run's domain."""
    result = subprocess.run(
        [*WATCH, "--once", "--timeout", "1"], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 1
    assert result.stdout == ""
    assert result.stderr.startswith("watch: no message on /controller/state within 1 s")
    assert result.stderr.count("\n") == 1


# --- beside a run -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def run():
    process = python_process(
        [
            "-m",
            "rhothetaphi_bringup.composed",
            "--ros-args",
            "--params-file",
            str(CONFIG / "simulator.yaml"),
            "--params-file",
            str(CONFIG / "controller.yaml"),
            "-p",
            "simulator:duration:=600.0",
        ],
        name="composed",
    )
    try:
        process.wait_for_json(lambda r: r.get("event") == "ready", timeout=60)
        process.wait_for_json(lambda r: r.get("event") == "ready", timeout=60)
        yield process
    finally:
        process.stop()


def test_once_prints_one_snapshot_and_exits_0(run):
    result = subprocess.run(
        [*WATCH, "--once", "--timeout", "60"], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 4 and "\x1b" not in result.stdout
    assert lines[0].startswith("t = ") and " V = " in lines[0] and "converged: " in lines[0]
    assert lines[1].startswith("y - Y^f  y1 ") and lines[2].startswith("z - Z^f  z1 ")
    # the line's fields, not the run's count: the run may brake once (a >50 ms command gap of
    # a loaded machine: seen in a fresh-clone make test on xdist, "brakes: 1 ... last event:
    # release"); what watch counts is tested on synthetic events above
    assert re.search(r"ticks: \d+ states received, \d+ missed \(\d+\.\d+ %\)", lines[3]), lines
    assert re.search(r"brakes: \d+   braked: (no|YES)", lines[3]), lines


def test_on_a_pipe_it_prints_plain_lines_and_sigint_exits_0(run):
    process = subprocess.Popen(
        [*WATCH, "--rate", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        # a line every 0.5 s: "waiting for ..." until discovery, then the loop's lines
        lines = [process.stdout.readline()]
        deadline = time.monotonic() + 60
        while not lines[-1].startswith("t = ") and lines[-1] and time.monotonic() < deadline:
            lines.append(process.stdout.readline())
        process.send_signal(signal.SIGINT)
        rest, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, err
    assert "Traceback" not in err
    for line in lines:
        assert "\x1b" not in line and line.count("\n") == 1
    assert " | y - Y^f  y1 " in lines[-1] and lines[-1].startswith("t = "), lines


def test_on_a_terminal_it_redraws_in_place_and_ctrl_c_exits_0(run):
    pid, fd = pty.fork()
    if pid == 0:  # the child: watch on the pty
        os.execv(sys.executable, [*WATCH, "--rate", "4"])
    output = b""
    deadline = time.monotonic() + 90
    while output.count(b"\x1b[4F") < 2 and time.monotonic() < deadline:  # two redraws
        ready, _, _ = select.select([fd], [], [], 0.2)
        if ready:
            output += os.read(fd, 65536)
    os.write(fd, b"\x03")  # Ctrl-C: the terminal sends SIGINT
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        ready, _, _ = select.select([fd], [], [], 0.2)
        if ready:
            try:
                chunk = os.read(fd, 65536)
            except OSError:  # EIO: the child closed the pty
                break
            if not chunk:
                break
            output += chunk
    _, status = os.waitpid(pid, 0)
    os.close(fd)
    text = output.decode(errors="replace")
    assert os.waitstatus_to_exitcode(status) == 0, text[-2000:]
    assert "\x1b[4F" in text and "\x1b[2Kt = " in text, text[-2000:]
    assert "Traceback" not in text
