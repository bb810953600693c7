"""Sweeps: one base scenario, some of its keys varied, every combination run in batches.

- ``spec``: the sweep file, validated; variants made on demand.
- ``engines``: where the batches run (here; ``ray_engine``: as Ray tasks), a window at a time.
- ``rows``: a variant's row, and results.csv streamed in order.
- ``plot``: success.png.  ``run``: ``run_sweep``, what ``handsim sweep`` calls.
"""

from handsim.sweep.run import RESULTS, SweepOutcome, read_results, run_sweep
from handsim.sweep.spec import Sweep, load_sweep

__all__ = ["Sweep", "load_sweep", "run_sweep", "SweepOutcome", "RESULTS", "read_results"]
