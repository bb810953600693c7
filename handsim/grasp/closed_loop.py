"""The closed loop on the hand's contact sensors: sensed contacts in, fingertip targets out.

Every control tick from the close on, for each simulation that runs it (``[grasp] loop =
"closed"``):

- a finger that touches during the close with its distal phalanx (its strongest felt point within
  that phalanx's length of its tip: the hand knows where on a finger it is touched) stops where it is;
  one touched on a link nearer the palm closes on, the link resting on the object as a finger
  wraps an edge, until its pad touches too;
- the first touch re-centres the palm on the object sensed where the planner was not told: the
  touch is read for a reaction time (``reaction`` ticks), and its mean felt point and direction
  give the object's horizontal offset from its perceived pose
  (``GraspObject.offset_from_contact``) and, where it touched a straight side (a box's face, a
  lying cylinder's side), its turn about the vertical (``GraspObject.turn_from_contact``); the
  palm moves by the offset and turns by the turn about the object sensed (min-jerk over ``RECENTRE_TICKS``,
  a palm on the object rising ``PALM_RISE`` and back), every finger waiting where it is and the
  touching ones backed off by ``BACKOFF`` along their pressing direction (and, in the squeeze, one
  not yet touching that the move would bring nearer the object sensed than ``RECENTRE_MIN`` by what
  it lacks of that); then the fingers go back to their plan from the moved palm, ``RESUME_STEP`` a tick;
- in the squeeze and the lift a touching finger's target moves along the sensed contact normal
  so that its normal force approaches the planned one (``FORCE_GAIN``); in the lift it also
  keeps its place relative to the palm across the normal, and the grasp's mean drift along the
  normals, against the servos' yield to the object's weight (``TANGENT_GAIN``; in an enveloping
  grasp only what drags a tip away from the hand: its object settles onto the palm);
- in the lift the fingers carry the felt load without letting the object sink: each touching
  finger's target moves along its tip's compliance (``FingerRows.stiffness``: the servo-held tip's,
  at the planned squeeze pose) by its share of the load, so that its servo adds a purely upward
  force and every tip rises by the sag the load would sink the object by (its weight on the tips'
  vertical springs side by side): the load anticipated through a model of the hand, as a person's
  grip anticipates the load it lifts (Flanagan & Wing 1997), the shape kept above correcting what
  the model misses; of the load, what the grip's normals push up (contacts below the equator: the
  object settles into their cage) is not friction's, and an enveloping grasp's palm carries its load
  (none there);
- in the lift and the hold the grip follows the load (``handsim/grasp/grip.py``): a felt lifting load
  (the upward part of the net force of the hand's contacts on the object) beyond the load the plan
  was sized for raises the whole grip, the planned forces scaled alike; in the hold, where the
  commands otherwise stand still, a grip so raised is regulated as in the lift;
- a palm facing down that feels the object from the descent to the squeeze's end, in a grasp
  that does not put the palm on it (a fingertip grasp from above: its palm planned clear of the
  object; from the side, rising would slide the palm along the object, not off it), rises off it by
  ``FORCE_GAIN`` per newton it presses with, as a finger rises off the table: a person does not
  crush what the fingers are about to hold (the box told 1 cm off its pose, its palm re-centred
  onto the box's top edge, pressed it into the table with 80 N through the close and the squeeze);
- in the descent, before any finger closes, a hand whose open finger lands on the object (told
  where it is not, the thumb comes down on a sphere's top) stops coming down and rises off it: the
  palm rises by the schedule's step down that tick (``Plan.palm_drop``) and by ``FORCE_GAIN`` per
  newton the finger presses with (pressed on through the descent, the thumb pushed the tripod's
  sphere with up to 8 N and set it rolling; rising slower than the descent, a baseball's thumb
  pressed its top with 10 N and never came round it); the re-centring on the close's first touch
  brings that halted height back down as the palm moves, beside the object sensed (or, sensed
  where planned, straight down); a hand that does not re-centre follows its planned descent;
- a finger that feels the table is lifted off it: its target moves up (in its plane) by
  ``FORCE_GAIN`` per newton it presses the table with, as the force loop moves a finger short of
  its force (the table's planned force is none);
- the schedule waits while the palm re-centres or its fingers go back, and at the squeeze's end
  until every finger touches; meanwhile a finger that reached its squeeze target without touching,
  or that lost its touch there (the object pushed off its pad), and in the lift one that never
  touched, closes further along its planned pressing direction until it touches, its target
  ``SEEK_LEAD`` ahead of its tip.

It reads contacts only as the hand feels them (``handsim/grasp/touch.py``: thresholded, noisy,
unlabelled), never the object's pose. Every moved target is kept within its finger's reach
(``FingerRows.reach``): beyond it the neural IK, whose θ2 = u2² has no gradient at 0, jumps
instead of converging.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from handsim.grasp.fingers import FingerRows
from handsim.grasp.grip import LoadCoupling
from handsim.grasp.phases import CLOSE, DESCEND, HOLD, LIFT, PALM_RISE, SQUEEZE, min_jerk
from handsim.objects.body import GraspObject
from handsim.objects.geometry import distances

__all__ = ["ClosedLoop", "Plan", "TickPlan", "FORCE_GAIN", "STEP_MAX", "OFFSET_MAX", "FORCE_DEADBAND", "TANGENT_GAIN",
           "RECENTRE_TICKS", "RECENTRE_MAX", "PALM_RISE", "BACKOFF", "SEEK_LEAD", "RESUME_STEP", "RECENTRE_MIN"]

# the force regulation: target motion per newton short of the planned force, per tick [m/N] (the
# servo-held fingertip is a spring of ~1 kN/m: a fifth of the error per tick), its largest step per
# tick and its largest offset from where the finger stopped [m]
FORCE_GAIN, STEP_MAX, OFFSET_MAX = 4e-4, 5e-4, 0.015
FORCE_DEADBAND = 0.05  # a force within 5% of the plan is left as it is
# the fingers keep the grasp's shape as the load arrives: from the lift's first tick, a touching
# fingertip that the object's weight drags along the surface relative to the palm (a servo yields
# to the load: the thumb, alone against four fingers, most) has its target moved back across the
# sensed normal by TANGENT_GAIN of its drift a tick (an integral action; the normal direction is
# the force loop's), as a person keeps an object level in the hand
TANGENT_GAIN = 0.2
# re-centring on the first touch: the palm moves by where the object was sensed over
# RECENTRE_TICKS, by at most RECENTRE_MAX [m] a side (a palm on the object rising by PALM_RISE [m]
# meanwhile), the touching fingers backed off by BACKOFF [m] along their pressing directions
RECENTRE_TICKS, RECENTRE_MAX, BACKOFF = 15, 0.02, 0.004
SEEK_LEAD = 0.003  # [m] how far ahead of its tip a finger seeking the object has its target
RESUME_STEP = 2.5e-4  # [m] a tick: how fast the fingers go back to their plan after a re-centring
RECENTRE_MIN = 0.002  # [m] an object sensed nearer than this to where it was perceived is left alone
# and turned about the vertical: a straight side touched (``GraspObject.turn_from_contact``) says how far
# the object is turned from its perceived yaw; the palm turns with it about the object sensed, by at most
# RECENTRE_TURN_MAX [rad] (2.3 σ of the unseen conditions' yaw noise), and only by a turn the felt direction's
# own noise makes in fewer than 1 read in 20: TURN_SIGNIFICANCE times it (``turn_noise``, [sensing]
# normal_noise, over the square root of the reads averaged; RECENTRE_TURN_MIN where the hand feels without
# noise): with the defaults 14°, so that an object where it was perceived is seldom turned by the noise alone
RECENTRE_TURN_MAX, RECENTRE_TURN_MIN, TURN_SIGNIFICANCE = 0.35, 0.01, 2.0

class Felt(Protocol):
    """What the closed loop reads of the contacts (``Touch``: as the hand feels them), per
    (simulation, finger) row: whether it feels the object (r,), its normal force on it (r,) [N],
    its strongest contact's direction into the object (r, 3) and point (r, 3) [m], its normal
    force on the table (r,) [N]; per simulation, whether its palm feels the object, its normal
    force on it (s,) [N] and the net force its hand's contacts put on it (s, 3) [N]."""

    def touching(self, sims: np.ndarray, fingers: np.ndarray) -> np.ndarray: ...

    def normal_force(self, sims: np.ndarray, fingers: np.ndarray) -> np.ndarray: ...


    def normal(self, sims: np.ndarray, fingers: np.ndarray) -> np.ndarray: ...

    def point(self, sims: np.ndarray, fingers: np.ndarray) -> np.ndarray: ...

    def table_force(self, sims: np.ndarray, fingers: np.ndarray) -> np.ndarray: ...

    def palm_touching(self, sims: np.ndarray) -> np.ndarray: ...

    def palm_force(self, sims: np.ndarray) -> np.ndarray: ...

    def net_force(self, sims: np.ndarray) -> np.ndarray: ...


