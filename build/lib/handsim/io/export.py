"""The time series a run's recording holds, as arrays and as files: ``handsim export DIR``.

A recording's entities on the ``sim_time`` timeline become series named by their entity path
(``plots/contact/index``, ``world/actual/thumb/tip``, ``world/bodies/palm/translation``): times
(T,) [s] and values (T, k) (a scalar k = 1, a point k = 3, a body's quaternion k = 4, xyzw).
The phase events come as (times, texts).
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from handsim.errors import HandsimError

__all__ = ["FORMATS", "time_series", "export"]

FORMATS = ("csv", "npz", "parquet")
_PARTS = {"Scalars:scalars": "", "Points3D:positions": "", "Transform3D:translation": "translation",
          "Transform3D:quaternion": "quaternion"}


def time_series(recording: str | Path) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], tuple[np.ndarray, list[str]]]:
    """The series of a recording: {name: (times (T,) [s], values (T, k))}, and the events (times, texts)."""
    from handsim.io.recording import read_recording

    data = read_recording(recording)
    series: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    events: tuple[np.ndarray, list[str]] = (np.array([]), [])
    for entity, comps in sorted(data.items()):
        for comp, (t, values) in comps.items():
            if not len(t):
                continue  # static: styles, meshes, paths
            if comp == "TextLog:text":
                events = (t, [str(v[0]) for v in values])
                continue
            if comp not in _PARTS:
                continue
            rows = np.array([np.ravel(v) for v in values], dtype=float)
            name = entity.lstrip("/") + (f"/{_PARTS[comp]}" if _PARTS[comp] else "")
            series[name] = (t, rows)
    return series, events


def export(run_dir: str | Path, fmt: str, force: bool = False) -> Path:
    """Write a run's series beside its recording: ``DIR/timeseries/`` (csv: a file a series and
    ``events.csv``), ``DIR/timeseries.npz`` or ``DIR/timeseries.parquet``; returns what it wrote.

    Raises:
        HandsimError: no recording there, an unknown format, the output exists without ``force``.
    """
    from handsim.io.viewer import recording_path

    if fmt not in FORMATS:
        raise HandsimError(f"--format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    rec = recording_path(run_dir)
    out = rec.parent / ("timeseries" if fmt == "csv" else f"timeseries.{fmt}")
    if out.exists() and not force:
        raise HandsimError(f"{str(out)!r} exists; pass --force to replace it")
    series, (event_t, event_text) = time_series(rec)
    tmp = out.with_name(f".{out.name}.partial")
    if fmt == "csv":
        import shutil

        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
        for name, (t, v) in series.items():
            cols = ["value"] if v.shape[1] == 1 else (["x", "y", "z"] if v.shape[1] == 3 else ["qx", "qy", "qz", "qw"])
            with (tmp / f"{name.replace('/', '.')}.csv").open("w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["time_s", *cols])
                w.writerows(np.column_stack([t, v]).tolist())
        with (tmp / "events.csv").open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["time_s", "event"])
            w.writerows(zip(event_t.tolist(), event_text))
        if out.exists():
            shutil.rmtree(out)
    elif fmt == "npz":
        arrays = {f"{name}/time_s": t for name, (t, _) in series.items()}
        arrays |= {f"{name}/values": v for name, (_, v) in series.items()}
        arrays |= {"events/time_s": event_t, "events/text": np.array(event_text, dtype=str)}
        with tmp.open("wb") as f:
            np.savez_compressed(f, **arrays)  # type: ignore[arg-type]
    else:
        import pyarrow as pa
        import pyarrow.parquet as pq

        names = [n for n, (t, _) in series.items() for _ in range(len(t))]
        times = np.concatenate([t for t, _ in series.values()]) if series else np.array([])
        values = [row.tolist() for _, v in series.values() for row in v]
        pq.write_table(pa.table({"series": names, "time_s": times, "values": values}), tmp)
    os.replace(tmp, out)
    return out
