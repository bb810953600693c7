"""The grasp controller's parts, each on small hand-made inputs: the schedule's pointers and waits,
the closed loop's rules, the health check's reasons, the plan cache, the twist a plan resists."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from handsim.grasp.closed_loop import (
    BACKOFF,
    FORCE_GAIN,
    RECENTRE_MIN,
    RECENTRE_TICKS,
    SEEK_LEAD,
    STEP_MAX,
    ClosedLoop,
    TickPlan,
)
from handsim.grasp.fingers import FingerRows
from handsim.grasp.grip import GRIP_SAFETY, LoadCoupling
from handsim.grasp.health import Health
from handsim.grasp.monitor import beyond, seating, sustained
from handsim.grasp.phases import CLOSE, DESCEND, HOLD, LIFT, PHASES, SQUEEZE
from handsim.grasp.planner import FingerPlan, GraspPlan, twist_capacity
from handsim.grasp.plans import PlanCache
from handsim.grasp.schedule import WAIT_MAX, Schedule
from handsim.objects.body import GraspObject, make_shape
from handsim.objects.scene import TORSION
from handsim.physics.hand import stiffness_along


# -- the schedule --------------------------------------------------------------------------------
def _variant(ticks: dict[str, int], fingers: int = 1, closed: bool = True) -> SimpleNamespace:
    """A variant as the schedule sees it: per phase, palm targets and fingertip targets; the palm's
    x is the tick's number, the fingertips' x too (so a row says which tick it is)."""
    schedule, k = [], 0
    for p in PHASES:
        t = ticks.get(p.name, 0)
        palm = np.zeros((t, 3))
        palm[:, 0] = np.arange(k, k + t)
        desired = np.zeros((t, fingers, 2))
        desired[:, :, 0] = np.arange(k, k + t)[:, None]
        schedule.append((p, palm, desired))
        k += t
    return SimpleNamespace(schedule=schedule, n_ticks=k, closed_loop=closed, active=list(range(fingers)))


TICKS = {"settle": 2, "descend": 2, "close": 3, "squeeze": 2, "lift": 2, "hold": 2}


def test_the_schedule_walks_each_simulations_rows_and_ends_there() -> None:
    s = Schedule([_variant(TICKS)], np.array([0]))
    seen = []
    while s.running().any():
        seen.append((int(s.palm_now()[0, 0]), int(s.phase_now[0]), bool(s.last_now()[0])))
        s.advance()
    assert [x for x, _, _ in seen] == list(range(13))
    assert [p for _, p, _ in seen] == [0, 0, 1, 1, 2, 2, 2, 3, 3, 4, 4, 5, 5]
    assert [x for x, _, last in seen if last] == [1, 3, 6, 8, 10, 12], "the last tick of each phase"
    assert s.phase_now[0] == -1, "past its end"


def test_waiting_repeats_the_row_without_moving_targets_or_ending_the_phase() -> None:
    s = Schedule([_variant(TICKS), _variant(TICKS)], np.array([0, 1]))
    for _ in range(8):  # to the last tick of the squeeze (row 8)
        s.advance()
    assert s.phase_now.tolist() == [SQUEEZE, SQUEEZE] and s.ends_phase().all()
    s.hold(np.array([0]))
    assert s.last_now().tolist() == [False, True], "a waiting simulation does not end its phase"
    s.advance()
    assert s.palm_now()[:, 0].tolist() == [8, 9], "simulation 0 repeats its row, 1 goes on"
    assert s.targets_now()[:, 0].tolist() == [8, 9] and s.targets_before()[:, 0].tolist() == [8, 8]
    assert s.moving_now()[0] == False, "a repeated row's targets do not move"  # noqa: E712
    assert s.last_now()[0], "it may end the phase now"
    assert s.ticks.tolist() == [14, 13]


def test_waits_are_bounded_and_an_open_loop_never_waits() -> None:
    s = Schedule([_variant(TICKS), _variant(TICKS, closed=False)], np.array([0, 1]))
    for _ in range(3 * WAIT_MAX):
        s.hold(np.array([0, 1]))
        s.advance()
    assert s.waited.tolist() == [WAIT_MAX, 0]
    assert s.longest == 13 + WAIT_MAX


def test_a_schedule_runs_again_from_its_start_unchanged() -> None:
    s = Schedule([_variant(TICKS)], np.array([0]))
    tables = (s.palm.copy(), s.phase.copy(), s.targets.copy())
    for _ in range(6):
        s.hold(np.array([0]))
        s.advance()
        s.advance()
    s.start()
    assert s.at.tolist() == [0] and s.waited.tolist() == [0]
    np.testing.assert_array_equal(s.palm, tables[0])
    np.testing.assert_array_equal(s.phase, tables[1])
    np.testing.assert_array_equal(s.targets, tables[2])


# -- the closed loop -----------------------------------------------------------------------------
class FakeSensors:
    """Contact sensors whose readings a test sets: per row (finger) found, force, normal, point."""

    def __init__(self, rows: int) -> None:
        self.found = np.zeros(rows, dtype=bool)
        self.force = np.zeros(rows)
        self.normals = np.tile([1.0, 0.0, 0.0], (rows, 1))
        self.points = np.zeros((rows, 3))
        self.table = np.zeros(rows)
        self.palm = False
        self.net = np.zeros(3)  # the hand's net force on the object [N]
        self.palm_pressing = 0.0  # the palm's normal force on it [N]

    def touching(self, sims: np.ndarray, fingers: np.ndarray) -> np.ndarray:
        return self.found[fingers]

    def normal_force(self, sims: np.ndarray, fingers: np.ndarray) -> np.ndarray:
        return self.force[fingers]

    def normal(self, sims: np.ndarray, fingers: np.ndarray) -> np.ndarray:
        return self.normals[fingers]

    def point(self, sims: np.ndarray, fingers: np.ndarray) -> np.ndarray:
        return self.points[fingers]

    def table_force(self, sims: np.ndarray, fingers: np.ndarray) -> np.ndarray:
        return self.table[fingers]

    def palm_touching(self, sims: np.ndarray) -> np.ndarray:
        return np.full(len(sims), self.palm)

    def net_force(self, sims: np.ndarray) -> np.ndarray:
        return np.tile(self.net, (len(sims), 1))

    def palm_force(self, sims: np.ndarray) -> np.ndarray:
        return np.full(len(sims), self.palm_pressing)


def _still_tips(sims: np.ndarray, fingers: np.ndarray) -> np.ndarray:
    """Fingertips that do not move (the shape-keeping of the lift has nothing to correct)."""
    return np.column_stack([np.full(len(fingers), 0.05), np.zeros(len(fingers)), 0.01 * fingers])


def _rows(n: int = 2, force: float = 2.0) -> FingerRows:
    """n rows of one simulation, planes aligned with the world x-z plane; each presses along +x
    (the object's outward normal -x where it presses)."""
    return FingerRows(sim=np.zeros(n, dtype=int), finger=np.arange(n), actuators=np.zeros((n, 2), dtype=int),
                      scale=np.ones((n, 2)), reach=np.tile([0.02, 0.1], (n, 1)), closed=np.ones(n, dtype=bool),
                      force=np.full(n, force), inward=np.tile([1.0, 0.0], (n, 1)), normal=np.tile([-1.0, 0.0, 0.0], (n, 1)),
                      seeds=tuple((0, k) for k in range(n)), distal=np.full(n, 0.02),
                      stiffness=np.tile(1000.0 * np.eye(2), (n, 1, 1)), tip_radius=np.full(n, 0.008))


def _frames(sims: np.ndarray, fingers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rot = np.tile(np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]]), (len(fingers), 1, 1))  # plane (x, y) = world (x, z)
    return np.zeros((len(fingers), 3)), rot