Frames = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
Tips = Callable[[np.ndarray, np.ndarray], np.ndarray]


class Plan(Protocol):
    """What the closed loop reads of the schedule at one tick (``Schedule.tick_plan`` reads it
    as asked for; ``TickPlan`` holds it): each simulation's phase (n,) and whether its row ends
    the phase (n,); each IK row's planned target now and at the tick before (R, 2) [m]; how far
    each simulation's palm target comes down this tick (n,) [m]."""

    @property
    def phase(self) -> np.ndarray: ...

    @property
    def ends(self) -> np.ndarray: ...

    @property
    def targets(self) -> np.ndarray: ...

    @property
    def before(self) -> np.ndarray: ...

    @property
    def palm_drop(self) -> np.ndarray: ...


@dataclass
class TickPlan:
    """A ``Plan`` held as arrays (for tests, and for any caller without a schedule)."""

    phase: np.ndarray
    ends: np.ndarray
    targets: np.ndarray
    before: np.ndarray
    palm_drop: np.ndarray | None = None  # (n,) [m]; None: no palm comes down

    def __post_init__(self) -> None:
        if self.palm_drop is None:
            self.palm_drop = np.zeros(len(self.phase))


class ClosedLoop:
    """The closed loop's state over a batch's IK rows and simulations.

    Args:
        rows: the batch's IK rows.
        perceived: each simulation's object as its planner was told it.
        recentre: (n,) whether each simulation re-centres its palm (``[grasp] recentre``).
        palm_on_object: (n,) its palm was planned within ``PALM_RISE`` of the object (it rises
            while it re-centres: else it drags the object along).
        reaction: (n,) ticks each simulation reads its first touch for before it re-centres (1:
            at once; ``[sensing] reaction_time``).
        coupling: the grip's coupling to the felt load over the same rows (None: each finger's
            planned force throughout).
        palm_off: (n,) whether each simulation's palm rises off an object it feels before the lift
            (a palm facing down, planned clear of the object; None: every palm not on the object).
        turn_noise: (n,) the felt contact direction's noise a read [rad] (``[sensing] normal_noise``):
            a re-centring turns the palm only by more than ``TURN_SIGNIFICANCE`` times it (over the
            reads' square root; None: 0).

    Attributes:
        shift: (n, 3) the palm's shift from its schedule by the re-centring [m].
        palm_up: (n,) how far the palm rose off an object it pressed before the lift [m].
        landed_up: (n,) how far the descent halted over an open finger that landed on the object
            [m]; a re-centring brings it back down (from ``landed_from``, its height then).
        recentre_at: (n,) the tick each simulation's re-centring began (-1: not yet; -2: sensed
            where planned, never).
        shift_goal: (n, 3) where each re-centring takes the palm [m].
        turn, turn_goal: (n,) the palm's turn about the vertical by the re-centring, and where it
            goes [rad]; pivot: (n, 2) the point it turns about, the object as sensed [m].
        carry: (R, 2) each row's target offset that carries the felt load in the lift [m].
        compliance: (R, 2, 2) each row's tip compliance in its plane, ``FingerRows.stiffness``
            inverted [m/N].
    """

    def __init__(self, rows: FingerRows, perceived: Sequence[GraspObject], recentre: np.ndarray,
                 palm_on_object: np.ndarray, reaction: np.ndarray | None = None,
                 coupling: LoadCoupling | None = None, palm_off: np.ndarray | None = None,
                 turn_noise: np.ndarray | None = None) -> None:
        self.rows = rows
        self.coupling = coupling
        self.perceived = list(perceived)
        self.recentre_on = np.asarray(recentre, dtype=bool) & self._sim_closed(rows, len(perceived))
        self.palm_on_object = np.asarray(palm_on_object, dtype=bool)
        self.palm_off = ~self.palm_on_object if palm_off is None else np.asarray(palm_off, dtype=bool)
        self.any = bool(rows.closed.any())
        n, r = len(perceived), len(rows)
        self.shift = np.zeros((n, 3))
        self.palm_up = np.zeros(n)
        self.landed_up = np.zeros(n)
        self.landed_from = np.zeros(n)
        self.closed_sims = self._sim_closed(rows, n)
        self.recentre_at = np.full(n, -1)
        self.shift_goal = np.zeros((n, 3))
        self.turn, self.turn_goal, self.pivot = np.zeros(n), np.zeros(n), np.zeros((n, 2))
        self.turn_noise = np.zeros(n) if turn_noise is None else np.asarray(turn_noise, dtype=float)
        self.reaction = np.ones(n, dtype=int) if reaction is None else np.maximum(1, np.asarray(reaction, dtype=int))
        self.reading_from = np.full(n, -1)  # the tick each simulation's first touch was first felt (-1: not yet)
        self.read_row = np.zeros(n, dtype=int)  # the row it is read from
        self.read_sum = np.zeros((n, 6))  # the felt points and directions summed over the reads
        self.reads = np.zeros(n, dtype=int)
        self.touched = np.zeros(r, dtype=bool)  # has touched since the close began
        self.resuming = np.zeros(r, dtype=bool)  # going back to its plan after a re-centring
        self.stopped = np.zeros(r, dtype=bool)  # its target is where it stopped, not the plan's
        self.stop = np.zeros((r, 2))  # where it stopped [m]
        self.offset = np.zeros((r, 2))  # its offset along the sensed normal that holds its force [m]
        self.held_at = np.full((r, 2), np.nan)  # each tip where the lift found it, in its plane [m]
        self.carry = np.zeros((r, 2))  # its target's offset that carries the felt load without sagging [m]
        self.compliance = np.linalg.inv(rows.stiffness) if r else np.zeros((0, 2, 2))  # (R, 2, 2) [m/N]
        self._unchanged, self._nobody = np.zeros(n, dtype=bool), np.zeros(0, dtype=int)  # a tick where nothing changes

    @staticmethod
    def _sim_closed(rows: FingerRows, n: int) -> np.ndarray:
        out = np.zeros(n, dtype=bool)
        out[rows.sim[rows.closed]] = True
        return out

    @property
    def palm_offset(self) -> np.ndarray:
        """(n, 3) the palm's offset from its schedule: the re-centring's shift, its rise off an
        object it pressed, and the descent halted over a finger that landed on it [m]."""
        out = self.shift.copy()
        out[:, 2] += self.palm_up + self.landed_up
        return out

    # -- the targets ------------------------------------------------------------------------------
    def targets(self, planned: np.ndarray) -> np.ndarray:
        """(R, 2) the IK rows' targets: the plan's ``planned`` (R, 2), or where the loop has them."""
        if not self.any:
            return planned
        base = np.where(self.stopped[:, None], self.stop, planned)
        moved = self.stopped | self.offset.any(axis=1) | self.carry.any(axis=1)  # the plan's own targets are reachable
        if not moved.any():
            return base
        t = base + self.offset + self.carry
        r = np.linalg.norm(t[moved], axis=1)
        reach = self.rows.reach[moved]
        # within reach: beyond it (a finger backed off or pressed past its straight pose) the neural
        # IK, whose θ2 = u2² has no gradient at 0, jumps instead of converging
        t[moved] *= (np.clip(r, reach[:, 0], reach[:, 1]) / np.maximum(r, 1e-12))[:, None]
        return t

    # -- one tick ---------------------------------------------------------------------------------
    def update(self, k: int, plan: Plan, sensors: Felt, live: np.ndarray, frames: Frames,
               tips: Tips) -> tuple[np.ndarray, np.ndarray]:
        """Tick k: read the contacts, move the targets, decide who waits.

        Args:
            plan: the schedule at this tick.
            sensors: the contacts as the hand feels them after the last step.
            live: (n,) the simulations still running.
            frames: (sims, fingers) -> the plane frames of those rows now: origins (r, 3), axes (r, 3, 2).
            tips: (sims, fingers) -> those rows' fingertips in the world now (r, 3).

        Returns:
            (n,) the simulations whose targets changed, and the simulations whose schedule waits.
        """
        self._rise_off_palm_contact(plan, sensors, live)
        self._rise_off_landed_finger(plan, sensors, live)
        phase_r = plan.phase[self.rows.sim]
        active = self.rows.closed & live[self.rows.sim] & (phase_r >= CLOSE)
        if not active.any():
            return self._unchanged, self._nobody
        raised = self._feel_load(active, phase_r, sensors)
        if self._resting(k, active, phase_r) and not raised:
            return self._unchanged, self._nobody
        rows = np.flatnonzero(active)
        sims, fingers = self.rows.sim[rows], self.rows.finger[rows]
        found = sensors.touching(sims, fingers)
        self.touched[rows[found]] = True
        changed_sims = self._recentre(k, rows, sims, fingers, found, plan, sensors, tips)
        ramping = (self.recentre_at[sims] >= 0) & (k - self.recentre_at[sims] <= RECENTRE_TICKS)
        found = found & ~ramping  # while the palm moves the fingers wait, backed off
        changed_sims = np.union1d(changed_sims, self._resume(rows[self.resuming[rows]], found[self.resuming[rows]],
                                                             plan.targets))
        phase = plan.phase[sims]
        # touching in the close with its distal phalanx: stop where the finger is (its current
        # target); a finger touched on a link nearer the palm closes on, its link resting on the
        # object as the finger wraps it (stopped there, its pad never reaches the object)
        new = found & ~self.stopped[rows] & (phase == CLOSE)
        if new.any():
            far = np.linalg.norm(sensors.point(sims[new], fingers[new]) - tips(sims[new], fingers[new]), axis=1)
            new[new] = far <= self.rows.distal[rows[new]]
        if new.any():
            r = rows[new]
            self.stop[r] = plan.before[r]
            self.stopped[r] = True
        changed = new.copy()
        # in the squeeze and the lift, the planned force along the sensed normal, in the finger's
        # plane; in the hold the commands stand still (the held object comes to rest)
        regulate = found & ((phase == SQUEEZE) | (phase == LIFT))
        if self.coupling is not None:  # a grip the felt load raised is held in the hold too
            regulate |= found & ((phase == LIFT) | (phase == HOLD)) & (self.coupling.scale[sims] > 1.0)
        if regulate.any():
            sm, fg = sims[regulate], fingers[regulate]
            # the normal force (r,) [N] and slot 0's normal (r, 3), from the finger into the object
            changed[regulate] = self._regulate(rows[regulate], sm, fg, sensors.normal_force(sm, fg), sensors.normal(sm, fg),
                                               frames)
        lifting = found & (phase == LIFT)
        if lifting.any():
            sm, fg = sims[lifting], fingers[lifting]
            held = (phase == LIFT) & self.touched[rows]  # the grasp as it holds the object, a contact's flicker aside
            changed[held] |= self._carry_load(rows[held], sims[held], fingers[held], sensors, frames)
            changed[lifting] |= self._keep_shape(rows[lifting], sm, fg, sensors.normal(sm, fg), frames, tips)
        on_table = sensors.table_force(sims, fingers)
        pressing = (on_table > 0.0) & (phase <= LIFT)
        if pressing.any():
            changed[pressing] |= self._off_table(rows[pressing], sims[pressing], fingers[pressing], on_table[pressing],
                                                 frames)
        # the schedule waits while the palm re-centres or its fingers go back, and at the squeeze's
        # end until every finger touches; meanwhile a finger not touching (never, or no longer: the
        # object pushed off its pad) seeks the object, and in the lift one that never touched (one
        # that did and feels nothing this tick is a contact's flicker under the noise)
        squeezed = (phase == SQUEEZE) & plan.ends[sims]
        busy = (ramping | self.resuming[rows]) & (phase <= SQUEEZE)
        reading = (self.reading_from[sims] >= 0) & (self.recentre_at[sims] == -1)  # its first touch read: all wait
        wait = np.unique(sims[busy | reading | (squeezed & ~found)])
        seek = ((~self.touched[rows] & (phase == LIFT)) | (squeezed & ~found)) & ~ramping
        if seek.any():
            changed[seek] = self._seek(rows[seek], sims[seek], fingers[seek], plan.targets, frames, tips)
        out = np.zeros(len(live), dtype=bool)
        out[sims[changed]] = True
        out[changed_sims] = True
        return out, wait

    def _feel_load(self, active: np.ndarray, phase: np.ndarray, sensors: Felt) -> bool:
        """The simulations whose active rows touch in the lift or the hold feel their load
        (``LoadCoupling.feel``); whether any of them holds a grip the load raised."""
        if self.coupling is None:
            return False
        rows = np.flatnonzero(active & (phase >= LIFT))
        if not len(rows):
            return False
        found = sensors.touching(self.rows.sim[rows], self.rows.finger[rows])
        if not found.any():
            return False
        held = np.unique(self.rows.sim[rows[found]])
        self.coupling.feel(held, sensors.net_force(held))
        return bool((self.coupling.scale[held] > 1.0).any())

    def _rise_off_palm_contact(self, plan: Plan, sensors: Felt, live: np.ndarray) -> None:
        """A palm facing down, planned clear of the object (``palm_off``), that feels it from the
        descent to the squeeze's end rises by ``FORCE_GAIN`` a newton (at most ``STEP_MAX`` a tick)."""
        sims = np.flatnonzero(self.closed_sims & live & self.palm_off & (plan.phase >= DESCEND)
                              & (plan.phase <= SQUEEZE))
        if len(sims):
            force = sensors.palm_force(sims)
            pressing = force > 0.0
            if pressing.any():
                self.palm_up[sims[pressing]] += np.minimum(FORCE_GAIN * force[pressing], STEP_MAX)

    def _rise_off_landed_finger(self, plan: Plan, sensors: Felt, live: np.ndarray) -> None:
        """In the descent, a hand one of whose open fingers lands on the object halts and rises: by
        the schedule's step down this tick and by ``FORCE_GAIN`` a newton of the finger that
        presses hardest (at most ``STEP_MAX``). The close's first touch brings it back down, as it
        re-centres the palm (``_recentre``: also where the object is sensed where planned), so a hand
        that does not re-centre (``[grasp] recentre = false``) follows its planned descent."""
        descending = live & (plan.phase == DESCEND) & self.recentre_on  # (without re-centring nothing would bring it down)
        if not descending.any():  # (every tick after the descent: nothing more to do here)
            return
        rows = np.flatnonzero(self.rows.closed & descending[self.rows.sim])
        if not len(rows):
            return
        sm, fg = self.rows.sim[rows], self.rows.finger[rows]
        landed = sensors.touching(sm, fg)
        if not landed.any():
            return
        hardest = np.zeros(len(live))
        np.maximum.at(hardest, sm[landed], sensors.normal_force(sm[landed], fg[landed]))
        up = np.flatnonzero(hardest > 0.0)
        # the descent halts (the palm's step down this tick undone) and the hand backs off; the
        # re-centring on that touch brings it back down beside the object (``_recentre``)
        self.landed_up[up] += plan.palm_drop[up] + np.minimum(FORCE_GAIN * hardest[up], STEP_MAX)

    def _resting(self, k: int, active: np.ndarray, phase: np.ndarray) -> bool:
        """Nothing can change this tick: every active row is in the hold (where the commands stand
        still), none goes back to its plan, no palm is moving. (Phases only go forward, and what
        the update would still note, a touch, is read before the hold only.)"""
        if not (phase[active] == HOLD).all() or self.resuming[active].any():
            return False
        return not ((self.recentre_at >= 0) & (k - self.recentre_at <= RECENTRE_TICKS)).any()

    def _resume(self, r: np.ndarray, found: np.ndarray, planned: np.ndarray) -> np.ndarray:
        """After a re-centring, rows ``r`` go towards their plan's target until touching or there;
        returns their simulations (their targets changed)."""
        if not len(r):
            return np.zeros(0, dtype=int)
        self.resuming[r[found]] = False  # touching: it stops where it is
        r = r[~found]
        gap = planned[r] - self.stop[r]
        dist = np.linalg.norm(gap, axis=1)
        there = dist <= RESUME_STEP
        self.stop[r] += gap * np.minimum(1.0, RESUME_STEP / np.maximum(dist, 1e-12))[:, None]
        self.stopped[r[there]] = False
        self.resuming[r[there]] = False
        return self.rows.sim[r]

    def _regulate(self, r: np.ndarray, sims: np.ndarray, fingers: np.ndarray, force: np.ndarray, normal: np.ndarray,
                  frames: Frames) -> np.ndarray:
        """Move rows ``r``'s targets along the sensed normal towards their planned force; (r,)
        whose target moved."""
        _, axes = frames(sims, fingers)
        push = np.einsum("rik,ri->rk", axes, normal)  # the normal in the plane
        goal = self.rows.force[r] if self.coupling is None else self.coupling.force(r)
        err = goal - force  # [N] short of the plan: push further in
        err[np.abs(err) < FORCE_DEADBAND * goal] = 0.0  # close enough: no new IK
        step = np.clip(FORCE_GAIN * err, -STEP_MAX, STEP_MAX)
        self.offset[r] = np.clip(self.offset[r] + step[:, None] * push, -OFFSET_MAX, OFFSET_MAX)
        return step != 0.0

    def _carry_load(self, r: np.ndarray, sims: np.ndarray, fingers: np.ndarray, sensors: Felt,
                    frames: Frames) -> np.ndarray:
        """Rows ``r`` (holding the object in the lift) carry the felt load without letting the object
        sink: each target moves along its tip's compliance by its share of the load (a fingertip
        grasp; the palm carries an enveloping grasp's); (r,) whose target moved."""
        before = self.carry[r].copy()
        free = ~self.palm_on_object[sims]
        if not free.any():
            return np.zeros(len(r), dtype=bool)
        rr, sims, fingers = r[free], sims[free], fingers[free]
        _, axes = frames(sims, fingers)
        up = axes[:, 2, :]  # the world's +z in each plane (r, 2)
        compliance = self.compliance[rr]  # (r, 2, 2) [m/N]
        give = np.einsum("rk,rkl,rl->r", up, compliance, up)  # how far a newton up raises the tip [m/N]
        group, inv = np.unique(sims, return_inverse=True)
        stiff = np.zeros(len(group))  # the grasp's vertical stiffness, its tips side by side [N/m]
        np.add.at(stiff, inv, 1.0 / np.maximum(give, 1e-12))
        if self.coupling is not None:
            felt = self.coupling.load[group]
            load = np.where(np.isnan(felt), 0.0, felt)
        else:
            load = np.maximum(sensors.net_force(group)[:, 2], 0.0)
        # of the load, what the grip's normals lift (contacts below the equator press the object up:
        # it settles into their cage) is not friction's: only the rest sags the tips
        w = self.rows.force[rr] if self.coupling is None else self.coupling.force(rr)
        lifts = np.bincount(inv, weights=w * -self.rows.normal[rr, 2], minlength=len(group))
        load = np.maximum(load - lifts, 0.0)
        rise = load / np.maximum(stiff, 1e-12)  # [m] the sag the load would sink the object by
        share = rise[inv] / np.maximum(give, 1e-12)  # [N] each tip's upward force that cancels it
        self.carry[rr] = np.clip(share[:, None] * np.einsum("rkl,rl->rk", compliance, up), -OFFSET_MAX, OFFSET_MAX)
        return np.any(np.abs(self.carry[r] - before) > 1e-5, axis=1)

    def _keep_shape(self, r: np.ndarray, sims: np.ndarray, fingers: np.ndarray, normal: np.ndarray, frames: Frames,
                    tips: Tips) -> np.ndarray:
        """Rows ``r`` (touching, in the lift) move their targets back by TANGENT_GAIN of their
        tips' drift from where the lift found them, in their planes: across the sensed normal each
        its own, along it the grasp's force-weighted mean (an enveloping grasp: see below);
        (r,) whose target moved."""
        origin, axes = frames(sims, fingers)
        tip = np.einsum("rij,ri->rj", axes, tips(sims, fingers) - origin)  # in the plane
        new = np.isnan(self.held_at[r, 0])
        self.held_at[r[new]] = tip[new]
        drift = self.held_at[r] - tip
        push = np.einsum("rik,ri->rk", axes, normal)
        push /= np.maximum(np.linalg.norm(push, axis=1, keepdims=True), 1e-12)
        across = drift - np.einsum("rk,rk->r", drift, push)[:, None] * push  # the normal is the force loop's
        # Along the normals the force loop sets the squeeze, not where the squeeze sits: fingers
        # whose planned forces no longer balance (one lost, the object's weight on one side) carry
        # the object along their normals, each at its force. The grasp's force-weighted mean drift
        # (a translation of every tip alike keeps the squeeze) comes back along each normal.
        world = np.einsum("rik,rk->ri", axes, drift)
        w = self.rows.force[r]
        group, inv = np.unique(sims, return_inverse=True)
        mean = np.zeros((len(group), 3))
        np.add.at(mean, inv, w[:, None] * world)
        total = np.zeros(len(group))
        np.add.at(total, inv, w)
        mean /= np.maximum(total, 1e-12)[:, None]
        common = np.einsum("rik,ri->rk", axes, mean[inv])
        along = np.einsum("rk,rk->r", common, push)[:, None] * push
        # an enveloping grasp lets the object settle onto the palm that carries it: a tip carried
        # towards the hand (its plane's origin, the knuckle on the palm) is left there, and the
        # grasp's mean drift along the normals is the palm's to take; a tip the weight drags away
        # from the hand is brought back like any other
        carried = self.palm_on_object[sims]
        if carried.any():
            settling = carried & (np.einsum("rk,rk->r", across, tip) > 0.0)  # back = away from the origin
            across[settling] = 0.0
            along[carried] = 0.0
        correction = across + along
        step = np.clip(TANGENT_GAIN * correction, -STEP_MAX, STEP_MAX)
        step[np.linalg.norm(correction, axis=1) < 1e-4] = 0.0  # within 0.1 mm: left as it is (no new IK)
        before = self.offset[r].copy()
        self.offset[r] = np.clip(before + step, -OFFSET_MAX, OFFSET_MAX)
        return np.any(self.offset[r] != before, axis=1)

    def _off_table(self, r: np.ndarray, sims: np.ndarray, fingers: np.ndarray, force: np.ndarray,
                   frames: Frames) -> np.ndarray:
        """Rows ``r``, feeling the table with ``force`` (r,) [N], move their targets up in their
        planes by ``FORCE_GAIN`` a newton (at most ``STEP_MAX`` a tick); (r,) whose target moved
        (a plane with no upward direction in it cannot lift the finger)."""
        _, axes = frames(sims, fingers)
        up = axes[:, 2, :]  # the world's +z in each plane (r, 2)
        size = np.linalg.norm(up, axis=1)
        can = size > 0.1
        step = np.minimum(FORCE_GAIN * force, STEP_MAX) * can
        before = self.offset[r].copy()
        self.offset[r] = np.clip(before + step[:, None] * up / np.maximum(size, 1e-12)[:, None], -OFFSET_MAX, OFFSET_MAX)
        return np.any(self.offset[r] != before, axis=1)

    def _seek(self, r: np.ndarray, sims: np.ndarray, fingers: np.ndarray, planned: np.ndarray, frames: Frames,
              tips: Tips) -> np.ndarray:
        """Rows ``r`` close further along their planned pressing direction, their target
        ``SEEK_LEAD`` ahead of the tip (a target far ahead would strike the object when it came),
        bounded like the regulation's offset; (r,) whose target moved."""
        before = self.offset[r].copy()
        origin, rot = frames(sims, fingers)
        tip = np.einsum("rij,ri->rj", rot, tips(sims, fingers) - origin)  # in the plane
        base = np.where(self.stopped[r, None], self.stop[r], planned[r])  # without its offset
        inward = self.rows.inward[r]
        ahead = np.einsum("ri,ri->r", tip + SEEK_LEAD * inward - base - before, inward)
        step = np.clip(ahead, 0.0, STEP_MAX)  # forward only, at most STEP_MAX a tick
        self.offset[r] = np.clip(before + step[:, None] * inward, -OFFSET_MAX, OFFSET_MAX)
        return np.any(self.offset[r] != before, axis=1)

    def _recentre(self, k: int, rows: np.ndarray, sims: np.ndarray, fingers: np.ndarray, found: np.ndarray,
                  plan: Plan, sensors: Felt, tips: Tips) -> np.ndarray:
        """Re-centre the palm on an object sensed where the planner was not told (the module
        docstring); returns the simulations whose finger targets changed."""
        out: list[int] = []
        if not self.recentre_on.any():
            return np.array(out, dtype=int)
        phase = plan.phase[sims]
        closing = (phase == CLOSE) | (phase == SQUEEZE)
        first = found & self.recentre_on[sims] & (self.recentre_at[sims] == -1) & (self.reading_from[sims] == -1) & closing
        if first.any():  # each simulation's first touching row is read from now, for its reaction time
            idx = np.flatnonzero(first)
            new_sims, at = np.unique(sims[idx], return_index=True)
            self.reading_from[new_sims] = k
            self.read_row[new_sims] = rows[idx[at]]
            self.read_sum[new_sims] = 0.0
            self.reads[new_sims] = 0
        reading = np.flatnonzero((self.reading_from >= 0) & (self.recentre_at == -1))
        if len(reading):
            where = np.full(len(self.rows), -1)
            where[rows] = np.arange(len(rows))
            j = where[self.read_row[reading]]
            ok = j >= 0
            ok[ok] = found[j[ok]]  # its row still feels the object: one more read
            j, s_ok = j[ok], reading[ok]
            self.read_sum[s_ok, :3] += sensors.point(sims[j], fingers[j])
            self.read_sum[s_ok, 3:] += sensors.normal(sims[j], fingers[j])
            self.reads[s_ok] += 1
            due = reading[(k - self.reading_from[reading] + 1 >= self.reaction[reading]) & (self.reads[reading] > 0)]
            late = (plan.phase[due] != CLOSE) & (plan.phase[due] != SQUEEZE)
            self.recentre_at[due[late]] = -2  # read to the squeeze's end: too late to move the palm
            due = due[~late]
        else:
            due = reading
        if len(due):
            new_sims = due
            pos = self.read_sum[due, :3] / self.reads[due, None]
            normal = self.read_sum[due, 3:] / np.maximum(np.linalg.norm(self.read_sum[due, 3:], axis=1, keepdims=True),
                                                         1e-12)
            goal = np.array([self.perceived[int(i)].offset_from_contact(p, nrm)
                             for i, p, nrm in zip(new_sims, pos, normal)]).reshape(-1, 3)
            turn = np.array([self.perceived[int(i)].turn_from_contact(p, nrm, g)
                             for i, p, nrm, g in zip(new_sims, pos, normal, goal)])
            noise = self.turn_noise[new_sims] / np.sqrt(np.maximum(self.reads[new_sims], 1))  # the mean read's [rad]
            least = np.maximum(TURN_SIGNIFICANCE * noise, RECENTRE_TURN_MIN)
            turn = np.where(np.abs(turn) > least, np.clip(turn, -RECENTRE_TURN_MAX, RECENTRE_TURN_MAX), 0.0)
            off = (np.linalg.norm(goal, axis=1) >= RECENTRE_MIN) | (turn != 0.0)
            goal[~off] = 0.0  # sensed where planned: nothing to correct across
            # a hand halted over a finger that landed in the descent comes back down all the same
            far = off | (self.landed_up[new_sims] > 0.0)
            self.recentre_at[new_sims[~far]] = -2  # nothing to correct, ever
            new_sims, goal, turn = new_sims[far], goal[far], turn[far]
            self.shift_goal[new_sims] = np.clip(goal, -RECENTRE_MAX, RECENTRE_MAX)
            self.turn_goal[new_sims] = turn
            self.pivot[new_sims] = np.array([self.perceived[int(i)].centre[:2] for i in new_sims]).reshape(-1, 2) \
                + self.shift_goal[new_sims, :2]
            # a palm on the object (or planned within PALM_RISE of it) rises by PALM_RISE while it
            # moves: else it drags the object along
            on = sensors.palm_touching(new_sims) | self.palm_on_object[new_sims]
            self.shift_goal[new_sims, 2] = np.where(on, PALM_RISE, 0.0)
            self.recentre_at[new_sims] = k
            self.landed_from[new_sims] = self.landed_up[new_sims]
            hold = self.rows.of_sims(new_sims)  # every finger waits where it is
            self.stop[hold] = np.where(self.stopped[hold, None], self.stop[hold], plan.before[hold])
            self.stopped[hold] = True
            # the touching ones back off along their pressing direction (``targets`` keeps it within
            # reach), and one not yet touching that the palm's move would bring nearer the object
            # sensed than ``RECENTRE_MIN`` backs off by what it lacks (``_short_of_clearance``: the
            # pinch's index, told a ball 1 cm off across its planes, caught its side as the palm moved
            # and dragged it away rolling)
            amount = np.where(self.touched[hold], BACKOFF, self._short_of_clearance(hold, plan, tips))
            back = amount > 0.0
            self.stop[hold[back]] -= amount[back, None] * self.rows.inward[hold[back]]
            out.extend(new_sims.tolist())
        # palms moving now (a finished move keeps its last shift)
        going = np.flatnonzero((self.recentre_at >= 0) & (k - self.recentre_at <= RECENTRE_TICKS))
        if len(going):
            s = np.clip((k - self.recentre_at[going]) / RECENTRE_TICKS, 0.0, 1.0)
            self.shift[going, :2] = min_jerk(s)[:, None] * self.shift_goal[going, :2]
            self.turn[going] = min_jerk(s) * self.turn_goal[going]
            self.shift[going, 2] = np.sin(np.pi * s) * self.shift_goal[going, 2]  # up and back down
            self.landed_up[going] = (1.0 - min_jerk(s)) * self.landed_from[going]  # down beside the object sensed
            done = going[k - self.recentre_at[going] == RECENTRE_TICKS]
            if len(done):  # the palm is there: the fingers go back to their plan, RESUME_STEP a tick
                r = self.rows.of_sims(done)
                self.resuming[r] = True
                self.touched[r] = False
                out.extend(done.tolist())
        return np.array(sorted(set(out)), dtype=int)

    def _short_of_clearance(self, rows: np.ndarray, plan: Plan, tips: Tips) -> np.ndarray:
        """(r,) [m] How far each of rows ``rows`` (of simulations whose palm starts moving by
        ``shift_goal``), not touching, in the squeeze (at the object's surface; in the close a finger
        is still on its way, clear of it), would come nearer the object sensed than ``RECENTRE_MIN``
        (the loop's resolution of where the object is: an offset under it is left alone) as the palm
        moves, at most ``BACKOFF``: its pad's least clearance to the perceived object's surface
        moved by the goal, at a quarter, half, three quarters and the whole of the move (the object
        sensed where the palm goes: relative to it the tip then lies where it lies now relative to
        the perceived one); 0 for the others."""
        out = np.zeros(len(rows))
        sims = self.rows.sim[rows]
        ask = np.flatnonzero(~self.touched[rows] & (plan.phase[sims] == SQUEEZE))
        if not len(ask):
            return out
        tip = tips(sims[ask], self.rows.finger[rows[ask]])
        if tip is None:
            return out
        for j, p in zip(ask, np.asarray(tip, dtype=float)):
            i = int(sims[j])
            obj = self.perceived[i]
            v, f = obj.shape.world(obj.centre, obj.yaw)
            goal = self.shift_goal[i]
            points = p[None] - (1.0 - np.array([0.25, 0.5, 0.75, 1.0]))[:, None] * goal[None]
            clearance = float(distances(v[f], points).min()) - self.rows.tip_radius[rows[j]]
            out[j] = min(BACKOFF, max(0.0, RECENTRE_MIN - clearance))
        return out

    def grip(self, i: int) -> tuple[float, float | None]:
        """Simulation i's grip scale and its felt load [N] (None: never felt; ``LoadCoupling``)."""
        if self.coupling is None:
            return 1.0, None
        load = float(self.coupling.load[i])
        return float(self.coupling.scale[i]), (None if np.isnan(load) else load)

    def turned(self, i: int) -> float | None:
        """Simulation i's turn of the palm about the vertical by its re-centring [rad], None where it did not turn."""
        return float(self.turn_goal[i]) if self.recentre_at[i] >= 0 and self.turn_goal[i] != 0.0 else None

    def recentred(self, i: int) -> list[float] | None:
        """Simulation i's re-centring of the palm (x, y) [m], None where it did not move."""
        return self.shift_goal[i, :2].tolist() if self.recentre_at[i] >= 0 else None
