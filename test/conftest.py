"""Test-wide setup: source packages importable without an install, isolated ROS domain.

ROS-free packages (rhothetaphi_model and the control synthesis) are imported straight from
src/ so their unit tests run without `colcon build`.  Tests that need rclpy or the generated
rhothetaphi_msgs run against the built workspace (`make test` sources env.sh first).
"""

import os
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "test"))  # shared test helpers (procutil)
for package in ("rhothetaphi_model", "rhothetaphi_control", "rhothetaphi_sim"):
    path = str(REPO / "src" / package)
    if path not in sys.path:
        sys.path.insert(0, path)

# Every process a test starts inherits these: discovery never leaves the machine and each
# test run holds a domain of its own (a lock per domain), so two runs on one machine never
# see each other.  The test run always reserves one: an inherited ROS_DOMAIN_ID is ignored.
from rhothetaphi_sim.ros_domain import ensure_domain  # noqa: E402

os.environ.pop("ROS_DOMAIN_ID", None)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
ensure_domain()
