"""Running a scenario headless: output directory, recording, summary, interrupts, divergence.

    outcome = run_scenario("scenarios/paper_curve.toml", "runs/paper", force=False)
    outcome.exit_code   # 0 success criteria met, 1 not met (or physics diverged), 130/143 interrupted

The task (what the scenario does) is chosen by ``[scenario] kind`` from the registry in
:mod:`handsim.tasks`; every task is built, and its input validated, before anything is written.
"""

from __future__ import annotations

import platform
import signal
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
import rerun as rr

from handsim.config.scenario import Scenario, load_scenario
from handsim.errors import EXIT_INTERRUPTED, Interrupted, OutputError, SimulationError, catching_signals, raising_signals
from handsim.io.meshes import body_meshes
from handsim.io.output import atomic_replace, atomic_write_json, check_output, clear_outputs, prepare_output
from handsim.io.progress import Progress
from handsim.io.recording import Recorder
from handsim.physics.warnings import WarningLog
from handsim.tasks import KINDS
from handsim.tasks.base import RunContext, Timing

if TYPE_CHECKING:
    from handsim.grasp.controller import BatchHook

__all__ = ["RunOutcome", "Interrupted", "run_scenario"]

RECORDING = "recording.rrd"
SUMMARY = "summary.json"
VIDEO = "video.gif"
#: What a run writes into its directory: ``--force`` replaces them all (a user's own files stay).
OUTPUTS = (RECORDING, SUMMARY, VIDEO, "timeseries", "timeseries.npz", "timeseries.parquet")


@dataclass(frozen=True)
class RunOutcome:
    """A run's result: its summary, its exit code, where it wrote (None: ``write=False``), the
    task as it ran and, without files, the time series its recording held (``io.export.time_series``)."""

    summary: dict[str, Any]
    exit_code: int
    out_dir: Path | None
    task: Any = field(default=None, repr=False, compare=False)
    series: dict[str, tuple[np.ndarray, np.ndarray]] | None = field(default=None, repr=False, compare=False)

    @property
    def recording(self) -> Path:
        if self.out_dir is None:
            raise ValueError("a run with write=False wrote no recording; its series are in RunOutcome.series")
        return self.out_dir / RECORDING


def _versions() -> dict[str, str]:
    return {"python": platform.python_version(), "mujoco": mujoco.__version__, "numpy": np.__version__,
            "rerun": rr.__version__}


def run_scenario(
    path: str | Path | Scenario,
    out_dir: str | Path | None = None,
    force: bool = False,
    camera: bool | None = None,
    video: bool = False,
    live: str | None = None,
    show_progress: bool | None = None,
    hooks: Sequence[BatchHook] = (),
    write: bool = True,
) -> RunOutcome:
    """Run a scenario headless; writes ``out_dir/recording.rrd`` and ``out_dir/summary.json``.

    Args:
        path: the scenario file, or a scenario already loaded from one.
        camera: log rendered frames into the recording (None: as the scenario says).
        video: write ``out_dir/video.gif``.
        live: also stream the recording to the viewer at this gRPC URL as the run goes.
        hooks: observers of a grasp's control ticks (``handsim.grasp.controller.BatchHook``; a
            benchmark's log of the inputs, say).
        write: False: write nothing (``out_dir`` unused): the outcome holds the summary and the
            recording's time series (``RunOutcome.series``) in memory.

    Raises:
        ScenarioError, OutputExistsError: bad input, before anything is written.
    """
    flag: list[int] = []
    if not write:
        import tempfile

        from handsim.io.export import time_series

        with tempfile.TemporaryDirectory(prefix="handsim-run-") as tmp, catching_signals(flag):
            out = _run(path, Path(tmp) / "run", False, camera, show_progress, flag, False, live, tuple(hooks))
            series, _ = time_series(out.recording)
        return RunOutcome(out.summary, out.exit_code, None, out.task, series)
    if out_dir is None:
        raise OutputError("run_scenario needs out_dir, or write=False for a run held in memory")
    with catching_signals(flag):  # from the first line: a Ctrl-C anywhere ends cleanly
        return _run(path, out_dir, force, camera, show_progress, flag, video, live, tuple(hooks))


