"""Simulation: backends, MuJoCo, compiled batches, the sim loop, headless runs."""