def _loop(rows: FingerRows, recentre: bool = False, obj: GraspObject | None = None,
          coupling: LoadCoupling | None = None) -> ClosedLoop:
    obj = obj or GraspObject(make_shape("sphere", (0.02,)), 0.1, 1.0)
    return ClosedLoop(rows, [obj], np.array([recentre]), np.array([False]), coupling=coupling)


def _plan(phase: int, targets: np.ndarray, before: np.ndarray | None = None, ends: bool = False) -> TickPlan:
    return TickPlan(np.array([phase]), np.array([ends]), targets, targets if before is None else before)


def test_a_finger_touching_in_the_close_stops_at_its_last_target() -> None:
    rows, sensors = _rows(), FakeSensors(2)
    loop = _loop(rows)
    before, now = np.array([[0.05, 0.0], [0.05, 0.01]]), np.array([[0.051, 0.0], [0.051, 0.01]])
    sensors.found[0] = True
    sensors.points[0] = _still_tips(np.zeros(1, dtype=int), np.zeros(1, dtype=int))[0] + [0.005, 0.0, 0.0]  # on its pad
    changed, wait = loop.update(1, _plan(CLOSE, now, before), sensors, np.array([True]), _frames, _still_tips)
    assert changed[0] and not len(wait)
    np.testing.assert_array_equal(loop.targets(now), [[0.05, 0.0], [0.051, 0.01]])  # "row 0 stopped, row 1 follows the plan"


def test_a_finger_touched_on_a_link_nearer_the_palm_closes_on_and_one_touched_on_its_pad_stops() -> None:
    rows, sensors = _rows(), FakeSensors(2)
    loop = _loop(rows)
    before, now = np.array([[0.05, 0.0], [0.05, 0.01]]), np.array([[0.051, 0.0], [0.051, 0.01]])
    tips = _still_tips(np.zeros(2, dtype=int), np.arange(2))
    sensors.found[:] = True
    sensors.points[0] = tips[0] + [-0.03, 0.0, 0.0]  # 3 cm from its tip, beyond its 2 cm distal phalanx: a proximal link
    sensors.points[1] = tips[1] + [0.0, 0.0, -0.015]  # within it: the pad's phalanx
    loop.update(1, _plan(CLOSE, now, before), sensors, np.array([True]), _frames, _still_tips)
    np.testing.assert_array_equal(loop.targets(now), [[0.051, 0.0], [0.05, 0.01]])  # "row 0 follows its plan, row 1 stopped"
    later = now + [0.001, 0.0]
    sensors.points[0] = tips[0]  # the wrapping finger's pad arrives: now it stops
    loop.update(2, _plan(CLOSE, later, now), sensors, np.array([True]), _frames, _still_tips)
    np.testing.assert_array_equal(loop.targets(later + 0.001), [[0.051, 0.0], [0.05, 0.01]])


def test_the_force_regulation_moves_the_target_along_the_sensed_normal_and_rests_in_its_deadband() -> None:
    rows, sensors = _rows(force=2.0), FakeSensors(2)
    loop = _loop(rows)
    t = np.array([[0.05, 0.0], [0.05, 0.01]])
    sensors.found[:] = True
    sensors.force[:] = [1.0, 1.95]  # 1 N short; within 5 % of the plan
    changed, _ = loop.update(1, _plan(SQUEEZE, t), sensors, np.array([True]), _frames, _still_tips)
    step = min(FORCE_GAIN * 1.0, STEP_MAX)
    np.testing.assert_allclose(loop.offset, [[step, 0.0], [0.0, 0.0]], atol=1e-15)  # along +x, the sensed normal
    sensors.force[0] = 3.0  # too hard now: back off
    loop.update(2, _plan(LIFT, t), sensors, np.array([True]), _frames, _still_tips)
    np.testing.assert_allclose(loop.offset[0], [step - min(FORCE_GAIN, STEP_MAX), 0.0], atol=1e-15)
    sensors.force[0] = 2.05  # within the deadband: in the hold too, the commands stand still
    before = loop.offset.copy()
    changed, _ = loop.update(3, _plan(HOLD, t), sensors, np.array([True]), _frames, _still_tips)
    np.testing.assert_array_equal(loop.offset, before)
    assert not changed.any()


def test_in_the_lift_a_fingertip_dragged_across_the_normal_is_moved_back_and_along_it_is_left_alone() -> None:
    """From the lift's first tick a touching tip keeps its place relative to the palm across the
    sensed normal: dragged 2 mm down (z) its target moves up by TANGENT_GAIN of that a tick. Two
    opposing fingers squeezing 1 mm further each along their normals (the force loop's) are left
    alone: the grasp's mean drift is nil."""
    from handsim.grasp.closed_loop import TANGENT_GAIN

    rows, sensors = _rows(n=2, force=2.0), FakeSensors(2)
    loop = _loop(rows)
    t = np.array([[0.05, 0.0], [0.05, 0.01]])
    sensors.found[:] = True
    sensors.force[:] = 2.0  # at their plan: the force loop leaves them
    sensors.normals[1] = [-1.0, 0.0, 0.0]  # finger 1 opposes finger 0 across the object
    tips = np.array([[0.05, 0.0, 0.0], [0.07, 0.0, 0.0]])
    loop.update(1, _plan(LIFT, t), sensors, np.array([True]), _frames, lambda s, f: tips[f])
    assert not loop.offset.any(), "where the lift found them"
    tips = np.array([[0.051, 0.0, -0.002], [0.069, 0.0, -0.002]])  # both squeezed in 1 mm, both dragged 2 mm down
    loop.update(2, _plan(LIFT, t), sensors, np.array([True]), _frames, lambda s, f: tips[f])
    up = min(TANGENT_GAIN * 0.002, STEP_MAX)
    np.testing.assert_allclose(loop.offset, [[0.0, up], [0.0, up]], atol=1e-15)


