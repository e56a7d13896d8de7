"""Each run reserves a ROS domain of its own."""

import os
import subprocess
import sys

import pytest

from rhothetaphi_ros import ros_domain


def test_this_run_holds_its_domain():
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    held = int(os.environ["ROS_DOMAIN_ID"])
    assert held in ros_domain.DOMAIN_RANGE
    assert ros_domain.reserve_domain_id() != held  # a second reservation gets another


def test_another_process_gets_another_domain():
    env = {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}
    code = "from rhothetaphi_ros.ros_domain import ensure_domain; print(ensure_domain())"
    result = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
        check=True,
    )
    assert int(result.stdout.split()[-1]) != int(os.environ["ROS_DOMAIN_ID"])


def test_an_explicit_domain_is_kept(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "77")
    assert ros_domain.ensure_domain() == 77


@pytest.mark.parametrize("value", ["abc", "-1", "233", "4.5"])
def test_an_unusable_explicit_domain_is_named(monkeypatch, value):
    monkeypatch.setenv("ROS_DOMAIN_ID", value)
    with pytest.raises(ValueError, match=f"ROS_DOMAIN_ID={value!r}.*0-232"):
        ros_domain.ensure_domain()
