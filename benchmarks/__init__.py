"""Benchmarks: each prints a table of ratios measured in one run (docs/performance.md)."""
