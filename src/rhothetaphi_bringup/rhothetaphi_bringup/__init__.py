"""Bring-up: the paper's demo and the command-line tools (param_set, reset); launch/ and config/
hold the launch file and the nodes' parameter files."""
