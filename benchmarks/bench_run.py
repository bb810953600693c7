"""Scenario-run benchmark: where a run's wall time goes, against a bare mj_step loop.

    python benchmarks/bench_run.py [--points 21 201]

For each variant of the paper scenario (eq. 10 with N targets) it runs the scenario headless with
its recording, then a bare ``mj_step`` loop of the same model for the same simulated duration, and
prints stepping / IK / logging shares and the ratio to the bare loop. It then compares handsim's
buffered logging (numpy buffers sent with ``send_columns``) against ``rr.log`` called frame by
frame for the same data. All rows are measured in this one run.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr

from handsim.config.scenario import load_scenario
from handsim.io.meshes import body_meshes
from handsim.io.recording import Recorder
from handsim.paths import SCENARIOS_DIR
from handsim.runner import run_scenario
from handsim.tasks.finger_path import FingerPathTask

PAPER = SCENARIOS_DIR / "paper_curve.toml"


def bare_loop(model_path: str, sim_s: float) -> float:
    model = mujoco.MjModel.from_xml_path(model_path)
    data = mujoco.MjData(model)
    data.ctrl[:] = [0.5, 1.0]
    n = round(sim_s / model.opt.timestep)
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(model, data)
    return time.perf_counter() - t0


def variant(points: int, tmp: Path) -> Path:
    text = PAPER.read_text().replace("points = 21", f"points = {points}")
    model = (PAPER.parent / "../models/finger/scene.xml").resolve()
    text = text.replace('model = "../models/finger/scene.xml"', f'model = "{model}"')
    p = tmp / f"paper_{points}.toml"
    p.write_text(text)
    return p


def open_recording(path: Path, name: str, frames: int, entities: int) -> tuple[rr.RecordingStream, np.ndarray]:
    """A recording to a file and the (frames, entities) values both logging methods send."""
    rec = rr.RecordingStream("bench", recording_id=name)
    rec.save(str(path))
    return rec, np.random.default_rng(0).normal(size=(frames, entities))


def log_frame_by_frame(frames: int, entities: int, path: Path) -> float:
    rec, values = open_recording(path, "frame-by-frame", frames, entities)
    t0 = time.perf_counter()
    for i in range(frames):
        rec.set_time("sim_time", duration=i * 0.01)
        for e in range(entities):
            rec.log(f"/plots/s{e}", rr.Scalars(values[i, e]))
    rec.flush()
    dt = time.perf_counter() - t0
    rec.disconnect()
    return dt


def log_buffered(frames: int, entities: int, path: Path) -> float:
    rec, values = open_recording(path, "buffered", frames, entities)
    t0 = time.perf_counter()
    bufs: list[list[float]] = [[] for _ in range(entities)]
    times: list[float] = []
    for i in range(frames):  # what the runner does per frame: append to buffers
        times.append(i * 0.01)
        for e in range(entities):
            bufs[e].append(values[i, e])
    t = np.array(times)
    for e in range(entities):
        rec.send_columns(f"/plots/s{e}", indexes=[rr.TimeColumn("sim_time", duration=t)],
                         columns=rr.Scalars.columns(scalars=np.array(bufs[e])))
    rec.flush()
    dt = time.perf_counter() - t0
    rec.disconnect()
    return dt


def fixed_recording_cost(tmp: Path, repeats: int = 5) -> float:
    """Best-of wall time [s] to open and close an empty recording of the paper task: the file, its
    blueprint, the static meshes and the task's styles, with no frame in it."""
    task = FingerPathTask(load_scenario(variant(21, tmp)))
    meshes = body_meshes(task.sim.model)
    best = float("inf")
    for k in range(repeats):
        t0 = time.perf_counter()
        rec = Recorder(tmp / f"empty{k}.rrd", task.sim, task.blueprint(), meshes=meshes)
        task._style(rec)
        rec.close()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, nargs="+", default=[21, 201, 1001])
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        print("Paper scenario with its recording vs a bare mj_step loop of the same model and simulated duration")
        print(f"| {'targets':>7} | {'sim [s]':>7} | {'wall [s]':>8} | {'RTF':>6} | {'step':>6} | {'IK':>6} | "
              f"{'logging':>7} | {'other':>6} | {'bare loop [s]':>13} | {'run / bare':>10} |")
        print(f"|{'-' * 9}|{'-' * 9}|{'-' * 10}|{'-' * 8}|{'-' * 8}|{'-' * 8}|{'-' * 9}|{'-' * 8}|{'-' * 15}|{'-' * 12}|")
        walls = {}
        for n in args.points:
            out = run_scenario(variant(n, tmp), tmp / f"run{n}", show_progress=False)
            tm = out.summary["timing"]
            wall = walls[n] = tm["wall_s"]
            bare = bare_loop(out.summary["model"], tm["sim_s"])
            other = wall - tm["step_s"] - tm["ik_s"] - tm["log_s"]
            print(f"| {n:>7} | {tm['sim_s']:>7.2f} | {wall:>8.3f} | {tm['real_time_factor']:>6.1f} | "
                  f"{tm['step_s'] / wall:>6.1%} | {tm['ik_s'] / wall:>6.1%} | {tm['log_s'] / wall:>7.1%} | "
                  f"{other / wall:>6.1%} | {bare:>13.4f} | {wall / bare:>10.1f} |")
        fixed = fixed_recording_cost(tmp)
        print(f"\nFixed cost of a recording (open, blueprint, static meshes and styles, close; no frames): "
              f"{fixed * 1e3:.1f} ms,")
        print("that is " + ", ".join(f"{fixed / w:.1%} of the {n}-target run" for n, w in walls.items()) + ".")
        frames, entities = 2000, 14
        fb = log_frame_by_frame(frames, entities, tmp / "a.rrd")
        bu = log_buffered(frames, entities, tmp / "b.rrd")
        print(f"\nLogging {frames} frames x {entities} scalar entities")
        print(f"| {'method':<32} | {'µs per frame':>12} | {'ratio':>6} |")
        print(f"|{'-' * 34}|{'-' * 14}|{'-' * 8}|")
        print(f"| {'rr.log frame by frame':<32} | {fb / frames * 1e6:>12.1f} | {1.0:>6.2f} |")
        print(f"| {'buffered + send_columns (ours)':<32} | {bu / frames * 1e6:>12.1f} | {bu / fb:>6.2f} |")


if __name__ == "__main__":
    main()
