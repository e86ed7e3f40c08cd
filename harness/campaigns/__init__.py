"""Campaigns of many runs: Monte Carlo sweeps (sweep) and regions of attraction (roa) on Dask, and pairs of runs compared (compare)."""
