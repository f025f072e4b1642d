"""Metrics, benchmark scenes and the benchmark command for the arm-aware sampler and its baselines."""