def test_in_the_lift_opposing_fingers_carried_along_their_normals_bring_the_object_back() -> None:
    """Fingers whose forces no longer balance carry the object along their normals, each still at
    its force: the grasp's force-weighted mean drift (1 mm along +x for both here) comes back along
    each normal, TANGENT_GAIN of it a tick, the squeeze between them unchanged."""
    from handsim.grasp.closed_loop import TANGENT_GAIN

    rows, sensors = _rows(n=2, force=2.0), FakeSensors(2)
    loop = _loop(rows)
    t = np.array([[0.05, 0.0], [0.05, 0.01]])
    sensors.found[:] = True
    sensors.force[:] = 2.0
    sensors.normals[1] = [-1.0, 0.0, 0.0]
    tips = np.array([[0.05, 0.0, 0.0], [0.07, 0.0, 0.0]])
    loop.update(1, _plan(LIFT, t), sensors, np.array([True]), _frames, lambda s, f: tips[f])
    tips = tips + [0.001, 0.0, 0.0]  # the pair and the object between them carried 1 mm along +x
    loop.update(2, _plan(LIFT, t), sensors, np.array([True]), _frames, lambda s, f: tips[f])
    back = min(TANGENT_GAIN * 0.001, STEP_MAX)
    np.testing.assert_allclose(loop.offset, [[-back, 0.0], [-back, 0.0]], atol=1e-15)
    assert loop.offset[0, 0] - loop.offset[1, 0] == 0.0, "a translation: the squeeze is the force loop's"


def test_in_the_lift_the_targets_carry_the_felt_load_each_tip_pushing_up_by_its_share() -> None:
    """A load felt in the lift moves each target along its tip's compliance so that its servo
    adds a purely upward force, the shares summing to the load and raising every tip alike (by the
    sag the load would sink the object by: its weight on the tips' springs side by side); a soft,
    anisotropic thumb moves farthest and off the vertical. A palm carrying the object takes its load,
    and contacts below the equator lift the part of it their normals push up."""
    n = 3
    thumb = np.array([[300.0, 150.0], [150.0, 400.0]])  # soft and anisotropic [N/m]
    rows = dataclasses.replace(_rows(n=n), force=np.array([2.0, 1.0, 1.0]),
                               stiffness=np.array([thumb, 1000.0 * np.eye(2), 1000.0 * np.eye(2)]))
    tips = np.array([[-0.025, 0.0, 0.0], [0.025, 0.0, 0.004], [0.025, 0.0, -0.004]])  # a thumb against two fingers
    t = tips[:, [0, 2]]
    for palm_on in (False, True):
        loop = ClosedLoop(rows, [GraspObject(make_shape("sphere", (0.02,)), 0.1, 1.0)], np.array([False]),
                          np.array([palm_on]))
        sensors = FakeSensors(n)
        sensors.found[:] = True
        sensors.force[:] = rows.force  # at their plan: the force loop leaves them
        sensors.net = np.array([0.0, 0.0, 3.0])  # 3 N lifted
        loop.update(1, _plan(LIFT, t), sensors, np.array([True]), _frames, lambda s, f: tips[f])
        moved = loop.targets(t) - t - loop.offset  # what the load moved (beside the shape's and force's loops)
        if palm_on:
            assert not moved.any(), "the palm carries an enveloping grasp's load"
            continue
        added = (rows.stiffness @ moved[:, :, None])[:, :, 0]  # the servos' added forces, in the plane (x, z) [N]
        np.testing.assert_allclose(added[:, 0], 0.0, atol=1e-12)  # upward only
        np.testing.assert_allclose(added[:, 1].sum(), 3.0, rtol=1e-12)  # carrying the load
        vertical = [1.0 / np.linalg.inv(k)[1, 1] for k in rows.stiffness]  # each tip's vertical stiffness [N/m]
        np.testing.assert_allclose(added[:, 1] / vertical, 3.0 / sum(vertical), rtol=1e-12)  # every tip up by the sag
        assert abs(moved[0, 0]) > 0.0 and np.linalg.norm(moved[0]) > np.linalg.norm(moved[1]), "the thumb farthest"
    # pressing below the equator (outward normals tilted 30° down: the inward pushes lift by half
    # their force, 2 N of the 4 N planned), the grip's cage lifts that part of the load itself
    caged = dataclasses.replace(rows, normal=np.array([[-np.cos(np.pi / 6), 0.0, -0.5], [np.cos(np.pi / 6), 0.0, -0.5],
                                                       [np.cos(np.pi / 6), 0.0, -0.5]]))
    loop = ClosedLoop(caged, [GraspObject(make_shape("sphere", (0.02,)), 0.1, 1.0)], np.array([False]), np.array([False]))
    loop.update(1, _plan(LIFT, t), sensors, np.array([True]), _frames, lambda s, f: tips[f])
    added = (rows.stiffness @ (loop.targets(t) - t - loop.offset)[:, :, None])[:, :, 0]
    np.testing.assert_allclose(added[:, 1].sum(), 3.0 - 2.0, rtol=1e-12)


def test_an_enveloping_grasp_lets_a_tip_settle_towards_the_hand_and_brings_back_one_dragged_away() -> None:
    """With the palm carrying the object, a tip carried towards its knuckle (its plane's origin)
    is left where it went, and one the weight drags away from the hand is brought back by
    TANGENT_GAIN of its drift a tick; the grasp's mean drift along the normals is the palm's."""
    from handsim.grasp.closed_loop import TANGENT_GAIN

    rows, sensors = _rows(n=2, force=2.0), FakeSensors(2)
    loop = ClosedLoop(rows, [GraspObject(make_shape("sphere", (0.02,)), 0.1, 1.0)], np.array([False]), np.array([True]))
    t = np.array([[0.05, 0.01], [0.05, 0.01]])
    sensors.found[:] = True
    sensors.force[:] = 2.0
    tips = np.array([[0.05, 0.0, 0.01], [0.05, 0.0, 0.01]])
    loop.update(1, _plan(LIFT, t), sensors, np.array([True]), _frames, lambda s, f: tips[f])
    tips = np.array([[0.051, 0.0, 0.008], [0.051, 0.0, 0.012]])  # 0 towards its knuckle, 1 away; both 1 mm along x
    loop.update(2, _plan(LIFT, t), sensors, np.array([True]), _frames, lambda s, f: tips[f])
    np.testing.assert_allclose(loop.offset, [[0.0, 0.0], [0.0, -min(TANGENT_GAIN * 0.002, STEP_MAX)]], atol=1e-15)


