"""Objects nobody here tuned for: everyday things the library does not hold, built at run time
into a temporary directory (never shipped as scenarios, so that no rule is fitted to them), each
run in a minimal scenario (the mesh, its mass and friction; every other key defaulted, the
perturbation test included): ``python -m tools.unseen [OUT]`` prints their table in Markdown
(docs/objects.md holds the last one); ``python -m tools.unseen --conditions [OUT]`` runs each
under issue 21's unseen conditions at once, the draws scenarios/sweeps/objects_unseen.toml gives
the library (read from it), and prints how many each holds.

The first set was written down, with its sizes, masses and frictions, before any of them was run;
the first run found one rule missing (the dome, whose grip pressed it out of the hand, is refused
now, naming why) and nothing was changed for the others. The second (``SECOND``) and the third
(``THIRD``) were written down the same way on 2026-12-24, the fourth (``FOURTH``), the fifth (``FIFTH``), the
sixth (``SIXTH``) and the seventh (``SEVENTH``) on 2026-12-25:
what they found is in docs/objects.md.
Each set prints its own table; ``--set N`` runs the N-th alone.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import trimesh

from handsim.errors import ScenarioError
from tools.objects import LibraryObject, revolve
from tools.options import checked, output_dir

if TYPE_CHECKING:
    from handsim.sweep.spec import Sweep

ROOT = Path(__file__).resolve().parents[1]


def pear() -> trimesh.Trimesh:
    """A pear standing: 6.2 cm across, 9 cm tall, narrowing to its neck."""
    return _necked(0.045, 0.033, 0.45, 0.03, 0.06, 48)


def _necked(half_height: float, radius: float, narrowing: float, from_z: float, over: float,
            samples: int) -> trimesh.Trimesh:
    """A fruit standing: a body of revolution ``2 half_height`` tall and ``2 radius`` across (a
    sine profile), narrowed by ``narrowing`` of its radius over ``over`` [m] from ``from_z`` up."""
    t = np.linspace(0, np.pi, samples)
    z = half_height * (1 - np.cos(t))
    r = radius * np.sin(t) * (1 - narrowing * np.clip((z - from_z) / over, 0, 1))
    return revolve([(0.0, 0.0)] + [(float(a), float(b)) for a, b in zip(r[1:-1], z[1:-1])] + [(0.0, float(z[-1]))])


def lemon() -> trimesh.Trimesh:
    """A lemon lying: an ellipsoid 7.6 × 5.6 × 5.6 cm."""
    return _ellipsoid(0.038, 0.028, 0.028)


def soap() -> trimesh.Trimesh:
    """A bar of soap lying flat: 9 × 6 × 2.8 cm, its edges bevelled."""
    pts = [trimesh.creation.box(extents=e).vertices for e in ([0.09, 0.054, 0.022], [0.084, 0.06, 0.022],
                                                              [0.084, 0.054, 0.028])]
    return trimesh.convex.convex_hull(np.concatenate(pts)).apply_translation([0, 0, 0.014])


def cube() -> trimesh.Trimesh:
    """A puzzle cube: 5.7 cm, sharp-edged."""
    return trimesh.creation.box(extents=[0.057] * 3).apply_translation([0, 0, 0.0285])


def yogurt() -> trimesh.Trimesh:
    """A yogurt pot standing, lidded: 5.2 cm across at its base, 7.4 cm at its rim, 9 cm tall."""
    return revolve([(0, 0), (0.026, 0), (0.035, 0.085), (0.037, 0.087), (0.037, 0.09), (0, 0.09)])


def golf_ball() -> trimesh.Trimesh:
    """A golf ball: 4.27 cm across (the rules' least)."""
    return trimesh.creation.icosphere(subdivisions=4, radius=0.0214).apply_translation([0, 0, 0.0214])


def pill_bottle() -> trimesh.Trimesh:
    """A pill bottle standing: 4 cm across, its cap 4.2 cm, 7.5 cm tall."""
    return revolve([(0, 0), (0.018, 0), (0.02, 0.002), (0.02, 0.06), (0.021, 0.062), (0.021, 0.075), (0, 0.075)])


def duck() -> trimesh.Trimesh:
    """A bath duck: an ellipsoid body 7 × 5.4 × 4.8 cm and a 3.2 cm head (it rests in its stable pose)."""
    body = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    body.apply_scale([0.035, 0.027, 0.024])
    body.apply_translation([0, 0, 0.024])
    head = trimesh.creation.icosphere(subdivisions=3, radius=0.016).apply_translation([0.022, 0, 0.052])
    return body.union(head)


def donut() -> trimesh.Trimesh:
    """A doughnut lying: 9 cm across, 3 cm thick, its hole 3 cm."""
    m = trimesh.creation.torus(major_radius=0.03, minor_radius=0.015, major_sections=48, minor_sections=20)
    return m.apply_translation([0, 0, 0.015])


def salt_shaker() -> trimesh.Trimesh:
    """A salt shaker standing: a hexagonal prism 4.4 cm across its corners, 9 cm tall."""
    return trimesh.creation.cylinder(radius=0.022, height=0.09, sections=6).apply_translation([0, 0, 0.045])


def dome() -> trimesh.Trimesh:
    """A low dome (a computer mouse's back, no sides): 11 × 6.2 × 3.5 cm, its slope 30° or more
    wherever a pad can reach it clear of the table."""
    m = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    m.apply_scale([0.055, 0.031, 0.07])
    v = m.vertices.copy()
    v[:, 2] = np.maximum(v[:, 2] - 0.035, 0.0)
    return trimesh.convex.convex_hull(v)


def orange() -> trimesh.Trimesh:
    """An orange: 7.6 cm across."""
    return trimesh.creation.icosphere(subdivisions=4, radius=0.038).apply_translation([0, 0, 0.038])


def tumbler() -> trimesh.Trimesh:
    """A thick plastic tumbler standing, open: 6 cm across at its base, 8 cm at its rim, 9.5 cm tall."""
    return revolve([(0, 0), (0.03, 0), (0.04, 0.095), (0.037, 0.095), (0.0275, 0.006), (0, 0.006)])


def jam_jar() -> trimesh.Trimesh:
    """A jam jar standing: 8 cm across, 11 cm tall, its lid 7.2 cm."""
    return revolve([(0, 0), (0.038, 0), (0.04, 0.003), (0.04, 0.09), (0.036, 0.095), (0.036, 0.11), (0, 0.11)])


def _rounded_box(extents: tuple[float, float, float], radius: float) -> trimesh.Trimesh:
    """A box of ``extents`` [m] whose edges and corners are rounded to ``radius``, standing on the table."""
    inner = np.asarray(extents) / 2 - radius
    ball = trimesh.creation.icosphere(subdivisions=2, radius=radius).vertices
    corners = [ball + inner * (2 * np.array(idx) - 1) for idx in np.ndindex(2, 2, 2)]
    return trimesh.convex.convex_hull(np.concatenate(corners)).apply_translation([0, 0, extents[2] / 2])


def _lying_rod(radius: float, length: float, sections: int) -> trimesh.Trimesh:
    """A rod of ``sections`` sides lying along x on the table."""
    return _lying(trimesh.creation.cylinder(radius=radius, height=length, sections=sections))


def _standing_can(radius: float, height: float) -> trimesh.Trimesh:
    return trimesh.creation.cylinder(radius=radius, height=height, sections=64).apply_translation([0, 0, height / 2])


def _ball(radius: float) -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=4, radius=radius).apply_translation([0, 0, radius])


