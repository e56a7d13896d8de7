"""The composed mode's glue without ROS: the controller's loop work runs before every wait of
the simulator's loop, and bounds it; the last state of a run is answered with the simulator
out of the executor."""

from rhothetaphi_bringup.composed import ControllerPolling, answer_last_state


class FakeExecutor:
    def __init__(self, on_spin=None):
        self.waits = []
        self.removed = []
        self.on_spin = on_spin

    def spin_once(self, timeout_sec):
        self.waits.append(timeout_sec)
        if self.on_spin:
            self.on_spin()

    def remove_node(self, node):
        self.removed.append(node)


class FakeController:
    def __init__(self, bound):
        self.bound = bound
        self.polls = 0
        self.stop_requested = False
        self.counts = {"states": 5, "rejected": 0}

    def poll(self, now):
        self.polls += 1
        return self.bound


def test_each_wait_polls_the_controller_and_is_bounded_by_its_watchdog():
    executor, controller = FakeExecutor(), FakeController(bound=0.02)
    polling = ControllerPolling(executor, controller)
    polling.spin_once(timeout_sec=0.05)  # the simulator's lockstep wait
    polling.spin_once(timeout_sec=0.0004)  # a realtime wait to the next tick
    assert controller.polls == 2
    assert executor.waits == [0.02, 0.0004]
    assert polling.removed == []  # everything else is the executor's


def test_the_last_state_is_answered_without_the_simulator():
    controller = FakeController(bound=0.05)
    answers = iter([False, True])

    def spin():
        if next(answers):
            controller.counts["states"] += 1

    executor = FakeExecutor(on_spin=spin)
    answer_last_state(executor, "simulator", controller, timeout=5.0)
    assert executor.removed == ["simulator"]
    assert len(executor.waits) == 2 and controller.counts["states"] == 6


def test_no_answer_ends_the_wait_at_the_timeout():
    controller = FakeController(bound=0.05)
    executor = FakeExecutor()
    answer_last_state(executor, "simulator", controller, timeout=0.0)
    assert executor.waits == []
