"""The demo's command line, checked before any process starts (no ROS needed)."""

import pytest
from rhothetaphi_sim.demo import parse_args


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["--retarget-time", "nan"], "--retarget-time"),
        (["--timeout", "-5"], "--timeout"),
        (["--timeout", "0"], "--timeout"),
        (["--timeout", "nan"], "--timeout"),
    ],
)
def test_bad_numbers_are_refused_with_the_option_named(argv, named, capsys):
    with pytest.raises(SystemExit) as exit_info:
        parse_args(argv)
    assert exit_info.value.code == 2
    assert named in capsys.readouterr().err


def test_negative_retarget_time_still_means_no_goal_change():
    assert parse_args(["--retarget-time", "-1"]).retarget_time == -1.0
