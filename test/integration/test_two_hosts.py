"""The nodes on two hosts: simulator and recorder on host a, controller on host b.

The hosts are two network namespaces joined by a veth pair (netns.py): DDS crosses a real
interface, UDP only.  Checked here:

- lockstep with ROS_STATIC_PEERS (discovery range LOCALHOST, the other host named): released by
  `param_set` from host b, the recorded run is bit-identical to the offline loop, and so to the
  one-host lockstep run (test_lockstep.py), every state in the bag;
- realtime with SUBNET discovery: converges, re-targets by `param_set` from host a, the cable
  pulled for 1 s mid-run: the plant brakes within its command_timeout, resumes when the link
  is back and re-converges; `reset` from host b answers; every process ends cleanly.

Skipped, with the reason, where network namespaces cannot be made (not root, no iproute2).
Nothing leaves the namespaces: neither end of the veth pair is in the machine's namespace.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")
pytest.importorskip("rhothetaphi_msgs")

import netns  # noqa: E402
from rosutil import CONTROLLER_YAML, SIMULATOR_YAML, ros_overrides  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.twohost]
HERE = Path(__file__).resolve().parent
PROBE = str(HERE / "netns_probe.py")

_reason = netns.available()
if _reason:
    pytestmark.append(pytest.mark.skip(reason=f"two hosts need network namespaces: {_reason}"))


@pytest.fixture
def hosts():
    pair = netns.TwoHosts()
    try:
        yield pair
    finally:
        pair.close()


def node_argv(module: str, params_file: str, **overrides) -> list[str]:
    return [
        sys.executable,
        "-m",
        module,
        "--ros-args",
        "--params-file",
        params_file,
        *ros_overrides(overrides),
    ]


class Nodes:
    """One run across the hosts, as a with block: the recorder (given a bag), the simulator
    (with `simulator` overrides) and the probe (netns_probe.py, if asked) on host a, the
    controller on host b, all with the ROS environment `env`; ``ready()`` waits for both
    nodes.  On leaving the block every process is stopped (SIGINT, bounded) in STOP_ORDER and
    its output printed; ``codes`` {name: exit code} and ``statistics`` (the simulator's
    "stopped" record) are then read, and, when the block ended normally, no process may have
    printed a traceback."""

    STOP_ORDER = ("probe", "controller", "recorder", "simulator")

    def __init__(self, hosts, env: dict, bag: Path | None = None, probe=False, **simulator):
        self.processes = {}
        if bag is not None:
            recorder = [sys.executable, "-m", "rhothetaphi_recording.recorder", "--all"]
            self.processes["recorder"] = hosts.process(
                "a", [*recorder, "-o", str(bag)], "recorder", env
            )
        self.processes["simulator"] = hosts.process(
            "a",
            node_argv("rhothetaphi_sim.simulator_node", SIMULATOR_YAML, **simulator),
            "simulator",
            env,
        )
        if probe:
            self.processes["probe"] = hosts.process("a", [sys.executable, PROBE], "probe", env)
        self.processes["controller"] = hosts.process(
            "b",
            node_argv("rhothetaphi_control.controller_node", CONTROLLER_YAML),
            "controller",
            env,
        )
        self.codes: dict[str, int] = {}

    def __getitem__(self, name: str):
        return self.processes[name]

    def __enter__(self) -> Nodes:
        return self

    def ready(self) -> None:
        for name in ("simulator", "controller"):
            self[name].wait_for_json(lambda r: r.get("event") == "ready", timeout=60)
        if "recorder" in self.processes:
            self["recorder"].wait_for_line(
                lambda line: "recording /controller/state" in line, timeout=60
            )

    def __exit__(self, kind, error, trace) -> None:
        for name in self.STOP_ORDER:
            if name in self.processes:
                process = self.processes[name]
                self.codes[name] = process.stop(timeout=20.0)
                print(f"--- {name} (exit {self.codes[name]}) ---\n{process.output()}")
        if kind is None:
            for process in self.processes.values():
                assert "Traceback" not in "\n".join(process.lines), process.output()

    @property
    def statistics(self) -> dict:
        lines = self["simulator"].lines
        return json.loads(next(line for line in reversed(lines) if '"stopped"' in line))

    def all_exited_cleanly(self) -> bool:
        return set(self.codes) == set(self.processes) and not any(self.codes.values())


def tool(hosts, host: str, module: str, *args: str, env=None):
    """A command-line tool (param_set, reset) run to its end on `host`."""
    result = hosts.run(host, [sys.executable, "-m", module, *args], env=env, check=False)
    return result.returncode, (result.stdout + result.stderr).strip()


def param_set(hosts, host: str, node: str, name: str, value: str, env: dict) -> None:
    """`param_set node name value` on `host`, which must say it succeeded."""
    arguments = ("--timeout", "10", node, name, value)
    code, said = tool(hosts, host, "rhothetaphi_bringup.param_set", *arguments, env=env)
    assert (code, said) == (0, "Set parameter successful"), (host, node, name, value)


def recorded(bag: Path):
    from rhothetaphi_recording.transient import load_transient

    return load_transient(bag)


def test_lockstep_across_two_hosts_is_the_offline_loop_bit_for_bit(hosts, tmp_path):
    from rhothetaphi_bringup.offline import load_setup, run_closed_loop

    duration = 2.0
    env = hosts.env(discovery="LOCALHOST", static_peers=True)
    bag = tmp_path / "bag"
    lockstep = dict(mode="lockstep", hold_at=0.0, duration=duration, lockstep_resend_period=0.05)
    with Nodes(hosts, env, bag=bag, **lockstep) as nodes:
        nodes.ready()
        # The release goes over the link: param_set on host b, the simulator on host a.
        param_set(hosts, "b", "/simulator", "hold_at", "-1.0", env)
        statistics = nodes["simulator"].wait_for_json(
            lambda r: r.get("event") == "stopped", timeout=120
        )
        time.sleep(1.0)  # the last state and its controller state reach the recorder
    assert nodes.all_exited_cleanly(), nodes.codes
    assert statistics["sim_time"] == duration

    run = recorded(bag)
    samples = round(duration / 0.002) + 1
    assert run.position.shape == (samples, 3), "the bag lacks states"
    robot, parameters, settings, _ = load_setup("", CONTROLLER_YAML, SIMULATOR_YAML)
    offline = run_closed_loop(robot, parameters, settings, duration)
    np.testing.assert_array_equal(run.position, offline.q)
    np.testing.assert_array_equal(run.velocity, offline.qd)
    assert len(run.state_time) >= samples - 1  # a controller state per answered state
    print(f"round trip over the link (lockstep): {statistics['latency']}")


def settled(record: dict, goal_y: float, tolerance=1e-4) -> bool:
    return (
        record.get("converged") is True
        and abs(record["y"][0] - goal_y) < tolerance
        and abs(record["z"][0] - math.pi / 4) < tolerance
        and abs(record["z"][1] - 0.634) < tolerance
    )


def test_realtime_across_two_hosts_converges_retargets_and_brakes_on_a_pulled_cable(
    hosts, tmp_path
):
    env = hosts.env()  # SUBNET
    bag = tmp_path / "bag"
    with Nodes(hosts, env, bag=bag, probe=True) as nodes:
        nodes.ready()
        probe = nodes["probe"]
        first = probe.wait_for_json(lambda r: settled(r, 0.5), timeout=90)
        param_set(hosts, "a", "/controller", "y_goal", "[0.6]", env)
        second = probe.wait_for_json(lambda r: settled(r, 0.6), timeout=90)
        assert second["t"] > first["t"]

        # a stall of the machine may brake the plant for a few ms before: look from here on
        pulled_at = probe.last_json(lambda r: "y" in r)["t"]
        hosts.link(up=False)  # pull the cable for 1 s
        time.sleep(1.0)
        hosts.link(up=True)
        braked = probe.wait_for_json(
            lambda r: r.get("braked") is True and r["t"] >= pulled_at, timeout=30
        )
        resumed = probe.wait_for_json(
            lambda r: r.get("braked") is False and r["t"] > braked["t"], timeout=30
        )
        assert 0.5 <= resumed["t"] - braked["t"] <= 10.0, (braked, resumed)
        probe.wait_for_json(lambda r: settled(r, 0.6) and r["t"] > resumed["t"], timeout=60)

        for host in ("b", "a"):  # the plant's reset service, from the other host and its own
            code, said = tool(hosts, host, "rhothetaphi_bringup.reset", "--timeout", "10", env=env)
            assert code == 0 and "success=True" in said, (host, said)
    assert nodes.all_exited_cleanly(), nodes.codes
    statistics = nodes.statistics
    print(
        f"round trip over the link (realtime): {statistics['latency']}, "
        f"command age {statistics['command_age']}, brakes {statistics['brakes']}"
    )
    assert statistics["brakes"] >= 1
    assert any("no joint state on /joint_states" in line for line in nodes["controller"].lines)

    run = recorded(bag)
    # The brake held the arm across the pulled cable: the bag has that interval (its times
    # may count from the first state the recorder got: compare lengths, 1 ms apart at most).
    pulled = resumed["t"] - braked["t"]
    assert any(abs((b - a) - pulled) < 2e-3 for a, b in run.brake_intervals), (
        run.brake_intervals,
        braked,
        resumed,
    )


def test_a_delayed_lossy_link_adds_its_delay_to_the_round_trip_and_never_brakes(hosts):
    """5 ms each way and 2 % loss on the link (tc netem): the round trip grows by the delay,
    the loop converges, and the brake does not trigger after the first command.  Where the
    kernel has no sch_netem this is skipped, saying so (docs/DEPLOYMENT.md)."""
    reason = netns.netem_available(hosts)
    if reason:
        pytest.skip(f"no link delay or loss here: {reason}")
    for host in ("a", "b"):
        hosts.run(
            host,
            [
                "tc",
                "qdisc",
                "add",
                "dev",
                hosts.interface[host],
                "root",
                "netem",
                "delay",
                "5ms",
                "loss",
                "2%",
            ],
        )
    with Nodes(hosts, hosts.env(), probe=True) as nodes:
        nodes.ready()
        nodes["probe"].wait_for_json(lambda r: settled(r, 0.5, tolerance=1e-3), timeout=120)
    assert nodes.all_exited_cleanly(), nodes.codes
    statistics = nodes.statistics
    print(
        f"round trip with 2 x 5 ms delay, 2 % loss: {statistics['latency']}, "
        f"brakes {statistics['brakes']}"
    )
    assert statistics["latency"]["p50_ms"] >= 10.0
    assert statistics["brakes"] <= 1  # at most the start, before the controller's first command