def _run(path: str | Path | Scenario, out_dir: str | Path, force: bool, camera: bool | None, show_progress: bool | None,
         flag: list[int], video: bool = False, live: str | None = None, hooks: tuple[BatchHook, ...] = ()) -> RunOutcome:
    def check() -> None:
        if flag:
            raise Interrupted(flag[0])

    setup0 = time.perf_counter()
    scenario = path if isinstance(path, Scenario) else load_scenario(path)
    check_output(out_dir, force)  # before any work; created (and proved writable) once the task is built
    with raising_signals():  # nothing written yet: a signal stops the set-up at once
        task = KINDS[scenario.kind].build(scenario)  # compiles the model; a grasp plans here
    meshes = body_meshes(task.sim.model)  # the geometry the recording draws, from the compiled model
    setup_s = time.perf_counter() - setup0
    renders = scenario.config.recording.camera if camera is None else camera  # the flag wins; the scenario stays as loaded
    check()  # interrupted while planning: nothing written yet
    if renders or video:  # fail on a missing GL backend before anything is written
        from handsim.io.render import Camera

        Camera(task.sim.model, 16, 16).close()
    out = prepare_output(out_dir, force)
    if force:
        clear_outputs(out, OUTPUTS)  # the previous run's outputs: none stays beside the new ones
    partial = out / f".{RECORDING}.partial"
    wall0 = time.perf_counter()
    timing = Timing()
    with timing.measure("log"):
        # one application per kind and per layout: rerun keeps a blueprint per application (and a
        # viewer keeps the first it saw), so a finger path, a grasp and a run with camera frames are
        # each laid out as their own
        app = f"handsim_{scenario.kind}" + ("_camera" if renders else "")
        recorder = Recorder(partial, task.sim, task.blueprint(camera=bool(renders)), application_id=app,
                            meshes=meshes, live=live)
    progress = Progress(task.total(), scenario.name, enabled=show_progress)
    sinks: list[Any] = []  # what renders frames: the recording's camera, the video
    ctx = RunContext(recorder, timing, progress, _signal=flag, hooks=hooks)
    ok, interrupted, exit_code = False, False, 1
    reasons: list[str] = []
    try:
        if renders:
            from handsim.io.render import CameraLogger

            sinks.append(CameraLogger(task.sim, recorder, scenario.config.recording.camera_rate))
        if video:
            from handsim.io.render import VideoWriter

            sinks.append(VideoWriter(task.sim, out / VIDEO))
        if sinks:
            def render(t: float) -> None:
                for sink in sinks:
                    sink(t)

            ctx.camera = render
        with WarningLog() as warnings:
            task.sim.warnings = warnings
            ok, reasons = task.execute(ctx)
        exit_code = 0 if ok else 1
    except Interrupted as exc:
        interrupted, ok = True, False
        reasons = [f"interrupted by {exc} at t = {task.sim.time:.4f} s"]
        exit_code = EXIT_INTERRUPTED[signal.Signals(exc.signum)]
    except SimulationError as exc:
        ok, reasons, exit_code = False, [str(exc)], exc.exit_code
    finally:
        progress.close()
        for sink in sinks:
            sink.close()
        with timing.measure("log"):
            recorder.close()
        atomic_replace(partial, out / RECORDING)
    if flag and not interrupted:  # a signal after the last step: the run is complete, say so anyway
        interrupted, ok = True, False
        reasons = reasons + [f"interrupted by {signal.Signals(flag[0]).name} while finishing"]
        exit_code = EXIT_INTERRUPTED[signal.Signals(flag[0])]
    wall = time.perf_counter() - wall0
    sim_s = task.sim.time
    summary = {
        "scenario": scenario.name,
        "scenario_file": str(scenario.path),
        "model": str(scenario.model),
        "seed": scenario.seed,
        "ok": bool(ok),
        "interrupted": interrupted,
        "reasons": reasons,
        **task.summary_extra(),
        "targets": task.results,
        "timing": {
            "wall_s": wall,
            "sim_s": sim_s,
            "evaluation_sim_s": timing.evaluation_sim_s,  # a grasp's perturbation trials, simulated beside sim_s
            # every simulated second (the task's and its evaluation's) over the wall time of the run
            "real_time_factor": (sim_s + timing.evaluation_sim_s) / wall if wall > 0 else None,
            "step_s": timing.step,
            "ik_s": timing.ik,
            "log_s": timing.log,
            "touch_s": timing.touch,
            "loop_s": timing.loop,
            "monitor_s": timing.monitor,
            "health_s": timing.health,
            "setup_s": setup_s,  # before wall_s: loading, compiling, planning, building the body meshes
        },
        "versions": _versions(),
    }
    atomic_write_json(out / SUMMARY, summary)
    return RunOutcome(summary, exit_code, out, task)
