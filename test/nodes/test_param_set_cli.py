"""param_set's command line: a timeout that cannot end a wait is refused before any ROS call."""

import pytest

from rhothetaphi_control import param_set


@pytest.mark.parametrize("timeout", ["-1", "0", "nan", "inf"])
def test_timeout_must_be_positive_and_finite(timeout, capsys, monkeypatch):
    def must_not_run(*args, **kwargs):
        raise AssertionError("set_parameters called with a bad --timeout")

    monkeypatch.setattr(param_set, "set_parameters", must_not_run)
    with pytest.raises(SystemExit) as exit_info:
        param_set.main(["/controller", "y_goal", "[0.6]", "--timeout", timeout])
    assert exit_info.value.code == 2
    assert "--timeout" in capsys.readouterr().err
