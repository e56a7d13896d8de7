"""The plant: the simulator node integrating the Lagrange equations (rhothetaphi_model)."""
