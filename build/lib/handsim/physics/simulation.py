"""The simulation core: a compiled scene, its fingers as ik.Finger, stepping and reading back.

The MJCF file stays the single source of truth: a scenario may override a finger's lengths or λ,
or the timestep, through ``mujoco.MjSpec`` before compiling, and the fingers handed to the IK are
then read from the compiled, overridden model.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from handsim.errors import ScenarioError, SimulationError
from handsim.physics.hand import HandModel
from handsim.physics.names import TIP_SITE
from handsim.physics.warnings import WarningLog
from ik import Finger, ModelError
from ik.mjcf import chain_joints, finger_names, mujoco_message

__all__ = ["FingerOverride", "Simulation", "load_spec"]

@dataclass(frozen=True)
class FingerOverride:
    """Parameters a scenario may override on one finger of the model."""

    lengths: tuple[float, float, float] | None = None  # (l1, l2, l3) [m]
    coupling: float | None = None  # λ


def _prefix(finger: str | None) -> str:
    return f"{finger}_" if finger else ""


def _scale_link(spec: mujoco.MjSpec, body: mujoco.MjsBody, child_pos: np.ndarray, new_length: float) -> np.ndarray:
    """New offset of a link's child (body or site) of the given length; the link's capsules stretch with it."""
    old_length = float(np.linalg.norm(child_pos))
    ratio = new_length / old_length
    for geom in body.geoms:
        if geom.type == mujoco.mjtGeom.mjGEOM_CAPSULE and not np.isnan(geom.fromto[0]):
            geom.fromto = np.asarray(geom.fromto) * ratio
    return np.asarray(child_pos) * ratio


def apply_override(spec: mujoco.MjSpec, finger: str | None, override: FingerOverride, source: str) -> None:
    """Change a finger's link lengths and coupling in a spec, before compiling."""
    p = _prefix(finger)
    try:
        names = chain_joints(spec, finger)
        joints = [spec.joint(n) for n in names]
        site = spec.site(p + TIP_SITE)
    except (KeyError, ValueError, ModelError) as exc:
        raise ScenarioError(f"{source}: model has no finger {finger!r} to override") from exc
    if any(j is None for j in joints) or site is None:
        raise ScenarioError(f"{source}: model has no finger {finger!r} to override")
    if override.lengths is not None:
        l1, l2, l3 = override.lengths
        prox, mid, dist = (j.parent for j in joints)
        mid.pos = _scale_link(spec, prox, mid.pos, l1)
        dist.pos = _scale_link(spec, mid, dist.pos, l2)
        site.pos = _scale_link(spec, dist, site.pos, l3)
    if override.coupling is not None:
        for eq in spec.equalities:
            if eq.type == mujoco.mjtEq.mjEQ_JOINT and eq.name1 == names[2] and eq.name2 == names[1]:
                data = np.array(eq.data)
                data[1] = override.coupling
                eq.data = data
                break
        else:
            raise ScenarioError(f"{source}: finger {finger!r} has no {names[2]}/{names[1]} equality to set λ on")


def load_spec(path: str | Path) -> mujoco.MjSpec:
    p = Path(path)
    if p.is_dir():
        raise ScenarioError(f"model file {str(p)!r} is a directory; give an MJCF file (.xml)")
    if not p.is_file():
        raise ScenarioError(f"model file {str(p)!r} does not exist")
    try:
        return mujoco.MjSpec.from_file(str(p))
    except ValueError as exc:
        raise ScenarioError(f"model file {str(p)!r} does not load: {mujoco_message(exc)}") from exc


