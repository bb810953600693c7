"""Sweeps: one base scenario, some of its keys varied, every combination run in batches."""

from handsim.sweep.run import COLUMNS, RESULTS, Sweep, SweepOutcome, load_sweep, run_sweep

__all__ = ["Sweep", "load_sweep", "run_sweep", "SweepOutcome", "RESULTS", "COLUMNS"]