def wine_glass() -> trimesh.Trimesh:
    """A wine glass: a 7 cm foot, an 8 mm stem 8 cm tall, a bowl 7.6 cm across, 18.5 cm in all."""
    t = np.linspace(0, 1, 12)
    outside = [(0.004 + 0.034 * np.sin(np.pi / 2 * s), 0.085 + 0.05 * s) for s in t]
    inside = [(0.002 + 0.032 * np.sin(np.pi / 2 * s), 0.09 + 0.045 * s) for s in t[::-1]]
    return revolve([(0, 0), (0.035, 0), (0.035, 0.003), (0.005, 0.006), (0.004, 0.08), *outside, (0.036, 0.16),
                    (0.033, 0.185), (0.031, 0.185), (0.034, 0.16), (0.036, 0.135), *inside, (0, 0.09)])


def _noisy_ball(radius: float, noise: float, seed: int) -> trimesh.Trimesh:
    """A ball whose surface is displaced radially by smooth noise of ±``noise`` [m]: a scan's bumps."""
    m, bumps = _bumps(seed)
    m.vertices *= (radius + noise * bumps)[:, None]
    return m.apply_translation([0, 0, -m.bounds[0][2]])


def _bumps(seed: int) -> tuple[trimesh.Trimesh, np.ndarray]:
    """A unit sphere of 20,480 faces and a smooth noise field on its vertices, within ±1."""
    m = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    k = np.random.default_rng(seed).normal(size=(6, 3))
    return m, np.sin(m.vertices @ k.T * 3.0).sum(axis=1) / 6.0


def _ellipsoid(a: float, b: float, c: float) -> trimesh.Trimesh:
    """An ellipsoid of semi-axes ``a``, ``b``, ``c`` [m] on the table."""
    m = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    m.apply_scale([a, b, c])
    return m.apply_translation([0, 0, c])


def cup_noodle() -> trimesh.Trimesh:
    """A cup of instant noodles standing, lidded: 6.5 cm across at its base, 9.5 cm at its rim, 10.5 cm tall."""
    return revolve([(0, 0), (0.0325, 0), (0.0475, 0.103), (0.048, 0.105), (0, 0.105)])


def vitamin_tub() -> trimesh.Trimesh:
    """A capsule-shaped tub standing: 4.4 cm across, 10 cm tall, rounded at both ends."""
    m = trimesh.creation.capsule(height=0.056, radius=0.022, count=[32, 32])
    return m.apply_translation([0, 0, -m.bounds[0][2]])


def lightbulb() -> trimesh.Trimesh:
    """A light bulb lying on its side: a 6 cm globe on a 2.7 cm neck and cap, 10.5 cm long."""
    t = np.linspace(0.15, np.pi, 24)  # up the globe from its neck (first written top down, which passed through itself)
    globe = [(float(0.03 * np.sin(a)), float(0.075 - 0.03 * np.cos(a))) for a in t]
    profile = [(0, 0), (0.0105, 0), (0.0135, 0.004), (0.0135, 0.03), (0.016, 0.045)]
    profile += [(r, z) for r, z in globe if z > 0.05] + [(0, 0.105)]
    return _lying(revolve(profile))


def bear_toy() -> trimesh.Trimesh:
    """A rubber bear: a 6 × 5 × 4.5 cm body, a 4 cm head and four stubby limbs (it rests in its stable pose)."""
    parts = [_ellipsoid(0.03, 0.025, 0.0225),
             trimesh.creation.icosphere(subdivisions=3, radius=0.02).apply_translation([0, 0, 0.06])]
    for x, y, z in [(0.018, 0.02, 0.008), (-0.018, 0.02, 0.008), (0.02, 0.022, 0.035), (-0.02, 0.022, 0.035)]:
        parts.append(trimesh.creation.icosphere(subdivisions=2, radius=0.011).apply_translation([x, y, z]))
    m = parts[0]
    for q in parts[1:]:
        m = m.union(q)
    return m.apply_translation([0, 0, -m.bounds[0][2]])


def spray_bottle() -> trimesh.Trimesh:
    """A spray bottle standing: a 5.6 cm body 14 cm tall, a neck, and a trigger head 5 cm long
    reaching 2 cm past the body's side, 21 cm in all."""
    body = trimesh.creation.cylinder(radius=0.028, height=0.14, sections=48).apply_translation([0, 0, 0.07])
    neck = trimesh.creation.cylinder(radius=0.013, height=0.03, sections=32).apply_translation([0, 0, 0.155])
    head = trimesh.creation.box(extents=[0.05, 0.025, 0.04]).apply_translation([0.02, 0, 0.19])
    return body.union(neck).union(head)


