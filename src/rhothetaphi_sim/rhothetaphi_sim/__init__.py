"""Simulator node, rosbag2 recorder, transient plot and the demo of rhothetaphi."""
