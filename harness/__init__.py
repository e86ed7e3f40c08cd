"""Harness of the AUV bottom-following co-simulation: scenarios, engines, analysis."""