def coffee_cup_scan() -> trimesh.Trimesh:
    """A paper coffee cup as a scan gives it: one open surface, no wall thickness, no lid: 5.5 cm
    across at its base, 8 cm at its rim, 11 cm tall."""
    n, m = 48, 12
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rings = [np.c_[(0.0275 + 0.0125 * z / 0.11) * np.cos(a), (0.0275 + 0.0125 * z / 0.11) * np.sin(a), np.full(n, z)]
             for z in np.linspace(0, 0.11, m)]
    verts = np.vstack([np.zeros(3), *rings])
    faces = [[0, 1 + (i + 1) % n, 1 + i] for i in range(n)]
    for r in range(m - 1):
        for i in range(n):
            a0, a1 = 1 + r * n + i, 1 + r * n + (i + 1) % n
            faces += [[a0, a1, a1 + n], [a0, a1 + n, a0 + n]]
    return trimesh.Trimesh(verts, faces, process=True)


def _noisy_ellipsoid(a: float, b: float, c: float, noise: float, seed: int) -> trimesh.Trimesh:
    """An ellipsoid of semi-axes ``a``, ``b``, ``c`` [m] whose surface is displaced by smooth noise of
    about ±``noise`` [m] along its radius: a tuber's lumps."""
    m, bumps = _bumps(seed)
    m.vertices *= (1 + noise / c * bumps)[:, None]
    m.apply_scale([a, b, c])
    return m.apply_translation([0, 0, -m.bounds[0][2]])


def avocado() -> trimesh.Trimesh:
    """An avocado: 10 cm long, 7 cm across its base, narrowing to 4.4 cm at its neck (it rests in its stable pose)."""
    return _necked(0.05, 0.035, 0.38, 0.045, 0.055, 40)


def chess_king() -> trimesh.Trimesh:
    """A wooden chess king standing: a 4 cm base, a waist of 1.6 cm, a 2.8 cm collar, 9.5 cm tall."""
    return revolve([(0, 0), (0.02, 0), (0.02, 0.006), (0.016, 0.012), (0.009, 0.03), (0.008, 0.055),
                    (0.014, 0.062), (0.014, 0.066), (0.009, 0.07), (0.012, 0.085), (0.006, 0.088),
                    (0.006, 0.095), (0, 0.095)])


def spice_jar() -> trimesh.Trimesh:
    """A hexagonal spice jar standing: 5 cm across its corners, 10 cm tall."""
    return trimesh.creation.cylinder(radius=0.025, height=0.10, sections=6).apply_translation([0, 0, 0.05])


def tape_roll() -> trimesh.Trimesh:
    """A roll of masking tape lying flat: 7.6 cm across, its core 5 cm, 2.5 cm wide."""
    return trimesh.creation.annulus(r_min=0.025, r_max=0.038, height=0.025, sections=64).apply_translation(
        [0, 0, 0.0125])


def ramekin() -> trimesh.Trimesh:
    """A ramekin standing, open: 9 cm across, 5 cm tall, its wall 5 mm and its floor 6 mm."""
    return revolve([(0, 0), (0.043, 0), (0.045, 0.003), (0.045, 0.05), (0.04, 0.05), (0.04, 0.006), (0, 0.006)])


def toy_car() -> trimesh.Trimesh:
    """A toy car: a body 10 × 4.4 × 2.6 cm on four wheels 2.4 cm across, its roof 3.5 cm up."""
    body = trimesh.creation.box(extents=[0.10, 0.044, 0.02]).apply_translation([0, 0, 0.016])
    cabin = trimesh.creation.box(extents=[0.05, 0.04, 0.01]).apply_translation([-0.005, 0, 0.031])
    parts = [body, cabin]
    for x in (-0.032, 0.032):
        for y in (-0.02, 0.02):
            w = trimesh.creation.cylinder(radius=0.012, height=0.008, sections=32)
            w.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
            parts.append(w.apply_translation([x, y, 0.012]))
    m = parts[0]
    for q in parts[1:]:
        m = m.union(q)
    return m.apply_translation([0, 0, -m.bounds[0][2]])


def toblerone() -> trimesh.Trimesh:
    """A bar of chocolate in a triangular box lying on a face: 20 cm long, its sides 3.6 cm."""
    s = 0.036
    tri = np.array([[-s / 2, 0.0], [s / 2, 0.0], [0.0, s * np.sqrt(3) / 2]])
    verts = np.array([[x, y, z] for x in (-0.1, 0.1) for y, z in tri])
    return trimesh.convex.convex_hull(verts)


def computer_mouse() -> trimesh.Trimesh:
    """A computer mouse: the top half of an ellipsoid 11 × 6.2 cm, 3.8 cm high."""
    v = trimesh.creation.icosphere(subdivisions=4, radius=1.0).vertices
    v = v[v[:, 2] >= 0] * [0.055, 0.031, 0.038]
    a = np.linspace(0, 2 * np.pi, 96, endpoint=False)
    rim = np.c_[0.055 * np.cos(a), 0.031 * np.sin(a), np.zeros_like(a)]
    return trimesh.convex.convex_hull(np.vstack([v, rim]))


def water_bottle() -> trimesh.Trimesh:
    """A 1 l bottle of water standing: 8 cm across, 24 cm tall, its shoulder from 18 cm to a 2.8 cm neck."""
    return revolve([(0, 0), (0.038, 0), (0.04, 0.003), (0.04, 0.18), (0.03, 0.2), (0.014, 0.215),
                    (0.014, 0.24), (0, 0.24)])


def _lying(m: trimesh.Trimesh, axis: tuple[float, float, float] = (0.0, 1.0, 0.0)) -> trimesh.Trimesh:
    """``m`` turned a quarter about ``axis`` and put on the table."""
    m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, axis))
    return m.apply_translation([0, 0, -m.bounds[0][2]])


def dumbbell() -> trimesh.Trimesh:
    """A 0.5 kg dumbbell lying: two 5.5 cm heads on a 2.6 cm bar, 15 cm long."""
    bar = trimesh.creation.cylinder(radius=0.013, height=0.15, sections=48)
    heads = [trimesh.creation.cylinder(radius=0.0275, height=0.035, sections=48).apply_translation([0, 0, z])
             for z in (-0.0575, 0.0575)]
    return _lying(bar.union(heads[0]).union(heads[1]))


