"""The finger-path task: one finger's tip sent through a sequence of targets (the paper's Sec. 3).

For each target, the neural IK learns starting from the weights the previous target left, its
(θ1, θ2) become the MCP and PIP position targets, and the target is held until the servos have
settled. Logged: the desired and actual tip paths in 3D, the equivalents of the paper's Fig. 4
(x_d, x_a, y_d, y_a) and Fig. 5 (θ1, θ2, θ3) on simulated time with the IK-completion instants
marked, and IK iterations and error per target.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from handsim.config.scenario import Scenario
from handsim.curves import paper_curve
from handsim.errors import ScenarioError
from handsim.io.recording import Recorder, camera_eye, layout
from handsim.physics.budget import check_steps, check_timestep
from handsim.physics.simulation import FingerOverride, Simulation
from handsim.tasks.base import RunContext
from handsim.tasks.schemas import FingerPathConfig
from ik import UnreachableTargetError, make_solver
from ik.exact import check_targets

__all__ = ["FingerPathTask", "path_targets"]

DESIRED = (230, 120, 30)  # orange
ACTUAL = (40, 120, 230)  # blue


def path_targets(scenario: Scenario) -> np.ndarray:
    """(N, 2) targets [m] in the finger plane from the scenario's [path] table."""
    p = scenario.config.path
    if p.curve == "paper":
        a, b, c = p.coefficients
        return paper_curve(p.points, p.x_start, p.x_end, (a, b, c))
    xy = p.xy
    if xy is None or len(xy) < 2 or len(xy) % 2:
        raise ScenarioError(f"{scenario.path}: [path] xy must list x0, y0, x1, y1, ... [m] when curve = 'points'")
    return np.array(xy, dtype=float).reshape(-1, 2)


