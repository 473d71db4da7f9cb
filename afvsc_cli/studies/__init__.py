"""Studies over many runs: sweep specifications and results, executors, gain tuning."""
