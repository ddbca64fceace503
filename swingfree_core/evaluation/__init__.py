"""Evaluation: baselines (cubic, minimum jerk, DP, ZV/ZVD), the paper's experiments, flight
comparison from logs, reports, plots and speed measurements. The top layer of the core: it
may import every layer below it and ``logs``."""