class FingerPathTask:
    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.config = cfg = scenario.config
        assert isinstance(cfg, FingerPathConfig)
        f = cfg.finger
        lengths = (f.lengths[0], f.lengths[1], f.lengths[2]) if f.lengths else None
        override = FingerOverride(lengths, f.coupling)
        overrides = {f.name: override} if (override.lengths or override.coupling) else {}
        timestep = cfg.scenario.timestep or None
        self.sim = Simulation(scenario.model, fingers=[f.name], overrides=overrides, timestep=timestep)
        self.finger = self.sim.fingers[0]
        check_timestep(self.sim.model, str(scenario.path), cfg.scenario.timestep or None)
        n = cfg.path.points if cfg.path.curve == "paper" else len(cfg.path.xy or ()) // 2
        check_steps(n * cfg.control.max_hold / self.sim.timestep, str(scenario.path),
                    f"a path of {n} targets held up to [control] max_hold = {cfg.control.max_hold:g} s each")
        self.targets = path_targets(scenario)  # (N, 2) [m]
        try:
            check_targets(self.finger, self.targets)
        except UnreachableTargetError as exc:
            raise ScenarioError(f"{scenario.path}: [path] {exc}") from exc
        ik = cfg.ik
        self.solver = make_solver(ik.solver, self.finger, tolerance=ik.tolerance, seed=scenario.seed,
                                  max_iterations=ik.max_iterations, error=ik.error)
        self.results: list[dict[str, Any]] = []
        self.coupling_error = 0.0  # [rad] the largest |θ3 - λ θ2| of the logged frames
        rate = cfg.recording.rate
        self.steps_per_frame = max(1, round(1.0 / (rate * self.sim.timestep)))
        self._targets_world = self.sim.to_world(self.targets[None])[0]  # (N, 3)
        # raw per-frame state, sent at each flush
        self._buf_t: list[float] = []
        self._buf_target: list[int] = []
        self._buf_tip: list[np.ndarray] = []
        self._buf_q: list[np.ndarray] = []
        self._recorder: Recorder | None = None
        self._site = int(self.sim.hand.tip_sites[0])
        q = self.sim.hand.qpos[0]
        self._qpos = slice(int(q[0]), int(q[0]) + 3) if list(q) == list(range(q[0], q[0] + 3)) else q

    def total(self) -> int:
        return len(self.targets)

    def blueprint(self, camera: bool = False) -> rrb.Blueprint:
        plots = [("Fig. 4: fingertip x, y [m]", "/plots/fig4"), ("Fig. 5: joint angles [rad]", "/plots/fig5"),
                 ("IK per target", "/plots/ik")]
        return layout("finger", plots, eye=camera_eye(self.sim, "side"), camera=camera)

    def summary_extra(self) -> dict[str, Any]:
        f = self.finger
        return {
            "finger": {"name": f.name, "lengths_m": list(f.lengths), "coupling": f.coupling,
                       "limits_rad": [list(lim) for lim in f.limits]},
            "frame": "finger plane: origin at the MCP axis, x_f along the straight finger, y_f the flexion direction",
            "metrics": {"coupling_max_error_rad": self.coupling_error,  # max |θ3 - λ θ2| over the logged frames
                        "coupling_error_settled_rad": max((abs(t["sim_joint_angles"][2] - self.finger.coupling
                                                               * t["sim_joint_angles"][1]) for t in self.results),
                                                          default=0.0)},
        }

    def _style(self, rec: Recorder) -> None:
        desired_world = self.sim.to_world(self.targets[None])[0]  # (N, 3)
        rec.static("/world/desired/path", rr.LineStrips3D([desired_world], colors=[DESIRED], radii=[0.0004]))
        rec.static("/world/desired/targets", rr.Points3D(desired_world, colors=[DESIRED], radii=[0.0012]))
        rec.style("/world/desired/tip", rr.Points3D.from_fields(colors=[DESIRED], radii=[0.002]))
        rec.style("/world/actual/tip", rr.Points3D.from_fields(colors=[ACTUAL], radii=[0.002]))
        rec.style("/world/actual/settled", rr.Points3D.from_fields(colors=[ACTUAL], radii=[0.0012]))
        for name, color in (("x_desired", DESIRED), ("y_desired", DESIRED), ("x_actual", ACTUAL), ("y_actual", ACTUAL)):
            rec.style(f"/plots/fig4/{name}", rr.SeriesLines(colors=[color], names=[name]))
        for name in ("x_ik_done", "y_ik_done"):
            rec.style(f"/plots/fig4/{name}", rr.SeriesPoints(colors=[(0, 0, 0)], markers=["circle"], marker_sizes=[4],
                                                             names=[name]))
        for k, color in enumerate(((200, 40, 40), (40, 160, 40), (40, 40, 200))):
            rec.style(f"/plots/fig5/theta{k + 1}", rr.SeriesLines(colors=[color], names=[f"θ{k + 1}"]))
            rec.style(f"/plots/fig5/theta{k + 1}_ik_done", rr.SeriesPoints(colors=[color], markers=["circle"],
                                                                         marker_sizes=[4], names=[f"θ{k + 1} IK"]))
        rec.style("/plots/ik/iterations", rr.SeriesPoints(colors=[(90, 90, 90)], markers=["diamond"], marker_sizes=[4],
                                                          names=["iterations"]))
        rec.style("/plots/ik/error_mm", rr.SeriesPoints(colors=[(200, 40, 40)], markers=["cross"], marker_sizes=[4],
                                                        names=["error [mm]"]))

    def _frame(self, ctx: RunContext, target: int) -> None:
        """Buffer the raw state of one frame; the plotted series are derived at flush."""
        d = self.sim.data
        self._buf_t.append(d.time)
        self._buf_target.append(target)
        self._buf_tip.append(d.site_xpos[self._site].copy())
        q = d.qpos[self._qpos].copy()  # a slice: the single finger's joints are contiguous
        self._buf_q.append(q)
        self.coupling_error = max(self.coupling_error, abs(float(q[2]) - self.finger.coupling * float(q[1])))
        ctx.recorder.frame()

    def _send_frames(self) -> None:
        rec = self._recorder
        if not self._buf_t or rec is None:
            return
        t = np.array(self._buf_t)
        desired = self.targets[np.array(self._buf_target)]  # (T, 2)
        tip_world = np.array(self._buf_tip)  # (T, 3)
        tip = self.finger.to_plane(tip_world)  # (T, 2); the single finger's base does not move
        q = np.array(self._buf_q)  # (T, 3)
        rec.send_points("/world/desired/tip", t, self._targets_world[np.array(self._buf_target)])
        rec.send_points("/world/actual/tip", t, tip_world)
        for k, axis in enumerate("xy"):
            rec.send_scalars(f"/plots/fig4/{axis}_desired", t, desired[:, k])
            rec.send_scalars(f"/plots/fig4/{axis}_actual", t, tip[:, k])
        for k in range(3):
            rec.send_scalars(f"/plots/fig5/theta{k + 1}", t, q[:, k])
        self._buf_t, self._buf_target, self._buf_tip, self._buf_q = [], [], [], []

    def execute(self, ctx: RunContext) -> tuple[bool, list[str]]:
        sim, rec, ctl = self.sim, ctx.recorder, self.config.control
        with ctx.timing.measure("log"):
            self._style(rec)
        max_err = self.config.success.max_sim_error
        reasons: list[str] = []
        trail: list[np.ndarray] = []
        self._recorder = rec
        rec.on_flush(self._send_frames)
        with ctx.timing.measure("log"):
            self._frame(ctx, 0)
        for i, desired in enumerate(self.targets):
            ctx.check()
            with ctx.timing.measure("ik"):
                res = self.solver.track(desired[None])  # warm: from where the last target left it
            theta = res.theta[0]
            ik_tip = self.finger.tip(theta[None, :2])[0]
            ik_tip_world = self.finger.to_world(ik_tip)  # the plane frame is rigid: compare in the world
            t_assigned = sim.time
            sim.command(theta[None, :2])
            with ctx.timing.measure("log"):
                for k in range(3):
                    rec.scalar(f"/plots/fig5/theta{k + 1}_ik_done", t_assigned, theta[k])
                rec.scalar("/plots/fig4/x_ik_done", t_assigned, ik_tip[0])
                rec.scalar("/plots/fig4/y_ik_done", t_assigned, ik_tip[1])
                rec.scalar("/plots/ik/iterations", t_assigned, res.iterations[0])
                rec.scalar("/plots/ik/error_mm", t_assigned, res.error[0] * 1e3)
            settled = False
            while sim.time - t_assigned < ctl.max_hold - 1e-12:
                with ctx.timing.measure("step"):
                    sim.step(self.steps_per_frame)
                with ctx.timing.measure("log"):
                    self._frame(ctx, i)
                    if ctx.camera is not None:
                        ctx.camera(sim.time)
                ctx.check()
                held = sim.time - t_assigned
                if (held >= ctl.min_hold and np.linalg.norm(sim.tips_world()[0] - ik_tip_world) <= ctl.settle_tolerance
                        and sim.joint_speed() <= ctl.settle_speed):
                    settled = True
                    break
            tip = sim.tips_plane()[0]
            err = float(np.linalg.norm(tip - desired))
            trail.append(sim.tips_world()[0].copy())
            self.results.append({
                "index": i,
                "desired": desired.tolist(),
                "theta": theta.tolist(),
                "ik_error_m": float(res.error[0]),
                "ik_iterations": int(res.iterations[0]),
                "ik_converged": bool(res.converged[0]),
                "sim_tip": tip.tolist(),
                "sim_error_m": err,
                "sim_joint_angles": sim.joint_angles()[0].tolist(),
                "settled": settled,
                "t_assigned_s": t_assigned,
                "t_end_s": sim.time,
            })
            if not res.converged[0]:
                reasons.append(f"target {i}: IK did not converge ({res.error[0] * 1e3:.3f} mm)")
            if not settled:
                reasons.append(f"target {i}: servos did not settle within max_hold = {ctl.max_hold} s")
            if err > max_err:
                reasons.append(f"target {i}: simulated tip {err * 1e3:.3f} mm from the target (allowed {max_err * 1e3:.3f})")
            with ctx.timing.measure("log"):
                rec.point("/world/actual/settled", sim.time, trail[-1])
                rec.maybe_flush()
            ctx.progress.update(i + 1, f"err {err * 1e3:.3f} mm")
        with ctx.timing.measure("log"):
            rec.static("/world/actual/path", rr.LineStrips3D([np.array(trail)], colors=[ACTUAL], radii=[0.0004]))
        return not reasons, reasons
