"""Recording and plotting: the rosbag2 recorder, bag reading and repair, the transient plot
and its summary."""
