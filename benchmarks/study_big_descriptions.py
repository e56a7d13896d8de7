"""Five 50 MB descriptions on /robot_description beside a running realtime pair: what they cost.

    ROS_DOMAIN_ID=121 python benchmarks/study_big_descriptions.py [--count 5] [--mb 50] [--load 4]

Starts the simulator and a controller that takes its robot from /robot_description (the
shipped URDF, published first, transient local as robot_state_publisher does), lets the loop
run 5 s, then publishes `--count` descriptions of `--mb` MB each (the URDF padded with a
comment: refused by the 10 MB cap) and lets it run 5 s more.  Prints one JSON line: the
controller's RSS (VmRSS) before and after and its peak (VmHWM), and the largest wall-clock
step between the header stamps (simulation time) of consecutive /joint_states and
/controller/state messages at an observer, in the quiet
5 s before (the reference, measured in the same run) and from the first big description on.
`--load N` runs N CPU-bound processes beside it (make test-load's hogs).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

from rhothetaphi_ros.processes import python_process

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "src" / "rhothetaphi_bringup" / "config"
SENDER = """
import time, rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from rhothetaphi_description import urdf_file
rclpy.init()
node = rclpy.create_node("big_sender")
qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
publisher = node.create_publisher(String, "/robot_description", qos)
while node.count_subscribers("/robot_description") < 1:
    time.sleep(0.05)
time.sleep(0.5)
urdf, padding = urdf_file().read_text(), "x" * int({mb} * 1e6)
for index in range({count}):
    publisher.publish(String(data=urdf + f"<!-- {{index}} {{padding}} -->"))
time.sleep(2.0)
"""
HOG = "import time\nend = time.monotonic() + {seconds}\nwhile time.monotonic() < end: pass"


def status_kb(pid: int, field: str) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    raise KeyError(field)


def largest_gap(records: list, start: float, end: float) -> float:
    """The largest step between consecutive header stamps arrived within [start, end]."""
    inside = sorted(stamp for arrived, stamp in records if start <= arrived <= end)
    return max((b - a for a, b in zip(inside, inside[1:], strict=False)), default=float("nan"))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=5)
    parser.add_argument("--mb", type=float, default=50.0)
    parser.add_argument("--load", type=int, default=0)
    args = parser.parse_args()
    if "ROS_DOMAIN_ID" not in os.environ:
        parser.error("set ROS_DOMAIN_ID (a free domain)")
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from rhothetaphi_description import urdf_file
    from rhothetaphi_msgs.msg import ControllerState

    urdf = urdf_file().read_text()
    rclpy.init()
    node = rclpy.create_node("big_descriptions")
    latched = QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    publisher = node.create_publisher(String, "/robot_description", latched)
    # (arrival wall time, header stamp in s): the stamps' gaps are the producers' (a state
    # the simulator did not publish, one the controller did not answer), not this observer's
    # own stalls (the deep reliable queue keeps what arrives while it builds 50 MB strings)
    arrivals = {"/joint_states": [], "/controller/state": []}
    deep = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)

    def recorder(topic):
        def record(msg):
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            arrivals[topic].append((time.monotonic(), stamp))

        return record

    node.create_subscription(JointState, "/joint_states", recorder("/joint_states"), deep)
    node.create_subscription(
        ControllerState, "/controller/state", recorder("/controller/state"), deep
    )
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinning = threading.Event()

    def spin():
        while not spinning.is_set():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    publisher.publish(String(data=urdf))
    hogs = [
        subprocess.Popen([sys.executable, "-c", HOG.format(seconds=3600)]) for _ in range(args.load)
    ]
    simulator = python_process(
        [
            "-m",
            "rhothetaphi_sim.simulator_node",
            "--ros-args",
            "--params-file",
            str(CONFIG / "simulator.yaml"),
        ],
        name="simulator",
    )
    controller = python_process(
        [
            "-m",
            "rhothetaphi_control.controller_node",
            "--ros-args",
            "--params-file",
            str(CONFIG / "controller.yaml"),
            "-p",
            "robot_description_source:=topic",
        ],
        name="controller",
    )
    try:
        for process in (simulator, controller):
            process.wait_for_json(lambda r: r.get("event") == "ready", timeout=90)
        time.sleep(5.0)
        quiet_start = time.monotonic()
        time.sleep(5.0)
        pid = controller.proc.pid
        rss_before = status_kb(pid, "VmRSS")
        big_start = time.monotonic()
        # from another process: this one's observer must not stall while 250 MB are sent
        sender = python_process(["-c", SENDER.format(count=args.count, mb=args.mb)], name="sender")
        sender.proc.wait(timeout=120)
        published = time.monotonic()
        time.sleep(5.0)
        end = time.monotonic()
        rss_after, peak = status_kb(pid, "VmRSS"), status_kb(pid, "VmHWM")
        alive = simulator.proc.poll() is None and controller.proc.poll() is None
    finally:
        controller.stop()
        simulator.stop()
        spinning.set()
        thread.join(timeout=5)
        for hog in hogs:
            hog.kill()
        for hog in hogs:
            hog.wait(timeout=10)
    warnings = [line for line in controller.lines if "/robot_description" in line]
    print(
        json.dumps(
            {
                "count": args.count,
                "mb": args.mb,
                "load_hogs": args.load,
                "loadavg": os.getloadavg()[0],
                "publish_s": round(published - big_start, 2),
                "rss_before_mb": round(rss_before / 1024, 1),
                "rss_after_mb": round(rss_after / 1024, 1),
                "rss_growth_mb": round((rss_after - rss_before) / 1024, 1),
                "peak_rss_mb": round(peak / 1024, 1),
                "gap_ms": {
                    topic: {
                        "quiet": round(1e3 * largest_gap(times, quiet_start, big_start), 1),
                        "big": round(1e3 * largest_gap(times, big_start, end), 1),
                    }
                    for topic, times in arrivals.items()
                },
                "both_alive": alive,
                "simulator": {
                    k: simulator.last_json(lambda r: r.get("event") == "stopped").get(k)
                    for k in ("ticks", "missed", "late", "late_answers", "timeouts", "brakes")
                },
                "controller_lines": warnings[-3:],
                "traceback": any("Traceback" in line for line in controller.lines),
            }
        ),
        flush=True,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
