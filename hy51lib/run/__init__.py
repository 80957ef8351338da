"""How work runs: ``store`` (hashes, atomic caches), ``ensemble`` (seeds, executors,
checkpoints), ``paths`` (the one place that knows the folders), ``outputs`` (results
and figures of a section)."""