def test_a_finger_that_reached_its_squeeze_target_untouched_waits_and_seeks_ahead_of_its_tip() -> None:
    rows, sensors = _rows(), FakeSensors(2)
    loop = _loop(rows)
    t = np.array([[0.05, 0.0], [0.05, 0.01]])
    sensors.found[1] = True
    loop.touched[1] = True
    tips = np.array([[0.05, 0.0, 0.0], [0.05, 0.0, 0.01]])
    changed, wait = loop.update(5, _plan(SQUEEZE, t, ends=True), sensors, np.array([True]), _frames, lambda s, f: tips[f])
    assert wait.tolist() == [0], "the schedule waits at the squeeze's end until every finger touches"
    np.testing.assert_allclose(loop.offset[0], [SEEK_LEAD if SEEK_LEAD <= STEP_MAX else STEP_MAX, 0.0], atol=1e-15)
    assert changed[0]


def test_at_the_squeezes_end_a_finger_that_lost_its_touch_seeks_again_and_in_the_lift_a_flicker_does_not() -> None:
    """The squeeze's end waits until every finger touches: one that touched and lost it (the object
    pushed off its pad) closes further as one that never touched does, its target SEEK_LEAD ahead
    of its tip (before, it waited out the wait and lifted without it: a pinched ball held by the
    thumb alone, lost). In the lift a finger that touched and does not feel the object this tick
    (a contact's flicker under the noise) keeps its target."""
    t = np.array([[0.05, 0.0], [0.05, 0.01]])
    tips = np.array([[0.05, 0.0, 0.0], [0.05, 0.0, 0.01]])
    lead = SEEK_LEAD if SEEK_LEAD <= STEP_MAX else STEP_MAX
    for phase, ends, seeks in ((SQUEEZE, True, True), (LIFT, False, False)):
        rows, sensors = _rows(), FakeSensors(2)
        loop = _loop(rows)
        sensors.found[1] = True
        loop.touched[:] = True  # both touched before; finger 0 feels nothing now
        loop.update(5, _plan(phase, t, ends=ends), sensors, np.array([True]), _frames, lambda s, f: tips[f])
        np.testing.assert_allclose(loop.offset[0], [lead if seeks else 0.0, 0.0], atol=1e-15, err_msg=str(phase))


def test_a_first_touch_off_the_perceived_pose_re_centres_the_palm_and_backs_the_finger_off() -> None:
    rows, sensors = _rows(n=1), FakeSensors(1)
    told = GraspObject(make_shape("sphere", (0.02,)), 0.1, 1.0, (0.0, 0.0))
    loop = _loop(rows, recentre=True, obj=told)
    t = np.array([[0.05, 0.0]])
    sensors.found[0] = True
    # the sphere is 5 mm further along +x than told: its -x side is touched at x = -0.015, pushing +x
    sensors.points[0] = [-0.015, 0.0, 0.02]
    sensors.normals[0] = [1.0, 0.0, 0.0]
    loop.touched[0] = True
    changed, _ = loop.update(10, _plan(CLOSE, t, before=np.array([[0.049, 0.0]])), sensors, np.array([True]), _frames,
                             lambda s, f: None)
    np.testing.assert_allclose(loop.shift_goal[0], [0.005, 0.0, 0.0], atol=5e-4)  # the planning mesh's facets
    assert loop.recentre_at[0] == 10 and changed[0]
    np.testing.assert_allclose(loop.stop[0], [0.049 - BACKOFF, 0.0], atol=1e-12)  # "backed off along its pressing direction"
    for k in range(11, 11 + RECENTRE_TICKS):
        loop.update(k, _plan(CLOSE, t), sensors, np.array([True]), _frames, _still_tips)
    np.testing.assert_allclose(loop.shift[0], loop.shift_goal[0], atol=1e-12)  # "min-jerk to the goal"
    assert loop.recentred(0) == pytest.approx([0.005, 0.0], abs=5e-4)


def test_a_re_centring_in_the_squeeze_backs_off_an_untouched_finger_the_palms_move_would_bring_near_the_object(
) -> None:
    """In the squeeze the fingers are at the object's surface: a finger not yet touching whose pad
    the palm's move would bring nearer the object sensed than RECENTRE_MIN (its tip then lies,
    relative to that object, where it lies now relative to the perceived one) backs off by what it
    lacks, with the touching one (BACKOFF); one clear of it all along the move, and any untouched
    finger in the close (still on its way), waits where it is."""
    told = GraspObject(make_shape("sphere", (0.02,)), 0.1, 1.0, (0.0, 0.0))
    c = told.centre
    t = np.array([[0.05, 0.0], [0.05, 0.01]])
    before = np.array([[0.049, 0.0], [0.049, 0.01]])
    for phase, far, backed in ((SQUEEZE, 0.008, True), (SQUEEZE, 0.02, False), (CLOSE, 0.008, False)):
        rows, sensors = _rows(), FakeSensors(2)
        loop = _loop(rows, recentre=True, obj=told)
        sensors.found[0] = True  # the sphere 5 mm further along +x than told: its -x side touched
        sensors.points[0], sensors.normals[0] = [c[0] - 0.015, 0.0, c[2]], [1.0, 0.0, 0.0]
        loop.touched[0] = True
        # the second on the same side, 'far' off the told surface: 5 mm farther from the sphere as it
        # is, and as far from it once the palm has moved as it is from the told one now
        tip = np.array([[c[0] - 0.015, 0.0, c[2]], [c[0] - 0.02 - far, 0.005, c[2]]])
        loop.update(10, _plan(phase, t, before=before), sensors, np.array([True]), _frames, lambda s, f, tip=tip: tip[f])
        assert loop.recentre_at[0] == 10, phase
        np.testing.assert_allclose(loop.stop[0], before[0] - [BACKOFF, 0.0], atol=1e-12)  # touching: backed off
        # what it lacks of RECENTRE_MIN at the move's end, its nearest (a sphere's planning mesh: 0.5 mm)
        lacks = RECENTRE_MIN - (np.linalg.norm(tip[1] - c) - 0.02 - rows.tip_radius[1])
        expected = before[1] - [min(BACKOFF, lacks), 0.0] if backed else before[1]
        np.testing.assert_allclose(loop.stop[1], expected, atol=5e-4 if backed else 1e-12, err_msg=f"{phase} {far}")
        if backed:
            assert 0.0 < before[1][0] - loop.stop[1][0] <= BACKOFF


