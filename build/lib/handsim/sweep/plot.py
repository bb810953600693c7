"""A sweep's ``success.png``: ok or not, and the lift, against the varied keys (a grid for two
keys, one panel per key otherwise), sized by what it shows."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from handsim.sweep.rows import PLOT_VALUES, Tally
from handsim.sweep.spec import Sweep

__all__ = ["plot"]


def plot(sweep: Sweep, tally: Tally, path: Path) -> None:
    from matplotlib.figure import Figure  # no pyplot: a file, not a window, and half the import

    keys = [k for k, drawn in zip(sweep.keys, tally.drawn) if drawn]
    cells_of = [c for c, drawn in zip(tally.by_value, tally.drawn) if drawn]
    if len(keys) == 2 and len(sweep.keys) == 2 and len(tally.by_pair) == tally.finished:
        xs, ys = list(cells_of[0]), list(cells_of[1])
        grid = np.full((len(ys), len(xs)), np.nan)
        text = [["" for _ in xs] for _ in ys]
        for (a, b), (ok, lift) in tally.by_pair.items():
            r, c = ys.index(b), xs.index(a)
            grid[r, c] = float(ok)
            text[r][c] = f"{lift * 100:.1f} cm"
        fig = Figure(figsize=(2.5 + 1.2 * len(xs), 1.6 + 0.5 * len(ys)))
        ax = fig.subplots()
        ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
        for r in range(len(ys)):
            for c in range(len(xs)):
                ax.text(c, r, text[r][c], ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(xs)), xs, fontsize=8)
        ax.set_yticks(range(len(ys)), ys, fontsize=8)
        ax.set_xlabel(keys[0])
        ax.set_ylabel(keys[1])
        ax.set_title(f"{sweep.path.name}: ok (green) or not, and the lift", fontsize=9)
    elif keys:
        widths = [max(2.4, 0.45 * len(cells_of[j]) + 1.4) for j in range(len(keys))]
        fig = Figure(figsize=(sum(widths) + 0.6 * len(keys), 3.4))
        axes = fig.subplots(1, len(keys), squeeze=False, width_ratios=widths)
        for j, key in enumerate(keys):
            ax = axes[0, j]
            cells = cells_of[j]
            xs = list(cells)
            rate = [cells[x][1] / cells[x][0] for x in xs]
            mean_lift = [cells[x][2] / cells[x][0] for x in xs]
            ax.bar(range(len(xs)), rate, color="tab:green", alpha=0.6, label="success rate")
            ax.set_ylim(0, 1.05)
            ax.set_xticks(range(len(xs)), xs, fontsize=8, rotation=30 if len(xs) > 3 else 0)
            ax.set_xlabel(key, fontsize=8)
            ax.set_ylabel("success rate")
            twin = ax.twinx()
            twin.plot(range(len(xs)), np.array(mean_lift) * 100, "o-", color="tab:blue", label="mean lift")
            twin.set_ylabel("mean lift [cm]")
        fig.suptitle(f"{sweep.path.name}: {tally.ok} of {tally.finished} ok", fontsize=9)
    else:  # every key has too many values to draw: the count alone
        fig = Figure(figsize=(4.0, 1.6))
        fig.text(0.5, 0.5, f"{sweep.path.name}: {tally.ok} of {tally.finished} ok\n(" + ", ".join(sweep.keys)
                 + f": more than {PLOT_VALUES} values each, not drawn)", ha="center", va="center", fontsize=9)
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.partial.png")
    fig.savefig(tmp, dpi=110, format="png")
    os.replace(tmp, path)