def flashlight() -> trimesh.Trimesh:
    """A flashlight lying: a 2.6 cm body 11 cm long and a 4 cm head 3.5 cm long."""
    return _lying(revolve([(0, 0), (0.013, 0), (0.013, 0.11), (0.02, 0.125), (0.02, 0.145), (0, 0.145)]))


def glue_stick() -> trimesh.Trimesh:
    """A glue stick standing: 2.5 cm across, 10 cm tall, its cap 2.7 cm."""
    return revolve([(0, 0), (0.0125, 0), (0.0125, 0.07), (0.0135, 0.071), (0.0135, 0.1), (0, 0.1)])


def padlock() -> trimesh.Trimesh:
    """A padlock lying on its face: a 5 × 4 × 2 cm body and a shackle loop 3 cm wide (its hole 2 cm)."""
    body = trimesh.creation.box(extents=[0.05, 0.04, 0.02]).apply_translation([0, 0, 0.01])
    loop = trimesh.creation.torus(major_radius=0.0125, minor_radius=0.0035, major_sections=48, minor_sections=16)
    loop.apply_translation([0.033, 0, 0.01])
    return body.union(loop)


def toy_cone() -> trimesh.Trimesh:
    """A toy traffic cone standing: a 7 cm square base 6 mm thick under a cone 5.6 cm across and 10 cm tall."""
    base = trimesh.creation.box(extents=[0.07, 0.07, 0.006]).apply_translation([0, 0, 0.003])
    cone = revolve([(0, 0), (0.028, 0), (0.005, 0.094), (0, 0.094)]).apply_translation([0, 0, 0.006])
    return base.union(cone)


def hex_nut() -> trimesh.Trimesh:
    """A large hexagonal nut lying flat: 4.6 cm across its corners, 2 cm thick, its hole 2 cm."""
    outer = trimesh.creation.cylinder(radius=0.023, height=0.02, sections=6)
    hole = trimesh.creation.cylinder(radius=0.01, height=0.03, sections=48)
    return outer.difference(hole).apply_translation([0, 0, 0.01])


def door_wedge() -> trimesh.Trimesh:
    """A rubber door wedge lying on its long face: 13 cm long, 4 cm wide, 3 cm high at its back, one face upright."""
    tri = np.array([[0.0, 0.0], [0.13, 0.0], [0.0, 0.03]])  # (x, z)
    verts = np.array([[x, y, z] for y in (-0.02, 0.02) for x, z in tri])
    return trimesh.convex.convex_hull(verts).apply_translation([-0.04, 0, 0])


def tetrahedron() -> trimesh.Trimesh:
    """A wooden tetrahedron on a face: 6 cm edges."""
    a = 0.06
    verts = np.array([[0, 0, 0], [a, 0, 0], [a / 2, a * np.sqrt(3) / 2, 0],
                      [a / 2, a * np.sqrt(3) / 6, a * np.sqrt(2 / 3)]])
    return trimesh.convex.convex_hull(verts).apply_translation([-a / 2, -a * np.sqrt(3) / 6, 0])


def mug_lying() -> trimesh.Trimesh:
    """The library's kind of mug knocked over: on its side, 8.2 cm across, 9.5 cm long, its handle up."""
    from tools.objects import mug

    m = mug()
    m.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [0, 1, 0]))  # its rim towards -x, the handle up
    return m.apply_translation([0, 0, -m.bounds[0][2]])


def pencil_case() -> trimesh.Trimesh:
    """A square pencil case lying: 20 × 5 × 5 cm, its edges rounded 5 mm."""
    return _rounded_box((0.20, 0.05, 0.05), 0.005)


def baby_bottle() -> trimesh.Trimesh:
    """A baby bottle standing: 6.4 cm across, a 5.5 cm collar and a teat, 17 cm tall."""
    return revolve([(0, 0), (0.03, 0), (0.032, 0.004), (0.032, 0.12), (0.0275, 0.125), (0.0275, 0.14),
                    (0.012, 0.15), (0.008, 0.165), (0.004, 0.17), (0, 0.17)])


def pump_bottle() -> trimesh.Trimesh:
    """A soap pump bottle standing: a 7 × 4.5 cm body with rounded edges, 14 cm tall, a pump head 4 cm
    long reaching 2 cm past its side, 19 cm in all."""
    body = _rounded_box((0.07, 0.045, 0.14), 0.012)
    stem = trimesh.creation.cylinder(radius=0.008, height=0.035, sections=32).apply_translation([0, 0, 0.155])
    head = trimesh.creation.box(extents=[0.045, 0.018, 0.015]).apply_translation([0.015, 0, 0.18])
    return body.union(stem).union(head)


def beer_bottle() -> trimesh.Trimesh:
    """A 330 ml beer bottle standing: 6 cm across, its shoulder from 13 cm to a 2.6 cm neck, 23 cm tall."""
    return revolve([(0, 0), (0.029, 0), (0.03, 0.004), (0.03, 0.13), (0.024, 0.155), (0.013, 0.18),
                    (0.013, 0.225), (0.0145, 0.23), (0, 0.23)])


def spray_can() -> trimesh.Trimesh:
    """An aerosol can standing: 5.3 cm across, 15.5 cm to its domed top, a 4 cm cap, 19 cm in all."""
    return revolve([(0, 0), (0.026, 0), (0.0265, 0.003), (0.0265, 0.155), (0.022, 0.162), (0.02, 0.163),
                    (0.02, 0.19), (0, 0.19)])


def pepper_grinder() -> trimesh.Trimesh:
    """A wooden pepper grinder standing: 5 cm across at its foot, 4 cm under its top, 15 cm tall, a knob."""
    return revolve([(0, 0), (0.025, 0), (0.025, 0.01), (0.02, 0.13), (0.022, 0.135), (0.022, 0.142),
                    (0.008, 0.145), (0.008, 0.155), (0, 0.155)])


def cupcake() -> trimesh.Trimesh:
    """A cupcake: a paper case 5 cm across at its foot and 6.5 cm at its rim, 4 cm tall, under a 3 cm dome."""
    t = np.linspace(0, np.pi / 2, 10)[1:]
    dome = [(float(0.034 * np.cos(a)), float(0.04 + 0.03 * np.sin(a))) for a in t[:-1]]
    return revolve([(0, 0), (0.025, 0), (0.0325, 0.04), (0.034, 0.04), *dome, (0, 0.07)])


