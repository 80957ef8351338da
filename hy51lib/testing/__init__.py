"""Independent references for the tests and benchmarks: ``peers`` (heyoka.py systems)."""
