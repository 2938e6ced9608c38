"""Metrics (e_t, e_p, deviation), attractors, basins and plots."""
