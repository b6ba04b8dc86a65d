"""Experiment protocol: metrics, comparison runner, plots (library code the CLI calls)."""