def espresso_cup() -> trimesh.Trimesh:
    """An espresso cup standing: 6 cm across, 5.5 cm tall, its walls 4 mm, a handle loop 2.6 cm high."""
    cup = revolve([(0, 0), (0.026, 0), (0.03, 0.01), (0.03, 0.055), (0.026, 0.055), (0.026, 0.014), (0, 0.01)])
    handle = trimesh.creation.torus(major_radius=0.011, minor_radius=0.003, major_sections=48, minor_sections=16)
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    return cup.union(handle.apply_translation([0.038, 0, 0.032]))


def flower_pot() -> trimesh.Trimesh:
    """An empty terracotta pot: 6 cm across at its foot, 8 cm at its rim, 7 cm tall, its walls 6 mm."""
    return revolve([(0, 0), (0.03, 0), (0.04, 0.07), (0.034, 0.07), (0.025, 0.008), (0, 0.008)])


def toothpaste_tube() -> trimesh.Trimesh:
    """A toothpaste tube lying: 3.6 cm round at its cap, flattening to a 5 × 0.6 cm crimp, 18 cm long."""
    rings = []
    for s in np.linspace(0, 1, 13):
        a, b = 0.018 + s * (0.025 - 0.018), 0.018 + s * (0.003 - 0.018)  # half width, half height
        t = np.linspace(0, 2 * np.pi, 48, endpoint=False)
        rings.append(np.c_[np.full_like(t, 0.18 * s), a * np.cos(t), b * np.sin(t)])
    m = trimesh.convex.convex_hull(np.concatenate(rings))
    return m.apply_translation([-0.09, 0, -m.bounds[0][2]])



def coffee_mug() -> trimesh.Trimesh:
    """A coffee mug standing: 8.2 cm across, 9.5 cm tall, its walls 5 mm, a handle loop 6 cm high."""
    cup = revolve([(0, 0), (0.038, 0), (0.041, 0.008), (0.041, 0.095), (0.036, 0.095), (0.036, 0.012), (0, 0.008)])
    handle = trimesh.creation.torus(major_radius=0.024, minor_radius=0.006, major_sections=48, minor_sections=16)
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    handle.apply_scale([0.8, 1.0, 1.25])  # taller than it stands out
    return cup.union(handle.apply_translation([0.047, 0, 0.05]))


def wine_bottle() -> trimesh.Trimesh:
    """A 750 ml wine bottle standing: 7.5 cm across, its shoulder from 19 to 23 cm, a 3 cm neck, 30 cm tall."""
    return revolve([(0, 0), (0.036, 0), (0.0375, 0.005), (0.0375, 0.19), (0.03, 0.215), (0.016, 0.235),
                    (0.015, 0.295), (0.0165, 0.3), (0, 0.3)])


def ketchup_bottle() -> trimesh.Trimesh:
    """A squeeze bottle of ketchup standing on its cap: 5.5 cm across at the cap widening to 6.5 cm, 19 cm tall."""
    return revolve([(0, 0), (0.022, 0), (0.022, 0.025), (0.028, 0.04), (0.0325, 0.12), (0.03, 0.175),
                    (0.02, 0.19), (0, 0.19)])


def hammer() -> trimesh.Trimesh:
    """A claw hammer lying: a 2.8 cm handle 30 cm long and a steel head 11 × 2.6 × 3 cm across its end."""
    handle = _lying_rod(0.014, 0.30, 32).apply_translation([0.0, 0.0, 0.001])
    head = trimesh.creation.box(extents=[0.026, 0.11, 0.03]).apply_translation([0.15 + 0.013, 0.0, 0.015])
    return handle.union(head)


def onion() -> trimesh.Trimesh:
    """An onion: 8 cm across, flattened to 7 cm tall, drawn up to a point at its top."""
    m = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    v = np.array(m.vertices, dtype=float)
    up = np.clip(v[:, 2], 0.0, 1.0)
    v *= np.array([0.04, 0.04, 0.035])
    v[:, 0:2] *= (1 - 0.35 * up ** 3)[:, None]  # narrowing towards its top
    v[:, 2] += 0.01 * up ** 6  # its point
    m = trimesh.Trimesh(v, m.faces)
    return m.apply_translation([0, 0, -m.bounds[0][2]])


def thermos() -> trimesh.Trimesh:
    """A thermos flask standing: 7 cm across, 25 cm tall, its cup-lid 7.4 cm across on top."""
    return revolve([(0, 0), (0.034, 0), (0.035, 0.005), (0.035, 0.2), (0.037, 0.202), (0.037, 0.25), (0, 0.25)])


def carrot() -> trimesh.Trimesh:
    """A carrot lying: 3 cm across at its crown tapering to a 5 mm tip over 18 cm."""
    m = revolve([(0, 0), (0.0025, 0.0), (0.015, 0.17), (0.014, 0.18), (0, 0.18)])
    return _lying(m)


def nail_polish() -> trimesh.Trimesh:
    """A bottle of nail polish: a 3.6 × 3.6 × 3 cm glass block under a 1.4 cm cap 3 cm tall."""
    block = _rounded_box((0.036, 0.036, 0.03), 0.004)
    cap = trimesh.creation.cylinder(radius=0.007, height=0.03, sections=32).apply_translation([0, 0, 0.044])
    return block.union(cap)

#: written down before any was run
OBJECTS = [
    LibraryObject("pear", pear, 0.18, 0.7), LibraryObject("lemon", lemon, 0.10, 0.7),
    LibraryObject("soap", soap, 0.12, 0.4), LibraryObject("cube", cube, 0.10, 0.6),
    LibraryObject("yogurt", yogurt, 0.15, 0.5), LibraryObject("golf_ball", golf_ball, 0.046, 0.6),
    LibraryObject("pill_bottle", pill_bottle, 0.05, 0.5), LibraryObject("duck", duck, 0.06, 0.8, rest="stable"),
    LibraryObject("donut", donut, 0.07, 0.9), LibraryObject("salt_shaker", salt_shaker, 0.10, 0.5),
    LibraryObject("dome", dome, 0.10, 0.6), LibraryObject("orange", orange, 0.20, 0.8),
    LibraryObject("tumbler", tumbler, 0.15, 0.6), LibraryObject("jam_jar", jam_jar, 0.45, 0.5),
]

