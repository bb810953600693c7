"""What the hand feels (handsim/grasp/touch.py) on hand-made sensor readings, and the closed loop
run on it: a contact is felt from its threshold, with the noise asked for, from the seed alone;
the table is told from the object by where the contact lies; a finger pressing the table is
lifted off it; the first touch is read for a reaction time; and, in a real grasp, nothing of the
controller reads the object's pose."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from handsim.grasp.closed_loop import FORCE_GAIN, ClosedLoop
from handsim.grasp.phases import CLOSE
from handsim.grasp.touch import Sensing, Touch, normals, sensing_key
from handsim.objects.body import GraspObject, make_shape
from handsim.physics.sensors import CONTACT_SLOTS, SLOT
from tests.conftest import MODELS, ROOT
from tests.test_grasp_parts import FakeSensors, _frames, _loop, _plan, _rows, _still_tips


def test_the_noise_is_standard_normal_and_a_function_of_the_seed_tick_and_index_alone() -> None:
    keys = np.array([sensing_key(s) for s in (0, 1, 7)], dtype=np.uint64)
    z = normals(keys, 5, 40_001)
    assert z.shape == (3, 40_001)
    # 120,003 draws: the mean's standard error is 0.0029, the std's 0.002: five of each
    assert abs(z.mean()) < 0.015 and abs(z.std() - 1.0) < 0.01
    assert abs(np.corrcoef(z[0, :-1], z[0, 1:])[0, 1]) < 0.02  # consecutive draws uncorrelated
    np.testing.assert_array_equal(normals(keys[1:2], 5, 40_001)[0], z[1])  # alone as in a batch
    np.testing.assert_array_equal(normals(keys, 5, 10), z[:, :10])  # the first draws do not depend on how many
    assert not np.allclose(normals(keys, 6, 10), z[:, :10])  # a new tick, new draws
    assert sensing_key(0) != sensing_key(1)


def _sensors(parts: int = 2) -> SimpleNamespace:
    """Contact sensors as ``Touch`` reads them: per part (a finger, then the palm) 8 slots of the
    object's contacts, then 8 of the table's, in one simulation's sensordata."""
    block = CONTACT_SLOTS * SLOT
    adr = np.arange(parts) * block
    table = parts * block + np.arange(parts) * block
    return SimpleNamespace(adr=adr, table_adr=table, sens=np.zeros((1, 2 * parts * block)))


