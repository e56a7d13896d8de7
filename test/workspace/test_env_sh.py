"""env.sh: the built workspace in a fresh bash, and `rtp_run` (what `ros2 run` does)."""

import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def bash(command: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", "-c", f"source {REPO}/env.sh >/dev/null && {command}"],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_env_sh_gives_rclpy_our_messages_and_localhost_discovery():
    result = bash(
        'python -c "import rclpy, rhothetaphi_msgs.msg as m; '
        'print(m.ControllerState.__name__)"; echo "$ROS_AUTOMATIC_DISCOVERY_RANGE"'
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["ControllerState", "LOCALHOST"]


def test_rtp_run_finds_installed_executables():
    result = bash("rtp_run rhothetaphi_control param_set --help")
    assert result.returncode == 0, result.stderr
    assert "usage: param_set" in result.stdout


def test_rtp_run_names_what_is_missing():
    result = bash("rtp_run rhothetaphi_sim no_such_tool")
    assert result.returncode == 1
    assert "no executable 'no_such_tool' in package 'rhothetaphi_sim'" in result.stderr