def test_closed_loop_targets_stay_within_each_fingers_reach() -> None:
    rows = _rows()
    loop = _loop(rows)
    loop.stopped[:] = True
    loop.stop[:] = [[0.2, 0.0], [0.001, 0.0]]  # beyond reach, and inside the smallest reach
    r = np.linalg.norm(loop.targets(np.zeros((2, 2))), axis=1)
    np.testing.assert_allclose(r, [0.1, 0.02])


# -- health --------------------------------------------------------------------------------------
def test_health_names_a_reset_a_non_finite_state_and_a_deep_contact() -> None:
    h = Health(np.array([0.02, 0.02, 0.02, 0.02]), timestep=0.002, steps=5)
    h.start(np.zeros(4))
    h.stepped(slice(None), {})
    clock = np.array([0.01, 0.0, 0.01, 0.01])  # simulation 1 was reset by MuJoCo
    q = np.zeros((4, 2))
    q[2, 0] = np.nan
    depth = np.array([0.0, 0.0, 0.0, 0.03])
    bad = h.check(np.arange(4), slice(None), clock, q, q * 0, np.ones(4, dtype=bool), depth)
    assert bad == [1, 2, 3]
    assert "mjWARN_BADQACC" in h.failed[1] and "non-finite" in h.failed[2] and "penetrates 30.0 mm" in h.failed[3]
    assert all(r.startswith("physics diverged at t = 0.0000..0.0100 s") for r in h.failed.values())


def test_health_passes_a_sound_batch() -> None:
    h = Health(np.full(2, 0.02), timestep=0.002, steps=5)
    h.start(np.zeros(2))
    h.stepped(slice(None), {})
    assert h.check(np.arange(2), slice(None), np.full(2, 0.01), np.zeros((2, 3)), np.zeros((2, 3)),
                   np.ones(2, dtype=bool), np.full(2, 0.001)) == []


# -- the plan cache ------------------------------------------------------------------------------
def test_the_plan_cache_keeps_the_most_recently_used_plans_up_to_its_size() -> None:
    cache = PlanCache(size=2)
    made: list[str] = []

    def make(key: str) -> object:
        made.append(key)
        return object()

    a = cache.get("a", lambda: make("a"))
    cache.get("b", lambda: make("b"))
    assert cache.get("a", lambda: make("a")) is a, "a hit returns the same plan"
    cache.get("c", lambda: make("c"))  # drops b, the least recently used
    cache.get("b", lambda: make("b"))
    assert made == ["a", "b", "c", "b"] and len(cache) == 2 and cache.hits == 1
    with pytest.raises(ValueError):
        PlanCache(size=0)


# -- the grip and its load ----------------------------------------------------------------------
def _coupling(planned: list[float], friction: float = 1.0, margin: float = 2.0, scale_max: float = 3.0,
              alpha: float = 1.0) -> LoadCoupling:
    """One simulation's coupling over rows pressing with ``planned`` [N]."""
    return LoadCoupling(np.zeros(len(planned), dtype=int), np.array(planned), np.array([friction]), np.array([margin]),
                        np.array([scale_max]), np.array([alpha]), 0.05)


def test_the_grip_stands_while_the_felt_load_is_what_the_plan_was_sized_for_and_rises_with_a_heavier_one() -> None:
    """Rows planned at 1 + 1 N (μ 1) carry 2 N of load by friction; with a margin of 2 for pushes
    not yet felt and GRIP_SAFETY to spare, the plan expects to feel 2 / (2 × 1.5) = 0.67 N. Felt
    at that (or under it, or 4 % over: the force loop's dead band is 5 %), or pressing the object
    down, the grip stands; felt lifting twice it, the grip doubles: every row's force scaled
    alike, their balance kept."""
    c = _coupling([1.0, 1.0])
    expected = 2.0 / (2.0 * GRIP_SAFETY)
    sims = np.array([0])
    for load in (0.3, expected, 1.04 * expected):
        assert not len(c.feel(sims, np.array([[0.0, 0.0, load]])))
        assert c.scale[0] == 1.0
    # pressed down (into the table) or sideways: the table's load, not the grip's
    assert not len(c.feel(sims, np.array([[3.0, 1.0, -5.0]]))) and c.scale[0] == 1.0
    assert c.feel(sims, np.array([[0.3, 0.0, 2.0 * expected]])).tolist() == [0]
    assert c.scale[0] == pytest.approx(2.0, rel=1e-12)  # the upward part: what lifts it
    np.testing.assert_allclose(c.force(np.array([0, 1])), [2.0, 2.0], rtol=1e-12)


def test_the_grip_never_falls_stops_at_the_hands_strength_and_friction_carries_nothing_without_friction() -> None:
    c = _coupling([1.0, 1.0], scale_max=1.5)
    sims = np.array([0])
    c.feel(sims, np.array([[0.0, 0.0, 10.0]]))
    assert c.scale[0] == 1.5, "at most scale_max"
    c.feel(sims, np.array([[0.0, 0.0, 0.1]]))
    assert c.scale[0] == 1.5, "a lighter load later: the grip stays"
    c0 = _coupling([1.0, 1.0], friction=0.0)
    assert not len(c0.feel(sims, np.array([[0.0, 0.0, 10.0]]))) and c0.scale[0] == 1.0


def test_the_felt_load_is_filtered_through_the_grips_reflex_lag() -> None:
    """With a filter gain of 0.25 a tick, a load stepping from the plan's to twice it reaches
    the grip by 1 - 0.75^k of the step after k ticks (a one-tick blip of noise moves it a quarter),
    the grip within the 5 % dead band under what it asks for."""
    c = _coupling([1.0, 1.0], alpha=0.25)
    expected = 2.0 / (2.0 * GRIP_SAFETY)
    sims = np.array([0])
    c.feel(sims, np.array([[0.0, 0.0, expected]]))
    for k in range(1, 6):
        c.feel(sims, np.array([[0.0, 0.0, 2.0 * expected]]))
        assert c.load[0] == pytest.approx(expected * (2.0 - 0.75**k), rel=1e-12)
        need = 2.0 - 0.75**k  # the scale the filtered load asks for: the grip follows it within the dead band
        assert need / 1.05 <= c.scale[0] <= need