#: the second set, written down 2026-12-24 before any was run: stand-ins of the YCB object set's
#: food and sports items at its listed sizes and masses (Calli et al., "The YCB object and model set",
#: ICAR 2015; boxes with rounded edges and cylinders, not the scans), things that lie flat, and a
#: stemmed glass. No constant was set for them; three general rules their failures led to (no
#: finger's plane across a part narrower than its pad; a finger touched on a link nearer the palm
#: closes on to its pad; a grip that resists the twists about the line through two of its contacts,
#: as a tripod with a light third finger turns) were each checked on everything else, and a rule tried for the flat ones,
#: pads planned nearer the table, held none of them under the unseen conditions: docs/objects.md.
SECOND = [
    LibraryObject("tuna_can", lambda: _standing_can(0.0425, 0.033), 0.171, 0.5),
    LibraryObject("tomato_soup_can", lambda: _standing_can(0.0335, 0.101), 0.349, 0.5),
    LibraryObject("mustard_bottle", lambda: _rounded_box((0.095, 0.058, 0.19), 0.015), 0.603, 0.6),
    LibraryObject("sugar_box", lambda: _rounded_box((0.038, 0.089, 0.175), 0.002), 0.514, 0.7),
    LibraryObject("potted_meat_can", lambda: _rounded_box((0.10, 0.05, 0.083), 0.008), 0.37, 0.5),
    LibraryObject("pudding_box", lambda: _rounded_box((0.11, 0.089, 0.035), 0.002), 0.187, 0.7),
    LibraryObject("gelatin_box", lambda: _rounded_box((0.085, 0.073, 0.028), 0.002), 0.097, 0.7),
    LibraryObject("foam_brick", lambda: _rounded_box((0.075, 0.05, 0.05), 0.003), 0.028, 1.0),
    LibraryObject("baseball", lambda: _ball(0.0365), 0.145, 0.8),
    LibraryObject("racquetball", lambda: _ball(0.0275), 0.04, 0.9),
    LibraryObject("phone", lambda: _rounded_box((0.147, 0.071, 0.008), 0.002), 0.17, 0.6),
    LibraryObject("tv_remote", lambda: _rounded_box((0.18, 0.05, 0.02), 0.002), 0.15, 0.7),
    LibraryObject("glasses_case", lambda: _rounded_box((0.16, 0.06, 0.035), 0.003), 0.08, 0.7),
    LibraryObject("chocolate_bar", lambda: _rounded_box((0.16, 0.08, 0.012), 0.001), 0.10, 0.6),
    LibraryObject("eraser", lambda: _rounded_box((0.05, 0.02, 0.012), 0.001), 0.02, 1.0),
    LibraryObject("domino", lambda: _rounded_box((0.05, 0.025, 0.01), 0.001), 0.015, 0.6),
    LibraryObject("pen", lambda: _lying_rod(0.005, 0.14, 48), 0.01, 0.6),
    LibraryObject("pencil", lambda: _lying_rod(0.0037, 0.175, 6), 0.006, 0.6),
    LibraryObject("wine_glass", wine_glass, 0.18, 0.6),
]


#: the third set, written down 2026-12-24 (the eighteenth session) before any was run: shapes the
#: first two lack (a scan's bumps, an ellipsoid, a cone wider at its top, a capsule, a globe on a
#: neck, a toy of blobs, a bottle with an overhanging head, a scan with no wall and no lid, a
#: candle, a puck, a rounded bottle, a stapler) at everyday sizes, masses and frictions.
THIRD = [
    LibraryObject("peach", lambda: _noisy_ball(0.035, 0.0015, 3), 0.15, 0.7),
    LibraryObject("kiwi", lambda: _ellipsoid(0.033, 0.026, 0.025), 0.08, 0.6),
    LibraryObject("cup_noodle", cup_noodle, 0.07, 0.5),
    LibraryObject("candle", lambda: _standing_can(0.025, 0.10), 0.15, 0.5),
    LibraryObject("hockey_puck", lambda: _standing_can(0.038, 0.0254), 0.165, 0.8),
    LibraryObject("shampoo_bottle", lambda: _rounded_box((0.07, 0.04, 0.18), 0.015), 0.35, 0.5),
    LibraryObject("vitamin_tub", vitamin_tub, 0.12, 0.5),
    LibraryObject("lightbulb", lightbulb, 0.03, 0.4),
    LibraryObject("bear_toy", bear_toy, 0.06, 0.9, rest="stable"),
    LibraryObject("spray_bottle", spray_bottle, 0.30, 0.5),
    LibraryObject("coffee_cup_scan", coffee_cup_scan, 0.015, 0.6),
    LibraryObject("stapler", lambda: _rounded_box((0.15, 0.04, 0.055), 0.008), 0.25, 0.5),
]


#: the fourth set, written down 2026-12-25 (the twenty-fourth session) before any was run: a lump,
#: an egg-like fruit, a turned piece with a narrow waist, a prism of six and of three faces, a can
#: lying, a ring wider than the hand's pad is deep, an open dish, a toy on wheels, a half ellipsoid,
#: a 1 kg bottle (issue 21: "a human hand holds a 1 kg bottle"), at everyday sizes, masses and frictions.
FOURTH = [
    LibraryObject("lime", lambda: _ball(0.026), 0.065, 0.7),
    LibraryObject("potato", lambda: _noisy_ellipsoid(0.045, 0.03, 0.026, 0.002, 7), 0.20, 0.6, rest="stable"),
    LibraryObject("avocado", avocado, 0.20, 0.6, rest="stable"),
    LibraryObject("chess_king", chess_king, 0.04, 0.6),
    LibraryObject("spice_jar", spice_jar, 0.12, 0.5),
    LibraryObject("soda_can_lying", lambda: _lying_rod(0.033, 0.122, 64), 0.35, 0.5),
    LibraryObject("tape_roll", tape_roll, 0.09, 0.7),
    LibraryObject("ramekin", ramekin, 0.20, 0.5),
    LibraryObject("toy_car", toy_car, 0.08, 0.6),
    LibraryObject("toblerone", toblerone, 0.10, 0.5),
    LibraryObject("computer_mouse", computer_mouse, 0.09, 0.5),
    LibraryObject("water_bottle", water_bottle, 1.05, 0.6),
]


