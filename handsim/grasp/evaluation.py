"""Does the grasp survive perturbation? The test after the hold, part of a grasp's ``ok``.

In the style of the grasp benchmarks' validation (DexGraspNet's and DexGraspBench's: a held object
pushed along each axis with gravity off, the hand's commands frozen): from the same end-of-hold
state each time, for ``duration`` s, the object's weight cancelled and a net external force of
``perturbation_g`` × m·g on it along each of +x, −x, +y, −y, +z, −z; then, gravity cancelled
again, a torque of ``perturbation_g`` × m·g × ``torque_arm`` about each of +x, +y, +z (the weight
held 2 cm off the grasp's centre, say). A trial passes when the object stays within
``max_displacement`` and ``max_rotation`` of its pose relative to the palm throughout, no rigid
part penetrates it deeper than ``[success] max_penetration``, and it still touches the hand at the
end. An object that leaves the hand (touching none of it, beyond ``max_displacement``) has failed
its trial there: its measures stop at that tick, reported as ``left_hand_s`` (a free object under
the push would be metres away by the trial's end). Beside them, reported but not part of ``ok``: the palm shaken ±``shake`` m at
``shake_frequency`` Hz along each axis for the same duration, under gravity (``shake = 0``: no
shake trials; ``torque_arm = 0``: no twists).

A push or twist trial whose object has come to rest in the hand ends there: the hand's commands
are frozen and the push constant, so a grasp at rest stays so, and its measures are final. At rest
means that over the last ``REST_WINDOW`` s its pose relative to the palm moved so little that,
kept up for the rest of the trial, it would add less than ``REST_MOVE`` and ``REST_TURN``;
``at_rest_s`` says when (None: it ran its whole duration). A trial whose object has left the hand
is not stepped on either. A shake's palm moves: it runs its whole duration.

All the trials of all the simulations of a batch run together in one ``mujoco.batch.Batch``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import mujoco
import mujoco.batch
import numpy as np

from handsim.physics.batching import STATE, batch_of, start_from
from handsim.physics.quat import quat_angle, quat_relative
from handsim.physics.sensors import contact_addresses

__all__ = ["DIRECTIONS", "TORQUES", "SHAKES", "REST_WINDOW", "REST_MOVE", "REST_TURN", "perturb"]

DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0), "+z": (0, 0, 1), "-z": (0, 0, -1)}
TORQUES: dict[str, tuple[float, float, float]] = {"twist_x": (1, 0, 0), "twist_y": (0, 1, 0), "twist_z": (0, 0, 1)}
SHAKES: dict[str, int] = {"shake_x": 0, "shake_y": 1, "shake_z": 2}
# A trial at rest (the module's docstring): what it may still move, extrapolated at the rate of its
# last REST_WINDOW, is within these (0.5% of the default max_displacement, 20 mm; 0.7% of
# max_rotation, 15°), so that ending it leaves its measures as they would be, to about that much.
REST_WINDOW = 0.1  # [s]
REST_MOVE, REST_TURN = 1e-4, float(np.radians(0.1))  # [m], [rad]


def perturb(batch: Any, sims: Sequence[int], threads: int, check: Callable[[], None] | None = None) -> dict[int, dict[str, Any]]:
    """Run the perturbation and shake trials of ``sims`` (simulations of a finished GraspBatch)
    from their end-of-hold states; returns per simulation {trial: {displacement_m, rotation_rad,
    max_penetration_m, contact, net_force_n or torque_nm, pass}, ...} (shakes with no "pass")."""
    if not sims:
        return {}
    variants = [batch.variants[i] for i in sims]
    arms = {v.config.evaluation.torque_arm for v in variants}
    shakes = {v.config.evaluation.shake for v in variants}
    trials = [*DIRECTIONS, *(TORQUES if max(arms) > 0 else {}), *(SHAKES if max(shakes) > 0 else {})]
    models = [v.sim.model for v in variants for _ in trials]
    b = batch_of(models, threads)
    data = mujoco.MjData(variants[0].sim.model)
    states = []
    for i in sims:  # each simulation's end-of-hold state, once per trial
        batch.batch.get_data(i, data)
        state = np.empty(mujoco.mj_stateSize(batch.variants[i].sim.model, STATE))
        mujoco.mj_getState(batch.variants[i].sim.model, data, state, STATE)
        states += [(batch.variants[i].sim.model, state)] * len(trials)
    start_from(b, states)
    v0 = variants[0]
    ob, pb = v0.object_body, v0.palm_body
    xfrc, mocap, xpos, xquat, sens = (b.bind(f) for f in ("xfrc_applied", "mocap_pos", "xpos", "xquat", "sensordata"))
    g = float(np.linalg.norm(v0.sim.model.opt.gravity))
    ev = [v.config.evaluation for v in variants]
    per = np.repeat(np.arange(len(sims)), len(trials))  # the simulation of each trial
    kind = np.tile(np.arange(len(trials)), len(sims))
    weight = np.array([v.obj.mass * g for v in variants])  # [N]
    push = np.array([e.perturbation_g for e in ev]) * weight
    arm = np.array([e.torque_arm for e in ev])
    up = -np.asarray(v0.sim.model.opt.gravity) / max(g, 1e-12)
    applied = np.zeros((len(models), 6))  # each trial's net external wrench on the object (gravity included)
    for t, name in enumerate(trials):
        rows = np.flatnonzero(kind == t)
        if name in DIRECTIONS:
            applied[rows, :3] = push[:, None] * np.array(DIRECTIONS[name])
        elif name in TORQUES:
            applied[rows, 3:] = (push * arm)[:, None] * np.array(TORQUES[name])
        if name not in SHAKES:  # gravity cancelled: the net force is the push
            xfrc[rows, ob, :3] += weight[:, None] * up
        xfrc[rows, ob] += applied[rows]
    rel0 = xpos[:, ob] - xpos[:, pb]
    q0 = quat_relative(xquat[:, pb], xquat[:, ob])
    palm0 = mocap[:, 0].copy()
    shake_axis = np.array([SHAKES.get(trials[k], -1) for k in kind])
    amplitude = np.array([ev[j].shake for j in per])
    frequency = np.array([ev[j].shake_frequency for j in per])
    steps = v0.steps_per_tick
    timestep = v0.sim.timestep
    dt = steps * timestep
    shaking = shake_axis >= 0
    calls = steps if shaking.any() else 1  # the batch's steps a tick: one at a time while a palm shakes
    n_ticks = max(1, round(max(e.duration for e in ev) / dt))
    disp = np.zeros(len(models))
    rot = np.zeros(len(models))
    deep = np.zeros(len(models))  # the deepest rigid penetration of each trial [m]
    sensors = batch.sensors
    bad = np.zeros(len(models), dtype=bool)
    contact_adr = contact_addresses(v0.sim.model, v0.sim.finger_names)
    # a trial whose object has left the hand (touching none of it, beyond max_displacement) has
    # failed: from then on its object is a free body under the push (gravity cancelled, 1 g of
    # acceleration: metres in a second), so its measures stop where it left
    reach = np.array([ev[j].max_displacement for j in per])
    left = np.full(len(models), -1)  # the tick each trial's object left the hand (-1: never)
    rested = np.full(len(models), -1)  # the tick each trial's object was found at rest (-1: never)
    window = max(1, round(REST_WINDOW / dt))
    past_rel = np.repeat(rel0[None], window + 1, axis=0)  # the last window's poses relative to the palm, a ring
    past_q = np.repeat(q0[None], window + 1, axis=0)
    for k in range(1, n_ticks + 1):
        if check is not None:
            check()
        stepping = (left < 0) & (rested < 0) & ~bad
        if not stepping.any():
            break
        ids = None if stepping.all() else np.flatnonzero(stepping)
        for j in range(1, calls + 1):
            if calls > 1:  # a shake's palm follows its sine at every physics step, as an arm would
                offset = amplitude * np.sin(2 * np.pi * frequency * ((k - 1) * dt + j * timestep))
                mocap[shaking, 0, shake_axis[shaking]] = palm0[shaking, shake_axis[shaking]] + offset[shaking]
            try:
                b.step(ids, nstep=steps // calls,
                       stage=mujoco.mjtStage.mjSTAGE_VEL if j == calls else mujoco.mjtStage.mjSTAGE_NONE)
            except mujoco.batch.SimulationError as exc:
                bad[list(exc.ids)] = True
        rel = xpos[:, ob] - xpos[:, pb]
        ok = np.isfinite(rel).all(axis=1)
        bad |= ~ok
        on = stepping  # still measured: this tick stepped it
        q = quat_relative(xquat[:, pb], xquat[:, ob])
        disp = np.where(bad, np.inf, np.where(on, np.maximum(disp, np.linalg.norm(rel - rel0, axis=1)), disp))
        rot = np.where(bad, np.inf, np.where(on, np.maximum(rot, quat_angle(q, q0)), rot))
        deep = np.where(bad, np.inf, np.where(on, np.maximum(deep, sensors.rigid_depth(sens)), deep))
        gone = on & ~bad & ~(sens[:, contact_adr] > 0).any(axis=1) & (disp > reach)
        left[gone] = k
        then = k % (window + 1)  # the ring's oldest: the pose window + 1 ticks ago
        if window < k < n_ticks:  # (at the last tick the trial ends anyway: not called at rest for that)
            rate = (n_ticks - k) / (window + 1)  # the ticks still to come over those the ring spans
            moved = np.linalg.norm(rel - past_rel[then], axis=1) * rate
            turned = quat_angle(q, past_q[then]) * rate
            still = on & ~gone & ~bad & ~shaking & (moved < REST_MOVE) & (turned < REST_TURN)
            rested[still] = k
        past_rel[then], past_q[then] = rel, q
    touching = (sens[:, contact_adr] > 0).any(axis=1) & ~bad & (left < 0)  # one that left touched none of it there
    out: dict[int, dict[str, Any]] = {}
    for j, i in enumerate(sims):
        e = ev[j]
        res: dict[str, Any] = {}
        for t, name in enumerate(trials):
            r = j * len(trials) + t
            entry: dict[str, Any] = {"displacement_m": float(disp[r]), "rotation_rad": float(rot[r]),
                                     "max_penetration_m": float(deep[r]), "contact": bool(touching[r]),
                                     "left_hand_s": float(left[r] * dt) if left[r] > 0 else None,
                                     "at_rest_s": float(rested[r] * dt) if rested[r] > 0 else None}
            if name in DIRECTIONS:
                entry["net_force_n"] = applied[r, :3].tolist()
            elif name in TORQUES:
                entry["torque_nm"] = applied[r, 3:].tolist()
            if name not in SHAKES:
                entry["pass"] = bool(disp[r] <= e.max_displacement and rot[r] <= e.max_rotation and touching[r]
                                     and deep[r] <= variants[j].config.success.max_penetration)
            res[name] = entry
        out[i] = res
    return out