def test_in_the_hold_a_grip_the_load_raised_is_regulated_and_one_it_did_not_stands_still() -> None:
    rows, sensors = _rows(force=1.0), FakeSensors(2)
    t = np.array([[0.05, 0.0], [0.05, 0.01]])
    sensors.found[:] = True
    sensors.force[:] = 1.0  # at the plan
    still = _loop(rows, coupling=_coupling([1.0, 1.0]))
    sensors.net[:] = [0.0, 0.0, 0.5]  # under what the plan expects
    changed, _ = still.update(1, _plan(HOLD, t), sensors, np.array([True]), _frames, _still_tips)
    assert not changed.any() and not still.offset.any()
    raised = _loop(rows, coupling=_coupling([1.0, 1.0]))
    sensors.net[:] = [0.0, 0.0, 4.0 / (2.0 * GRIP_SAFETY)]  # twice it: the grip doubles, each finger 1 N short
    changed, _ = raised.update(1, _plan(HOLD, t), sensors, np.array([True]), _frames, _still_tips)
    assert changed[0] and raised.coupling is not None and raised.coupling.scale[0] == pytest.approx(2.0)
    step = min(FORCE_GAIN * 1.0, STEP_MAX)
    np.testing.assert_allclose(raised.offset, [[step, 0.0], [step, 0.0]], atol=1e-15)  # both press further in


def test_a_hand_whose_open_finger_lands_on_the_object_in_the_descent_rises_off_it() -> None:
    """In the descent (fingers open, no IK), a finger feeling the object with 3 N and another with
    1 N raise the palm by FORCE_GAIN times the harder's 3 N a tick (at most STEP_MAX); touching
    nothing, or touching in the close (where the fingers stop and the palm re-centres instead), the
    palm stays where the schedule puts it."""
    rows, sensors = _rows(), FakeSensors(2)
    t = np.array([[0.05, 0.0], [0.05, 0.01]])
    loop = _loop(rows, recentre=True)
    loop.update(1, _plan(DESCEND, t), sensors, np.array([True]), _frames, _still_tips)
    assert not loop.palm_offset.any(), "nothing felt: nothing moves"
    sensors.found[:] = True
    sensors.force[:] = [3.0, 1.0]
    loop.update(2, _plan(DESCEND, t), sensors, np.array([True]), _frames, _still_tips)
    step = min(FORCE_GAIN * 3.0, STEP_MAX)
    np.testing.assert_allclose(loop.palm_offset[0], [0.0, 0.0, step], atol=1e-15)
    loop.update(3, _plan(DESCEND, t), sensors, np.array([True]), _frames, _still_tips)
    np.testing.assert_allclose(loop.palm_offset[0], [0.0, 0.0, 2 * step], atol=1e-15)  # while it presses
    closing = _loop(rows, recentre=True)
    closing.update(1, _plan(CLOSE, t), sensors, np.array([True]), _frames, _still_tips)
    assert not closing.palm_offset.any(), "in the close a touching finger stops; the palm does not rise"



def test_a_landed_finger_halts_the_descent_and_the_re_centring_brings_the_hand_back_down_beside_the_object() -> None:
    """The schedule lowering the palm 1.3 mm a tick, a finger landing on the object with 3 N halts
    the descent: the palm rises by that tick's drop plus FORCE_GAIN × 3 N (a person stops coming
    down on what a finger lands on; rising slower than the descent, the baseball's thumb, told 8.8 mm
    off, pressed its top with 10 N through the descent and never came round it). The close's first
    touch, read there, re-centres the palm on the object sensed, and over the re-centring's
    RECENTRE_TICKS the halted height comes back down (min-jerk), the palm lowered beside the object
    where it was sensed."""
    rows, sensors = _rows(n=1), FakeSensors(1)
    told = GraspObject(make_shape("sphere", (0.02,)), 0.1, 1.0, (0.0, 0.0))
    loop = _loop(rows, recentre=True, obj=told)
    t = np.array([[0.05, 0.0]])
    drop = 0.0013
    sensors.found[0], sensors.force[0] = True, 3.0
    descent = TickPlan(np.array([DESCEND]), np.array([False]), t, t, palm_drop=np.array([drop]))
    loop.update(1, descent, sensors, np.array([True]), _frames, _still_tips)
    rise = drop + min(FORCE_GAIN * 3.0, STEP_MAX)
    np.testing.assert_allclose(loop.palm_offset[0], [0.0, 0.0, rise], atol=1e-15)
    loop.update(2, descent, sensors, np.array([True]), _frames, _still_tips)
    np.testing.assert_allclose(loop.palm_offset[0, 2], 2 * rise, atol=1e-15)
    sensors.force[0] = 0.0
    sensors.found[0] = False
    loop.update(3, descent, sensors, np.array([True]), _frames, _still_tips)  # lifted off: the descent goes on
    np.testing.assert_allclose(loop.palm_offset[0, 2], 2 * rise, atol=1e-15)
    # the close: the sphere 5 mm further along +x than told, its -x side felt at x = -0.015
    sensors.found[0], sensors.force[0] = True, 1.0
    sensors.points[0], sensors.normals[0] = [-0.015, 0.0, 0.02], [1.0, 0.0, 0.0]
    loop.touched[0] = True
    loop.update(10, _plan(CLOSE, t, before=t), sensors, np.array([True]), _frames, lambda s, f: None)
    assert loop.recentre_at[0] == 10
    heights = []
    for k in range(11, 11 + RECENTRE_TICKS):
        loop.update(k, _plan(CLOSE, t), sensors, np.array([True]), _frames, lambda s, f: None)
        heights.append(float(loop.landed_up[0]))
    assert all(a >= b for a, b in zip(heights, heights[1:])), heights  # coming down, never back up
    assert heights[-1] == 0.0 and 0.0 < heights[0] < 2 * rise, heights
    np.testing.assert_allclose(loop.palm_offset[0, :2], loop.shift_goal[0, :2], atol=1e-12)  # beside it as sensed