#: the fifth set, written down 2026-12-25 (the twenty-fourth session) before any was run: a bar
#: between two heads, a body with a wider head lying, a thin stick standing, a body with a loop, a
#: cone on a square base, a nut with its hole, a wedge with one upright face, a tetrahedron, a mug
#: knocked over, a long square case lying, a bottle with a teat, a pump bottle whose head overhangs.
FIFTH = [
    LibraryObject("dumbbell", dumbbell, 0.5, 0.7),
    LibraryObject("flashlight", flashlight, 0.12, 0.5),
    LibraryObject("glue_stick", glue_stick, 0.04, 0.5),
    LibraryObject("padlock", padlock, 0.2, 0.4),
    LibraryObject("toy_cone", toy_cone, 0.06, 0.7),
    LibraryObject("hex_nut", hex_nut, 0.2, 0.4),
    LibraryObject("door_wedge", door_wedge, 0.08, 0.9),
    LibraryObject("tetrahedron", tetrahedron, 0.05, 0.6),
    LibraryObject("mug_lying", mug_lying, 0.32, 0.6),
    LibraryObject("pencil_case", pencil_case, 0.15, 0.6),
    LibraryObject("baby_bottle", baby_bottle, 0.25, 0.5),
    LibraryObject("pump_bottle", pump_bottle, 0.35, 0.5),
]


#: the sixth set, written down 2026-12-25 (the twenty-fifth session) before any was run, after that
#: session's rules (a taper's lean, the palm's bearing, the fingers' overlap): a bottle with a long
#: neck, a smooth heavy ball of low friction, a can with a cap, a tapered grinder with a knob, a
#: cupcake wider at its rim under a dome, a small cup with a handle, a rounded block, a flat block
#: lying, a lumpy pepper, an open pot wider at its rim, a tube flattening to a crimp, a thin stick.
SIXTH = [
    LibraryObject("beer_bottle", beer_bottle, 0.55, 0.5),
    LibraryObject("billiard_ball", lambda: _ball(0.0286), 0.17, 0.3),
    LibraryObject("spray_can", spray_can, 0.30, 0.4),
    LibraryObject("pepper_grinder", pepper_grinder, 0.15, 0.6),
    LibraryObject("cupcake", cupcake, 0.06, 0.6),
    LibraryObject("espresso_cup", espresso_cup, 0.10, 0.5),
    LibraryObject("tape_measure", lambda: _rounded_box((0.07, 0.07, 0.035), 0.008), 0.20, 0.6),
    LibraryObject("power_bank", lambda: _rounded_box((0.09, 0.06, 0.022), 0.005), 0.20, 0.5),
    LibraryObject("bell_pepper", lambda: _noisy_ball(0.04, 0.004, 11), 0.15, 0.6, rest="stable"),
    LibraryObject("flower_pot", flower_pot, 0.30, 0.7),
    LibraryObject("toothpaste_tube", toothpaste_tube, 0.12, 0.5),
    LibraryObject("lipstick", lambda: _standing_can(0.01, 0.075), 0.03, 0.4),
]

SEVENTH = [
    LibraryObject("coffee_mug", coffee_mug, 0.35, 0.6),
    LibraryObject("wine_bottle", wine_bottle, 1.25, 0.5),
    LibraryObject("juice_box", lambda: _rounded_box((0.063, 0.04, 0.105), 0.002), 0.22, 0.6),
    LibraryObject("ketchup_bottle", ketchup_bottle, 0.45, 0.5),
    LibraryObject("hammer", hammer, 0.55, 0.6, rest="stable"),
    LibraryObject("sponge", lambda: _rounded_box((0.09, 0.06, 0.03), 0.003), 0.015, 1.0),
    LibraryObject("deck_of_cards", lambda: _rounded_box((0.089, 0.064, 0.018), 0.001), 0.10, 0.5),
    LibraryObject("onion", onion, 0.20, 0.6),
    LibraryObject("thermos", thermos, 0.60, 0.5),
    LibraryObject("rubiks_cube", lambda: _rounded_box((0.057, 0.057, 0.057), 0.003), 0.10, 0.5),
    LibraryObject("carrot", carrot, 0.07, 0.7, rest="stable"),
    LibraryObject("nail_polish", nail_polish, 0.05, 0.4),
]
SETS = [("The first set (fourteen everyday things)", OBJECTS),
        ("The second set (YCB-sized stand-ins, flat things, a stemmed glass)", SECOND),
        ("The third set (a scan's bumps, cones, capsules, blobs, overhangs, an open scan)", THIRD),
        ("The fourth set (a lump, a waist, prisms, a can lying, a tape roll, a dish, a toy car, a 1 kg bottle)",
         FOURTH),
        ("The fifth set (a dumbbell, a flashlight, a padlock, a cone, a nut, a wedge, a mug knocked over, ...)", FIFTH),
        ("The sixth set (a beer bottle, a billiard ball, a spray can, a grinder, a cupcake, an espresso cup, ...)", SIXTH),
        ("The seventh set (a coffee mug, a wine bottle, a juice box, a hammer, a sponge, a deck of cards, ...)", SEVENTH)]


def reason(exc: ScenarioError) -> str:
    """A refusal's reason without the scenario's path: the planner's after "grasp it:", a check's
    after "[object]"."""
    text = str(exc)
    if " grasp it: " in text:
        return text.split(" grasp it: ")[-1].split(" (approached")[0]
    return text.split("[object] ", 1)[-1]


#: the library's sweep under issue 21's unseen conditions: its [vary] and [draw] are the conditions,
#: draw d of each unseen object the values the library's draw d meets
CONDITIONS = ROOT / "scenarios" / "sweeps" / "objects_unseen.toml"