class Simulation:
    """A compiled scene with its fingers.

    Args:
        path: the MJCF scene.
        fingers: names of the fingers to drive (None: every finger in the model).
        overrides: per-finger parameter overrides (keys: finger names, '' for a single finger).
        timestep: override of the model's timestep [s].
        spec: an already edited spec to compile instead of loading ``path`` (the grasp scenes
            add their object this way).
        max_penetration: a contact deeper than this [m] means the physics has broken down.
    """

    def __init__(
        self,
        path: str | Path,
        fingers: Sequence[str] | None = None,
        overrides: Mapping[str, FingerOverride] | None = None,
        timestep: float | None = None,
        spec: mujoco.MjSpec | None = None,
        max_penetration: float = 0.02,
    ) -> None:
        self.path = Path(path)
        self.max_penetration = float(max_penetration)
        spec = spec if spec is not None else load_spec(self.path)
        for name, override in (overrides or {}).items():
            apply_override(spec, name or None, override, str(self.path))
        if timestep is not None:
            spec.option.timestep = timestep
        try:
            self.model: mujoco.MjModel = spec.compile()
        except ValueError as exc:
            raise ScenarioError(f"model {str(self.path)!r} does not compile: {mujoco_message(exc)}") from exc
        self.spec = spec
        self.data = mujoco.MjData(self.model)
        available = finger_names(self.model)
        names = list(available) if fingers is None else list(fingers)
        for n in names:
            if n not in available:
                listed = ", ".join(repr(a) for a in available)
                raise ScenarioError(f"{self.path}: no finger {n!r}; fingers are: {listed}")
        d0 = mujoco.MjData(self.model)  # qpos0: the straight fingers, where Finger and the plane frames are read
        mujoco.mj_forward(self.model, d0)
        self.warnings: WarningLog | None = None  # MuJoCo's messages, where a run captures them
        self.hand = HandModel.from_model(self.model, names, str(self.path), d0)
        self.fingers: list[Finger] = list(self.hand.fingers)
        self.finger_names = names
        self.couplings = self.hand.couplings  # (F,) λ of each finger, from the model
        self.chains = list(self.hand.chains)  # (F,) each finger's θ1, θ2, θ3 joint names
        mujoco.mj_forward(self.model, self.data)

    def plane_joints(self) -> list[str | None]:
        """(F,) the name of each finger's plane joint (abduction), None where its plane is fixed."""
        return [self.model.joint(j).name if j >= 0 else None for j in self.hand.plane_joints]

    def set_plane_angles(self, psi: np.ndarray) -> None:
        """Place each finger's plane joint at (F,) angles [rad] and command its servo there
        (fingers without one are skipped); the kinematics are brought level."""
        psi = np.asarray(psi, dtype=float)
        joints, has = self.hand.plane_joints, self.hand.plane_joints >= 0
        self.data.qpos[self.model.jnt_qposadr[joints[has]]] = psi[has]
        self.data.qvel[self.model.jnt_dofadr[joints[has]]] = 0.0
        self.data.ctrl[self.hand.plane_actuators[has]] = psi[has]
        mujoco.mj_kinematics(self.model, self.data)

    def plane_angles(self) -> np.ndarray:
        """(F,) each finger's plane joint angle [rad] (0 where the plane is fixed)."""
        joints = self.hand.plane_joints
        out = np.zeros(len(joints))
        has = joints >= 0
        out[has] = self.data.qpos[self.model.jnt_qposadr[joints[has]]]
        return out

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    def command(self, theta12: np.ndarray) -> None:
        """Write (F, 2) MCP and PIP position targets [rad]; each DIP follows through its coupling
        (a tendon-driven PIP gets the tendon length those angles need)."""
        self.data.ctrl[self.hand.actuators.ravel()] = (np.asarray(theta12, dtype=float) * self.hand.ctrl_scale).ravel()

    def step(self, n: int = 1) -> None:
        """Advance n steps, then check the state: NaN/inf or a MuJoCo warning ends the run.

        mj_step leaves positions (xpos, site_xpos) computed *before* its last integration, one
        step behind qpos; mj_kinematics brings them level so that what is read matches qpos.
        """
        t0 = self.data.time
        mujoco.mj_step(self.model, self.data, nstep=n)
        mujoco.mj_kinematics(self.model, self.data)
        counts = self.data.warning.number
        if counts.any():
            # MuJoCo resets mjData on a bad acceleration (time included): keep the clock that was reached
            self.data.time = t0 + n * self.timestep
            names = [mujoco.mjtWarning(i).name for i in np.flatnonzero(counts)]
            text = f" ({self.warnings.last})" if self.warnings is not None and self.warnings.last else ""
            raise SimulationError(f"physics diverged at {self._when(t0, n)}: MuJoCo warning {', '.join(names)}{text}")
        if not np.isfinite(self.data.qpos).all() or not np.isfinite(self.data.qvel).all():
            raise SimulationError(f"physics diverged at {self._when(t0, n)}: non-finite state")
        if self.data.ncon:
            deepest = -float(self.data.contact.dist.min())
            if deepest > self.max_penetration:
                raise SimulationError(f"physics diverged at {self._when(t0, n)}: a contact penetrates "
                                      f"{deepest * 1e3:.1f} mm (bound {self.max_penetration * 1e3:.0f} mm)")

    def _when(self, t0: float, n: int) -> str:
        """The simulated time of a failure within the n steps after t0."""
        return f"t = {t0:.4f}..{t0 + n * self.timestep:.4f} s" if n > 1 else f"t = {t0 + self.timestep:.4f} s"

    def set_pose(self, theta12: np.ndarray) -> None:
        """Place every driven finger at (F, 2) (θ1, θ2) [rad], DIP at λ·θ2, at rest; a start state
        (the servos should be commanded to the same pose), not a control."""
        t = np.asarray(theta12, dtype=float)
        self.data.qpos[self.hand.qpos] = np.column_stack([t, self.couplings * t[:, 1]])
        self.data.qvel[self.hand.dofs] = 0.0

    def joint_angles(self) -> np.ndarray:
        """(F, 3) MCP, PIP, DIP angles [rad]."""
        return self.data.qpos[self.hand.qpos]

    def tips_world(self) -> np.ndarray:
        """(F, 3) fingertip sites in the world [m]."""
        return self.data.site_xpos[self.hand.tip_sites]

    def base_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the current poses of the bodies carrying each finger's MCP: positions (F, 3)
        [m] and rotation matrices (F, 9); ``plane_frames_at`` turns them into plane frames."""
        return self.data.xpos[self.hand.bases], self.data.xmat[self.hand.bases]

    def plane_frames_at(self, xpos: np.ndarray, xmat: np.ndarray,
                        fingers: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Plane frames for base poses; see ``HandModel.plane_frames_at``."""
        return self.hand.plane_frames_at(xpos, xmat, fingers)

    def plane_frames(self) -> tuple[np.ndarray, np.ndarray]:
        """Current plane frames: origins (F, 3) [m] and world-from-plane axes (F, 3, 2)."""
        return self.plane_frames_at(*self.base_poses())

    def to_world(self, points: np.ndarray) -> np.ndarray:
        """(F, ..., 2) points in each finger's current plane -> (F, ..., 3) world points [m]."""
        origin, rot = self.plane_frames()
        p = np.asarray(points, dtype=float)
        shape = (p.shape[0],) + (1,) * (p.ndim - 2) + (3,)
        return origin.reshape(shape) + np.einsum("fij,f...j->f...i", rot, p)

    def tips_plane(self) -> np.ndarray:
        """(F, 2) fingertips in each finger's current plane frame [m] (the frame of eqs. 1-2)."""
        origin, rot = self.plane_frames()
        return np.einsum("fij,fi->fj", rot, self.tips_world() - origin)

    def joint_speed(self) -> float:
        """Largest joint speed of the driven fingers [rad/s]."""
        return float(np.abs(self.data.qvel[self.hand.dofs.ravel()]).max())