def test_a_halted_hand_comes_back_down_where_the_object_is_sensed_as_planned_and_one_that_does_not_re_centre_never_halts(
) -> None:
    """The halted height comes back down also where the close's first touch finds the object where
    the planner was told (no offset to correct across: the palm straight down, never left raised
    over its plan), and a hand that does not re-centre (nothing would bring it down) follows its
    planned descent."""
    rows, sensors = _rows(n=1), FakeSensors(1)
    loop = _loop(rows, recentre=True)
    t = np.array([[0.05, 0.0]])
    sensors.found[0], sensors.force[0] = True, 3.0
    descent = TickPlan(np.array([DESCEND]), np.array([False]), t, t, palm_drop=np.array([0.0013]))
    loop.update(1, descent, sensors, np.array([True]), _frames, _still_tips)
    raised = float(loop.landed_up[0])
    assert raised > 0.0
    sensors.points[0], sensors.normals[0] = [-0.02, 0.0, 0.02], [1.0, 0.0, 0.0]  # the told sphere's -x side
    loop.touched[0] = True
    loop.update(10, _plan(CLOSE, t, before=t), sensors, np.array([True]), _frames, lambda s, f: None)
    assert loop.recentre_at[0] == 10
    for k in range(11, 11 + RECENTRE_TICKS):
        loop.update(k, _plan(CLOSE, t), sensors, np.array([True]), _frames, lambda s, f: None)
    assert loop.landed_up[0] == 0.0
    np.testing.assert_allclose(loop.palm_offset[0], [0.0, 0.0, 0.0], atol=1e-15)  # straight back down, not across
    still = _loop(_rows(n=1), recentre=False)
    still.update(1, descent, sensors, np.array([True]), _frames, _still_tips)
    assert not still.palm_offset.any()

def test_a_palm_planned_clear_of_the_object_rises_off_it_before_the_lift_and_one_planned_on_it_stays() -> None:
    """A fingertip grasp's palm feeling the object with 2 N in the squeeze rises by FORCE_GAIN a
    newton a tick (at most STEP_MAX), as a finger rises off the table; in the lift it stays (the
    object hangs from the fingers and may lean on it). An enveloping grasp's palm, planned on the
    object, presses on it by design: it stays."""
    rows, sensors = _rows(), FakeSensors(2)
    t = np.array([[0.05, 0.0], [0.05, 0.01]])
    sensors.palm, sensors.palm_pressing = True, 2.0
    loop = _loop(rows)
    loop.update(1, _plan(SQUEEZE, t), sensors, np.array([True]), _frames, _still_tips)
    step = min(FORCE_GAIN * 2.0, STEP_MAX)
    np.testing.assert_allclose(loop.palm_offset[0], [0.0, 0.0, step], atol=1e-15)
    loop.update(2, _plan(LIFT, t), sensors, np.array([True]), _frames, _still_tips)
    np.testing.assert_allclose(loop.palm_offset[0], [0.0, 0.0, step], atol=1e-15)
    on = ClosedLoop(rows, [GraspObject(make_shape("sphere", (0.02,)), 0.1, 1.0)], np.array([False]), np.array([True]))
    on.update(1, _plan(SQUEEZE, t), sensors, np.array([True]), _frames, _still_tips)
    assert not on.palm_offset.any()


def test_a_failure_message_shows_its_value_beyond_the_bound() -> None:
    """A turn of 15.03° against 15° reads "15.03", not "15.0" (which would read as within it); a
    clear excess keeps one decimal."""
    assert beyond(15.03, 15.0) == "15.03"
    assert beyond(16.62, 15.0) == "16.6"
    assert beyond(20.0004, 20.0) == "20.0004"
    assert beyond(5.8, 5.0) == "5.8"
    assert float(beyond(15.000001, 15.0)) > 15.0



def test_a_tips_stiffness_along_the_surface_is_its_stiffness_with_the_normal_held() -> None:
    """``stiffness_along``: a tip whose compliance has its principal axes along the normal and the
    surface is as stiff along the surface as that axis's compliance says (1 / c); turned, with the
    axes coupled, it is the tangential entry of the stiffness K = C⁻¹ (the tip held along the
    normal by the object, free along the surface), never less than 1 / C_tt (the tip free along
    both); a finger straight along the surface (its compliance there nil) is infinitely stiff."""
    c = np.diag([2e-3, 5e-4])  # [m/N] soft along x, stiff along y
    assert stiffness_along(c, np.array([1.0, 0.0])) == pytest.approx(1 / 5e-4, rel=1e-12)
    assert stiffness_along(c, np.array([0.0, -3.0])) == pytest.approx(1 / 2e-3, rel=1e-12)  # any length, either side
    a = 0.4
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    turned = rot @ c @ rot.T
    n = np.array([1.0, 0.0])
    k = np.linalg.inv(turned)
    assert stiffness_along(turned, n) == pytest.approx(k[1, 1], rel=1e-12)
    assert stiffness_along(turned, n) > 1.0 / turned[1, 1]
    assert stiffness_along(np.diag([1e-3, 0.0]), n) == np.inf


# -- the twist a plan's contacts resist ------------------------------------------------------------
def _plan_of(contacts: list[tuple[list[float], list[float], float]]) -> GraspPlan:
    """A plan of pads at (point, outward normal, normal force)."""
    fingers = {}
    for k, (p, n, f) in enumerate(contacts):
        fingers[f"f{k}"] = FingerPlan(f"f{k}", np.array(p), np.array(n), np.zeros((2, 2)), np.zeros(2), np.zeros(3),
                                      "paper curve", f, np.zeros(2))
    return GraspPlan(np.zeros(3), 0.0, 0.1, fingers, np.zeros(len(contacts)))


def test_a_pinch_resists_a_twist_about_the_line_between_its_pads_by_their_torsion_alone() -> None:
    """Two pads pressing a 2 cm sphere along x with 2 N each: about x (their line) only their
    torsional friction (TORSION μ N each) resists, about y and z their friction at the 2 cm levers;
    the least is the torsion's. A third pad, light and off that line, adds its friction at its lever
    from the line: a tripod whose third finger presses lightly turns about the other two's line."""
    sphere = GraspObject(make_shape("sphere", (0.02,)), 0.1, 0.8)
    com = sphere.com
    pinch = _plan_of([([com[0] + 0.02, com[1], com[2]], [1.0, 0.0, 0.0], 2.0),
                      ([com[0] - 0.02, com[1], com[2]], [-1.0, 0.0, 0.0], 2.0)])
    np.testing.assert_allclose(twist_capacity(pinch, sphere), 0.8 * TORSION * 4.0, rtol=1e-12)
    third = [com[0], com[1] + 0.02, com[2]]
    tripod = _plan_of([*[(list(f.contact_world), list(f.normal_world), f.force) for f in pinch.fingers.values()],
                       (third, [0.0, 1.0, 0.0], 0.25)])
    about_line = 0.8 * (TORSION * 4.0 + 0.25 * 0.02)  # the light pad's lever from the line: 2 cm
    np.testing.assert_allclose(twist_capacity(tripod, sphere), about_line, rtol=1e-12)
    assert about_line < 0.8 * 4.25 * 0.02, "far less than every pad at its lever about the centre"


