"""`reset`: the ~/reset Trigger client for machines without the ros2 CLI."""

import subprocess
import sys

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

from rosutil import start_simulator, stop_cleanly  # noqa: E402

pytestmark = [pytest.mark.ros]


def reset(*args):
    return subprocess.run(
        [sys.executable, "-m", "rhothetaphi_bringup.reset", *args],
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_reset_calls_the_simulator_service():
    simulator = start_simulator(name="simulator")
    try:
        result = reset()
        assert result.returncode == 0, result.stderr
        # as `ros2 service call /simulator/reset std_srvs/srv/Trigger` prints it
        lines = result.stdout.splitlines()
        start = lines.index("requester: making request: std_srvs.srv.Trigger_Request()")
        assert lines[start + 1 : start + 3] == ["", "response:"]
        assert lines[start + 3].startswith(
            "std_srvs.srv.Trigger_Response(success=True, message='reset to the initial state"
        )
        assert lines[start + 4 :] == [""]
    finally:
        stop_cleanly(simulator)


def test_reset_reports_a_missing_node_and_bad_timeout():
    missing = reset("/no_such_simulator", "--timeout", "0.5")
    assert missing.returncode == 2
    assert "no service /no_such_simulator/reset" in missing.stderr
    bad = reset("--timeout", "-1")
    assert bad.returncode == 2
    assert "--timeout must be a positive number" in bad.stderr
