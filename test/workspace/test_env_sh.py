"""env.sh: the built workspace in a fresh bash, and `rtp_run` (what `ros2 run` does)."""

import os
import subprocess
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def bash(command: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", "-c", f"source {REPO}/env.sh >/dev/null || exit 99\n{command}"],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "TMPDIR_OUT": str(Path(tempfile.mkdtemp()) / "out.log")},
    )


def test_env_sh_gives_rclpy_our_messages_and_localhost_discovery():
    result = bash(
        'python -c "import rclpy, rhothetaphi_msgs.msg as m; '
        'print(m.ControllerState.__name__)"; echo "$ROS_AUTOMATIC_DISCOVERY_RANGE"'
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["ControllerState", "LOCALHOST"]


def test_rtp_run_finds_installed_executables():
    result = bash("rtp_run rhothetaphi_bringup param_set --help")
    assert result.returncode == 0, result.stderr
    assert "usage: param_set" in result.stdout


def test_rtp_run_names_what_is_missing():
    result = bash("rtp_run rhothetaphi_sim no_such_tool")
    assert result.returncode == 1
    assert "no executable 'no_such_tool' in package 'rhothetaphi_sim'" in result.stderr


def test_rtp_run_in_the_background_can_be_stopped_through_its_pid():
    # `rtp_run ... &` then `kill -INT $!` must reach the node itself (the script execs it).
    result = bash(
        'rtp_run rhothetaphi_sim simulator --ros-args -p hold_at:=0.0 > "$TMPDIR_OUT" 2>&1 & '
        'pid=$!; for i in $(seq 100); do grep -q ready "$TMPDIR_OUT" && break; sleep 0.1; done; '
        'kill -INT $pid; wait $pid; echo "rc=$?"; cat "$TMPDIR_OUT"'
    )
    assert "rc=0" in result.stdout, result.stdout + result.stderr
    assert '"event": "stopped"' in result.stdout