def test_a_pads_depth_counts_where_it_lasts_the_window_not_for_a_spike() -> None:
    """``sustained``: a one-tick spike (a fingertip striking) counts only as deep as the ticks around
    it; a plateau as long as the window counts in full; each simulation and pad on its own; a run
    shorter than the window counts its least."""
    depth = np.zeros((10, 2, 2))
    depth[:, 0, 0] = [0, 1, 1, 1, 9, 1, 1, 1, 0, 0]  # a spike of 9 on a plateau of 1
    depth[:, 0, 1] = [0, 0, 4, 4, 4, 0, 0, 0, 0, 0]  # 4 for three ticks
    depth[:, 1, 0] = [0, 0, 0, 0, 0, 0, 0, 6, 6, 6]  # 6 for the run's last three
    out = sustained(depth, 3)
    assert out.shape == (2, 2)
    assert out[0, 0] == 1 and out[0, 1] == 4 and out[1, 0] == 6 and out[1, 1] == 0
    assert sustained(depth, 1)[0, 0] == 9  # a window of one tick: every tick counts
    assert sustained(depth[:2], 5)[0, 0] == 0  # shorter than the window: its least
    assert sustained(depth[:0], 3).shape == (2, 2)



def test_an_object_drawn_into_a_palm_that_bears_on_it_is_seated_not_slipped() -> None:
    """``seating``: relative to the palm an object moves 8 mm towards it (against its facing
    direction) and 3 mm along it. With the palm bearing on it at the lift's end the 8 mm are the
    grasp seating it and only the 3 mm slip; without, all of it slips (8.5 mm) and none is seated;
    a motion away from the palm (out of the hand) slips in full either way."""
    faces = np.zeros((2, 3, 3))
    faces[..., 0] = 1.0  # the palm faces +x: the object lies at +x of it
    disp = np.zeros((2, 3, 3))
    disp[1, 0] = disp[1, 1] = [-0.008, 0.003, 0.0]  # towards the palm and across
    disp[1, 2] = [0.008, 0.003, 0.0]  # away from the palm and across
    slipped, seated = seating(disp, faces, np.array([True, False, True]))
    assert slipped[1] == pytest.approx([0.003, np.hypot(0.008, 0.003), np.hypot(0.008, 0.003)], abs=1e-15)
    assert seated[1] == pytest.approx([0.008, 0.0, 0.0], abs=1e-15)
    assert (slipped[0] == 0).all() and (seated[0] == 0).all()


def test_a_vector_turned_by_a_quaternion_is_turned_as_mujoco_turns_it() -> None:
    """``quat_rotate`` against ``mujoco.mju_rotVecQuat``, row by row, on random unit quaternions."""
    import mujoco

    from handsim.physics.quat import quat_rotate

    rng = np.random.default_rng(0)
    q = rng.normal(size=(8, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    v = rng.normal(size=(8, 3))
    ref = np.zeros((8, 3))
    for k in range(8):
        mujoco.mju_rotVecQuat(ref[k], v[k], q[k])
    assert np.abs(quat_rotate(q, v) - ref).max() < 1e-14



@pytest.mark.parametrize("angle", [0.01, 0.09, 0.5])
def test_a_blended_orientation_turns_its_fraction_of_the_way_the_shorter_way(angle: float) -> None:
    """``quat_nlerp`` from a random orientation to it turned by ``angle`` [rad] about a random axis:
    the ends exact, every blend a unit quaternion, turned a fraction f of the way within the
    normalised blend's error against the slerp: 2 atan(f sin(θ/2) / (1 - f + f cos(θ/2))) against
    f θ differs by at most θ³/249 (its maximum over f, computed), 0.003 % of a 5° (0.09 rad) turn;
    the far sign of the end quaternion gives the same blends."""
    from handsim.physics.quat import quat_angle, quat_multiply, quat_nlerp

    rng = np.random.default_rng(1)
    qa = rng.normal(size=(1, 4))
    qa /= np.linalg.norm(qa)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    turn = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])[None]
    qb = quat_multiply(qa, turn)
    np.testing.assert_allclose(quat_nlerp(qa, qb, 0.0), qa, atol=1e-15)
    np.testing.assert_allclose(quat_nlerp(qa, qb, 1.0), qb, atol=1e-15)
    bound = angle**3 / 240 + 1e-12  # the blend's error, and quat_angle's arccos near 1
    for f in np.linspace(0.05, 0.95, 19):
        q = quat_nlerp(qa, qb, f)
        assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
        assert quat_angle(qa, q)[0] == pytest.approx(f * angle, abs=bound)
        assert quat_angle(q, qb)[0] == pytest.approx((1 - f) * angle, abs=bound)
        np.testing.assert_allclose(quat_nlerp(qa, -qb, f), q, atol=1e-15)


def test_a_palm_target_moves_on_its_straight_line_and_a_row_that_does_not_turn_keeps_its_orientation() -> None:
    """``mocap_between``: the position a fraction f along the straight line, the ends exact; a row
    whose orientation does not change keeps it to the bit while another row turns (a sweep's
    simulation moved as its own run), and the turning row is blended."""
    from handsim.physics.batching import mocap_between
    from handsim.physics.quat import quat_nlerp

    p0, p1 = np.array([[0.0, 0.0, 0.1], [0.01, -0.02, 0.2]]), np.array([[0.001, 0.0, 0.1012], [0.01, -0.02, 0.2]])
    still = np.array([0.3, 0.1, -0.2, 0.9])
    still /= np.linalg.norm(still)
    q0 = np.array([still, [1.0, 0.0, 0.0, 0.0]])
    q1 = np.array([still, [np.cos(0.01), 0.0, 0.0, np.sin(0.01)]])
    for f in (0.2, 0.6, 1.0):
        p, q = mocap_between(p0, q0, p1, q1, f)
        np.testing.assert_allclose(p, p0 + f * (p1 - p0), rtol=0, atol=1e-18)
        assert (q[0] == still).all()
        np.testing.assert_array_equal(q[1], quat_nlerp(q0[1:], q1[1:], f)[0])
    p, q = mocap_between(p0, q0, p1, q1, 1.0)
    np.testing.assert_allclose(p, p1, rtol=0, atol=1e-18)
    np.testing.assert_allclose(q, q1, rtol=0, atol=1e-15)
    _, q = mocap_between(p0, q1[:1].repeat(2, 0), p1, q1[:1].repeat(2, 0), 0.5)  # nothing turns: the targets themselves
    assert (q == still).all()
