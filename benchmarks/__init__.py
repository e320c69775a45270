"""Benchmarks of the simulation engine (run ``python -m benchmarks.run``; see README.md)."""
