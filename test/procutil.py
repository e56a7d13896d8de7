"""Test helpers to start ROS processes: re-exports rhothetaphi_ros.processes.

Every process inherits the test run's isolated ROS environment (ROS_DOMAIN_ID and
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, set in conftest.py).
"""

from rhothetaphi_ros.processes import ManagedProcess, python_process

__all__ = ["ManagedProcess", "python_process"]
