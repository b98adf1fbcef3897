"""Evaluation: the benchmark harness, statistics, reports, the paper's figures, speed benchmarks.

Top of the dependency chain: ``eval -> train -> baselines -> cliffbot_env``.
"""
