"""Running experiments: the single-run simulator, the batch engine, metrics, summaries and run folders."""
