"""Two demos at once (issue 9 item 7): a second one on a domain in use refuses, naming what it
found, before it starts anything; two in one second get run folders of their own."""

import os
from datetime import datetime

import pytest
from rhothetaphi_bringup.demo import new_run_dir

STAMP = datetime(2026, 12, 15, 17, 40, 0)


def test_runs_started_in_the_same_second_get_their_own_folders(tmp_path):
    first = new_run_dir(tmp_path, lockstep=False, now=STAMP)
    second = new_run_dir(tmp_path, lockstep=False, now=STAMP)
    third = new_run_dir(tmp_path, lockstep=False, now=STAMP)
    assert [p.name for p in (first, second, third)] == [
        "20261215-174000",
        "20261215-174000-2",
        "20261215-174000-3",
    ]
    assert new_run_dir(tmp_path, lockstep=True, now=STAMP).name == "20261215-174000-lockstep"
    assert new_run_dir(tmp_path, lockstep=True, now=STAMP).name == "20261215-174000-lockstep-2"
    assert all(p.is_dir() for p in (first, second, third))


def test_a_demo_refuses_a_domain_where_a_simulator_runs(tmp_path):
    pytest.importorskip("rclpy")
    pytest.importorskip("rhothetaphi_msgs")
    from procutil import python_process

    squatter = python_process(
        [
            "-c",
            "import rclpy, signal, time\n"
            "rclpy.init(); node = rclpy.create_node('simulator'); print('up', flush=True)\n"
            "signal.signal(signal.SIGINT, lambda *_: exit(0)); time.sleep(120)",
        ],
        name="squatter",
    )
    try:
        squatter.wait_for_line(lambda line: line == "up", timeout=30)
        demo = python_process(
            [
                "-m",
                "rhothetaphi_bringup.demo",
                "--out",
                str(tmp_path / "runs"),
                "--duration",
                "1",
                "--retarget-time",
                "-1",
            ],
            name="demo",
            env={"RHOTHETAPHI_DISCOVERY_WAIT": "5"},
        )
        try:
            demo.proc.wait(timeout=60)
        finally:
            code = demo.stop()
    finally:
        squatter.stop()
    output = "\n".join(demo.lines)
    assert code == 2, output
    domain = os.environ["ROS_DOMAIN_ID"]
    assert f"ROS_DOMAIN_ID {domain} is in use: /simulator is already running" in output
    assert "Traceback" not in output
    assert not (tmp_path / "runs").exists()  # nothing started, no folder made
