"""The demo's arguments and start-up checks (no ROS needed), and one short run at 250 Hz."""

import signal

import pytest
from rhothetaphi_bringup.demo import parse_args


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


def test_lockstep_demo_at_250_hz_retargets_and_ends(tmp_path):
    """The demo's own timing follows the simulator file (not a built-in 500 Hz guess)."""
    pytest.importorskip("rclpy")
    pytest.importorskip("rhothetaphi_msgs")
    import json

    import yaml
    from procutil import python_process
    from rhothetaphi_ros.parameter_files import packaged_config_file

    settings = yaml.safe_load(packaged_config_file("simulator.yaml").read_text())
    settings["simulator"]["ros__parameters"]["publish_rate"] = 250.0
    simulator_file = tmp_path / "simulator_250hz.yaml"
    simulator_file.write_text(yaml.safe_dump(settings))
    out = tmp_path / "runs"
    process = python_process(
        [
            "-m",
            "rhothetaphi_bringup.demo",
            "--lockstep",
            "--duration",
            "1.0",
            "--retarget-time",
            "0.5",
            "--simulator-params",
            str(simulator_file),
            "--timeout",
            "60",
            "--out",
            str(out),
        ],
        name="demo",
    )
    try:
        process.proc.wait(timeout=120)
    finally:
        process.stop()
    assert process.proc.returncode == 0, process.output()
    (run,) = list(out.iterdir())
    summary = json.loads((run / "summary.json").read_text())
    assert [segment["y_goal"] for segment in summary["segments"]] == [[0.5], [0.6]]


def test_an_unusable_ros_domain_id_is_named_before_any_folder_is_made(
    tmp_path, monkeypatch, capsys
):
    from rhothetaphi_bringup.demo import main

    monkeypatch.setenv("ROS_DOMAIN_ID", "not-a-number")
    previous = signal.getsignal(signal.SIGTERM)  # main() installs its own SIGTERM handler
    try:
        assert main(["--out", str(tmp_path / "runs")]) == 2
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert "ROS_DOMAIN_ID='not-a-number'" in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


class _ReadyLine:
    def __init__(self, record):
        self.record = record

    def last_json(self, predicate):
        return self.record if predicate(self.record) else None


def test_state_period_is_the_controller_state_period_of_the_running_nodes():
    from rhothetaphi_bringup.demo import state_period

    def period(publish_rate, control_rate, divider):
        return state_period(
            {
                "simulator": _ReadyLine({"event": "ready", "publish_rate": publish_rate}),
                "controller": _ReadyLine(
                    {
                        "event": "ready",
                        "control_rate": control_rate,
                        "state_publish_divider": divider,
                    }
                ),
            }
        )

    assert period(500.0, 500.0, 1) == pytest.approx(0.002)
    assert period(250.0, 500.0, 1) == pytest.approx(0.004)  # a sample per state at most
    assert period(1000.0, 250.0, 1) == pytest.approx(0.004)
    assert period(500.0, 500.0, 10) == pytest.approx(0.02)  # one ControllerState in ten