def _slot(sens: SimpleNamespace, start: int, k: int, force: float, pos: list[float], normal: list[float],
          friction: tuple[float, float] = (0.0, 0.0), tangent: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
    a = start + k * SLOT
    sens.sens[0, a:a + SLOT] = [1.0, force, *friction, *pos, *normal, *tangent]


def _sensing(**noise: float) -> Sensing:
    one = lambda v: np.array([v])  # noqa: E731
    return Sensing(threshold=one(noise.get("threshold", 0.001)), force_noise=one(noise.get("force", 0.0)),
                   position_noise=one(noise.get("position", 0.0)), normal_noise=one(noise.get("normal", 0.0)),
                   keys=np.array([sensing_key(3)], dtype=np.uint64), table_top=one(0.0), table_band=one(0.002))


def test_a_touch_is_felt_from_its_threshold_and_the_table_from_where_it_lies_not_from_its_label() -> None:
    s = _sensors()
    _slot(s, s.adr[0], 0, 2.0, [0.03, 0.0, 0.02], [1.0, 0.0, 0.0])  # the object, pressed along +x
    _slot(s, s.adr[0], 1, 0.0005, [0.03, 0.0, 0.025], [0.0, 1.0, 0.0])  # under the 1 mN threshold: not felt
    _slot(s, s.table_adr[0], 0, 1.5, [0.05, 0.0, 0.0005], [0.0, 0.0, -1.0])  # the table, pressed down
    # a contact of the object's sensor lying on the table's top, pressing down: felt as the table
    # (the felt contacts carry no label); one of the table's sensor above the top: felt as the object
    _slot(s, s.adr[1], 0, 0.7, [0.0, 0.01, 0.001], [0.0, 0.0, -1.0])
    _slot(s, s.table_adr[1], 0, 0.4, [0.0, 0.01, 0.03], [0.0, 0.0, -1.0])
    t = Touch(s, _sensing())  # type: ignore[arg-type]
    t.feel(1)
    sims, parts = np.array([0, 0]), np.array([0, 1])
    np.testing.assert_allclose(t.normal_force(sims, parts), [2.0, 0.4])
    np.testing.assert_allclose(t.table_force(sims, parts), [1.5, 0.7])
    np.testing.assert_allclose(t.point(sims[:1], parts[:1]), [[0.03, 0.0, 0.02]])
    np.testing.assert_allclose(t.normal(sims[:1], parts[:1]), [[1.0, 0.0, 0.0]])
    assert t.touching(sims, parts).all() and t.palm_touching(np.array([0]))[0]
    s.sens[0, s.adr[0] + 1] = 0.0009  # the object's contact now under the threshold
    t.feel(2)
    assert not t.touching(sims[:1], parts[:1])[0] and t.normal_force(sims[:1], parts[:1])[0] == 0.0


def test_the_felt_net_force_is_the_contacts_force_vectors_summed_over_the_hand() -> None:
    """A contact's force comes in its own frame (along the normal, the tangent and their cross
    product): two fingers squeezing along ±x with 2 N, friction carrying 0.3 N up at each and
    0.1 N along n × t at one, put (0, -0.1, 0.6) N on the object; the squeeze cancels. The table
    is not the object's (not in the sum). ``ContactSensors`` sums the same vectors unfelt."""
    from handsim.physics.sensors import ContactSensors

    s = _sensors()
    _slot(s, s.adr[0], 0, 2.0, [0.02, 0.0, 0.02], [1.0, 0.0, 0.0], (0.3, 0.1), (0.0, 0.0, 1.0))  # n × t = -y
    _slot(s, s.adr[1], 0, 2.0, [-0.02, 0.0, 0.02], [-1.0, 0.0, 0.0], (0.3, 0.0), (0.0, 0.0, 1.0))
    _slot(s, s.table_adr[0], 0, 1.5, [0.05, 0.0, 0.0005], [0.0, 0.0, -1.0], (0.5, 0.5), (1.0, 0.0, 0.0))
    t = Touch(s, _sensing())  # type: ignore[arg-type]
    t.feel(1)
    np.testing.assert_allclose(t.net_force(np.array([0])), [[0.0, -0.1, 0.6]], atol=1e-15)
    np.testing.assert_allclose(ContactSensors.net_force(s, np.array([0])), [[0.0, -0.1, 0.6]], atol=1e-15)  # type: ignore[arg-type]
    noisy = Touch(s, _sensing(force=0.07))  # type: ignore[arg-type]
    noisy.feel(1)
    f = noisy.net_force(np.array([0]))[0]
    assert f[0] != 0.0 and abs(f[0]) < 0.5, "each contact's force felt with its own noise: the squeeze no longer cancels exactly"


def test_the_felt_force_point_and_direction_carry_the_noise_asked_for() -> None:
    s = _sensors(parts=1)
    _slot(s, s.adr[0], 0, 2.0, [0.03, 0.0, 0.02], [1.0, 0.0, 0.0])
    t = Touch(s, _sensing(force=0.07, position=0.001, normal=0.12))  # type: ignore[arg-type]
    force, point, normal = [], [], []
    for k in range(4000):
        t.feel(k)
        f_k, _, _, p_k, n_k = t.felt()
        force.append(f_k[0, 0])
        point.append(p_k[0, 0].copy())
        normal.append(n_k[0, 0].copy())
    f, p, n = np.array(force), np.array(point), np.array(normal)
    # 4,000 ticks: each standard deviation within 5% (its standard error is 1.1%), each mean within 5 of its errors
    assert np.std(f) / 2.0 == pytest.approx(0.07, rel=0.05) and abs(f.mean() - 2.0) < 5 * 0.14 / np.sqrt(4000)
    np.testing.assert_allclose(p.std(axis=0), 0.001, rtol=0.05)
    np.testing.assert_allclose(p.mean(axis=0), [0.03, 0.0, 0.02], atol=5 * 0.001 / np.sqrt(4000))
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    # across the normal each axis tilts by about σ (the small-angle tilt of a normalised n + σ·z)
    np.testing.assert_allclose(np.arctan2(n[:, 1:], n[:, :1]).std(axis=0), 0.12, rtol=0.05)


def _feel_dense(t: Touch, tick: int) -> tuple[np.ndarray, ...]:
    """What ``Touch.feel`` computes, written over every slot (the specification: feel computes only
    the slots holding a contact)."""
    raw = t.sensors.sens[:, t.columns]
    cfg, (p, s) = t.sensing, t._shape
    noise = normals(cfg.keys, tick, p * s * 7).reshape(-1, p, s, 7)
    sel = (lambda a: a[:, None, None])  # noqa: E731
    force = raw[..., 1] * np.maximum(0.0, 1.0 + sel(cfg.force_noise) * noise[..., 0])
    felt = (raw[..., 0] > 0) & (force >= sel(cfg.threshold))
    point = raw[..., 4:7] + sel(cfg.position_noise)[..., None] * noise[..., 1:4]
    normal = raw[..., 7:10] + sel(cfg.normal_noise)[..., None] * noise[..., 4:7]
    normal /= np.maximum(np.linalg.norm(normal, axis=-1, keepdims=True), 1e-12)
    table = felt & (np.abs(point[..., 2] - sel(cfg.table_top)) <= sel(cfg.table_band)) & (normal[..., 2] <= -np.cos(np.pi / 4))
    obj = felt & ~table
    f_obj = np.where(obj, force, 0.0)
    best = np.argmax(f_obj, axis=2)[..., None, None]
    return (f_obj.sum(axis=2), obj.any(axis=2), np.where(table, force, 0.0).sum(axis=2),
            np.take_along_axis(point, best, axis=2)[:, :, 0], np.take_along_axis(normal, best, axis=2)[:, :, 0])


def test_feeling_only_the_slots_that_hold_a_contact_is_feeling_them_all() -> None:
    """On random readings of three simulations (contacts in some slots, on and off the table's
    plane, forces at and under the threshold), every felt quantity equals the computation over
    every slot, to the last bit but the sums' order (1e-15)."""
    rng = np.random.default_rng(4)
    parts, block = 3, CONTACT_SLOTS * SLOT
    sens = SimpleNamespace(adr=np.arange(parts) * block, table_adr=parts * block + np.arange(parts) * block,
                           sens=np.zeros((3, 2 * parts * block)))
    one = lambda v: np.full(3, v)  # noqa: E731
    t = Touch(sens, Sensing(threshold=one(0.01), force_noise=one(0.07), position_noise=one(0.001),  # type: ignore[arg-type]
                            normal_noise=one(0.12), keys=np.array([sensing_key(k) for k in (0, 5, 9)], dtype=np.uint64),
                            table_top=one(0.0), table_band=one(0.005)))
    for tick in range(30):
        sens.sens[:] = 0.0
        for i, a in enumerate(np.concatenate([sens.adr, sens.table_adr])):
            for k in range(CONTACT_SLOTS):
                if rng.random() < 0.3:
                    on_table = i >= parts and rng.random() < 0.7
                    pos = [rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), 0.001 if on_table else rng.uniform(0.0, 0.05)]
                    nrm = [0.0, 0.0, -1.0] if on_table else list(rng.normal(size=3))
                    force = rng.choice([0.005, 0.02, 1.5])
                    sens.sens[:, a + k * SLOT: a + (k + 1) * SLOT] = [1.0, force, 0, 0, *pos, *nrm, 0, 0, 0]
        t.feel(tick)
        force, found, table, point, normal = _feel_dense(t, tick)
        f_s, found_s, table_s, point_s, normal_s = t.felt()
        np.testing.assert_allclose(f_s, force, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(found_s, found)
        np.testing.assert_allclose(table_s, table, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(point_s[found], point[found])
        np.testing.assert_array_equal(normal_s[found], normal[found])
    assert found.any() and (table > 0).any() and not found.all()  # each kind met


def test_a_finger_pressing_the_table_is_lifted_off_it_in_proportion() -> None:
    rows, sensors = _rows(), FakeSensors(2)
    loop = _loop(rows)
    t = np.array([[0.05, 0.0], [0.05, 0.01]])
    sensors.table[0] = 1.0  # finger 0 presses the table with 1 N; finger 1 does not touch it
    changed, _ = loop.update(1, _plan(CLOSE, t), sensors, np.array([True]), _frames, _still_tips)
    # the plane's (x, y) is the world's (x, z): up is the plane's +y
    np.testing.assert_allclose(loop.offset, [[0.0, FORCE_GAIN * 1.0], [0.0, 0.0]], atol=1e-15)
    assert changed[0]


def test_the_first_touch_is_read_for_the_reaction_time_and_its_mean_re_centres_the_palm() -> None:
    rows, sensors = _rows(n=1), FakeSensors(1)
    told = GraspObject(make_shape("sphere", (0.02,)), 0.1, 1.0, (0.0, 0.0))
    loop = ClosedLoop(rows, [told], np.array([True]), np.array([False]), reaction=np.array([4]))
    t = np.array([[0.05, 0.0]])
    sensors.found[0] = True
    # the sphere 5 mm further along +x than told: its -x side at x = -0.015; each read off by ±2 mm in z
    for k, dz in zip(range(10, 14), [0.002, -0.002, 0.002, -0.002]):
        sensors.points[0] = [-0.015, 0.0, 0.02 + dz]
        sensors.normals[0] = [1.0, 0.0, 0.0]
        loop.update(k, _plan(CLOSE, t), sensors, np.array([True]), _frames, _still_tips)
        assert loop.recentre_at[0] == (13 if k == 13 else -1)  # read for four ticks, then the palm moves
    np.testing.assert_allclose(loop.shift_goal[0], [0.005, 0.0, 0.0], atol=5e-4)


def test_the_controller_never_reads_the_objects_pose(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The same grasp twice in one batch, told the object 8 mm off so that it re-centres; for the
    second simulation the object's pose (qpos, qvel, xpos, xquat, xmat) is NaN whenever any part
    of the controller runs (what the hand feels, the closed loop, the targets, the IK and the
    commands), and restored for the physics and the verdict. Were any of them read, NaN would
    reach its commands: the two runs end bit-identical."""
    from handsim.config.scenario import load_scenario
    from handsim.grasp.controller import GraspBatch
    from handsim.grasp.variant import GraspVariant

    text = (ROOT / "scenarios" / "box_grasp.toml").read_text().replace('model = "../models', f'model = "{MODELS}')
    path = tmp_path / "told_off.toml"
    path.write_text(text + "\n[perception]\nposition_error = [0.008, 0.0]\n\n[evaluation]\nperturbation = false\n")
    a, b = GraspVariant(load_scenario(path)), GraspVariant(load_scenario(path))
    batch = GraspBatch([a, b])
    m = a.sim.model
    body = a.object_body
    q, dof = int(m.jnt_qposadr[m.body_jntadr[body]]), int(m.jnt_dofadr[m.body_jntadr[body]])
    reads = {"n": 0}

    def blind(fn):  # type: ignore[no-untyped-def]
        def wrapped(*args, **kw):  # type: ignore[no-untyped-def]
            live = batch.state  # its pose arrays are MuJoCo's, read-only: the controller is shown copies
            copies = {name: getattr(live, name).copy() for name in ("qpos", "qvel", "xpos", "xquat", "xmat")}
            copies["qpos"][1, q:q + 7] = copies["qvel"][1, dof:dof + 6] = np.nan
            for name in ("xpos", "xquat", "xmat"):
                copies[name][1, body] = np.nan
            batch.state = dataclasses.replace(live, **copies)
            reads["n"] += 1
            try:
                return fn(*args, **kw)
            finally:
                batch.state = live
        return wrapped

    monkeypatch.setattr(Touch, "feel", blind(Touch.feel))
    monkeypatch.setattr(ClosedLoop, "update", blind(ClosedLoop.update))
    monkeypatch.setattr(GraspBatch, "_command", blind(GraspBatch._command))
    out = batch.run()
    assert reads["n"] > 500  # every tick, every part
    assert out[0].metrics.recentred_m is not None  # the touch moved the palm
    assert json.dumps(out[0].metrics.to_dict(), sort_keys=True) == json.dumps(out[1].metrics.to_dict(), sort_keys=True)
    assert out[0].ok == out[1].ok and out[0].reasons == out[1].reasons


@pytest.mark.parametrize(("line", "message"), [
    ("force_noise = -0.1", "[sensing] force_noise must be in [0, 1]"),
    ("normal_noise = 2.0", "[sensing] normal_noise must be in [0, 1]"),
    ("threshold = \"light\"", "[sensing] threshold must be a number"),
    ("position_noise = nan", "[sensing] position_noise must be a finite number"),
    ("latency = 0.07", "unknown key [sensing] 'latency' (allowed: threshold, force_noise"),
])
def test_a_bad_sensing_key_exits_2_with_one_line_and_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                                    line: str, message: str) -> None:
    from handsim.cli import main

    text = (ROOT / "scenarios" / "pinch_sphere.toml").read_text().replace('model = "../models', f'model = "{MODELS}')
    path = tmp_path / "bad.toml"
    path.write_text(text + f"\n[sensing]\n{line}\n")
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not out.exists()