def under_conditions(out: Path, sets: list[tuple[str, list[LibraryObject]]] | None = None) -> int:
    """Each object under the conditions of ``CONDITIONS`` (the planner told the pose with noise,
    μ, size and mass drawn, the shakes skipped), as many draws as it has: a table of how many each
    holds, and the first reason of each failure, one table a set."""
    from handsim.sweep.spec import load_sweep

    sweep = load_sweep(CONDITIONS)
    for title, objects in SETS if sets is None else sets:
        print(f"\n{title}:\n")
        print("| object | ok of draws | failures (draw: first reason) |")
        print("|---|---|---|")
        total = held = 0
        for obj in objects:
            ok, why = _draws(obj, sweep, out)
            total, held = total + sweep.draw_count, held + ok
            print(f"| {obj.name} | {ok} of {sweep.draw_count} | {'; '.join(why)} |", flush=True)
        print(f"\n{held} of {total} ok")
    return 0


def _draws(obj: LibraryObject, sweep: Sweep, out: Path) -> tuple[int, list[str]]:
    """``obj`` under each of ``sweep``'s draws: how many it holds, and the first reason of each failure."""
    from handsim.config.scenario import scenario_from_tables
    from handsim.runner import run_scenario

    obj.build().export(out / f"{obj.name}.stl")
    ok, why = 0, []
    for d in range(sweep.draw_count):
        edits = {key: values[0] for key, values in sweep.vary.items()}
        edits["object.mass"] = obj.mass  # each its own, as a case of the sweep
        for key, value in sweep.drawn(d).items():
            draw = sweep.draws[key]
            edits[key] = draw.scaled(value, edits.get(key, draw.base)) if draw.how == "factor" else value
        tables: dict = {"scenario": {"kind": "grasp", "model": str(ROOT / "models" / "hand" / "scene_grasp.xml")},
                        "object": {"shape": "mesh", "mesh": f"{obj.name}.stl", "friction": obj.friction,
                                   **({"rest": obj.rest} if obj.rest != "file" else {})}}  # else the default, as a user's
        for key, value in edits.items():
            table, _, name = key.partition(".")
            tables.setdefault(table, {})[name] = value
        try:
            scenario = scenario_from_tables(out / f"{obj.name}-{d}.toml", tables)
            s = run_scenario(scenario, out / f"{obj.name}-{d}", show_progress=False, force=True).summary
        except ScenarioError as exc:
            why.append(f"{d}: refused, {reason(exc)}")
            continue
        if s["ok"]:
            ok += 1
        else:
            why.append(f"{d}: {s['reasons'][0].split(' (')[0]}")
    return ok, why


def main(argv: list[str]) -> int:
    """``[--conditions] [--set N] [OUT]``: every set, or the N-th (1 to 7), once each or under the conditions."""
    argv = list(argv)
    code = checked(argv, __doc__, "tools.unseen", "python -m tools.unseen [--conditions] [--set N] [OUT]",
                   ("--conditions", "--set"))
    if code is not None:
        return code
    conditions = "--conditions" in argv
    if conditions:
        argv.remove("--conditions")
    sets = SETS
    if "--set" in argv:
        k = argv.index("--set")
        try:
            n = int(argv[k + 1])
            if not 1 <= n <= len(SETS):
                raise ValueError
        except (IndexError, ValueError):
            print(f"tools.unseen: --set takes 1 to {len(SETS)}", file=sys.stderr)
            return 2
        sets = [SETS[n - 1]]
        del argv[k:k + 2]
    out = output_dir(argv, "unseen-")
    if conditions:
        return under_conditions(out, sets)
    for title, objects in sets:
        print(f"\n{title}:\n")
        table(objects, out)
    return 0


def table(objects: list[LibraryObject], out: Path) -> None:
    """Each of ``objects`` run once in a minimal scenario: their table in Markdown."""
    from handsim.runner import run_scenario

    head = ("object", "extents [cm]", "mass [g]", "μ", "approach", "grasp", "fingers", "lift slip [mm]", "lift turn [°]",
            "verdict")
    rows = []
    for obj in objects:
        mesh = obj.build()
        mesh.export(out / f"{obj.name}.stl")
        rest = f'rest = "{obj.rest}"\n' if obj.rest != "file" else ""
        path = out / f"{obj.name}.toml"
        path.write_text(f'[scenario]\nkind = "grasp"\nmodel = "{ROOT / "models" / "hand" / "scene_grasp.xml"}"\n\n'
                        f'[object]\nshape = "mesh"\nmesh = "{obj.name}.stl"\nmass = {obj.mass}\nfriction = {obj.friction}\n'
                        f"{rest}")
        ext = " × ".join(f"{100 * e:.1f}" for e in sorted(mesh.extents, reverse=True))
        try:
            s = run_scenario(path, out / obj.name, show_progress=False, force=True).summary
        except ScenarioError as exc:  # refused before the run, with its reason
            why = reason(exc)
            rows.append((obj.name, ext, f"{1e3 * obj.mass:.0f}", f"{obj.friction:g}", "—", "—", "—", "—", "—",
                         f"refused: {why}"))
            print(f"{obj.name}: refused", file=sys.stderr, flush=True)
            continue
        g, m = s.get("grasp", {}), s.get("metrics") or {}
        turn = m.get("rotation_during_lift_rad")
        rows.append((obj.name, ext, f"{1e3 * obj.mass:.0f}", f"{obj.friction:g}", g.get("approach", "—"),
                     g.get("type", "—"), ", ".join(g.get("fingers", [])), f"{1e3 * (m.get('slip_during_lift_m') or 0):.1f}",
                     f"{np.degrees(turn):.1f}" if turn is not None else "—",
                     "ok" if s["ok"] else "FAILED: " + s["reasons"][0].split(" (")[0]))
        print(f"{obj.name}: {rows[-1][-1]}", file=sys.stderr, flush=True)
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    ok = sum(r[-1] == "ok" for r in rows)
    refused = sum(r[-1].startswith("refused") for r in rows)
    print(f"\n{ok} of {len(rows)} ok, {refused} refused before the run with the reason, "
          f"{len(rows) - ok - refused} failed with the reason")


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
