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
# test run takes its own domain so two runs on one machine never see each other.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
if "ROS_DOMAIN_ID" not in os.environ:
    os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
