"""Mesh objects: the shape a user brings keeps its shape in the physics (a mug's inside open, a
ring's hole a hole), a bad file is refused in one line, a minimal scenario runs with every other
table defaulted, and the summary says what was chosen."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest
import trimesh

from handsim.config.scenario import load_scenario
from handsim.errors import ScenarioError
from handsim.grasp.variant import GraspVariant
from handsim.objects.body import GraspObject
from handsim.objects.scene import insert_object
from handsim.objects.shapes.mesh import MeshShape
from handsim.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]
OBJECTS = ROOT / "models" / "objects"
DATA = ROOT / "tests" / "data"  # fixtures: what is costly to compute, keyed by its inputs (tests/data/regenerate.py)
BALL = 0.005  # [m] radius of the ball dropped into the mug and through the ring


def _drop_ball(shape: MeshShape, above: str) -> tuple[float, float]:
    """The object resting on a floor, a ball dropped from 3 cm over ``above``: "rim" (the
    centroid of the top 2 mm of its surface: a mug's opening) or "centre" (its footprint's
    centre: a ring's hole); returns the ball's resting height and the object's top [m]."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = 0.002
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1], contype=1, conaffinity=3)
    obj = GraspObject(shape, 0.3, 0.8, (0.0, 0.0))
    insert_object(spec, obj)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    visual = model.geom("object_visual").id
    mesh = model.geom_dataid[visual]
    start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    verts = model.mesh_vert[start:start + count] @ data.geom_xmat[visual].reshape(3, 3).T + data.geom_xpos[visual]
    top = float(verts[:, 2].max())
    xy = verts[verts[:, 2] >= top - 0.002, :2].mean(axis=0) if above == "rim" else obj.centre[:2]
    ball = spec.worldbody.add_body(name="ball", pos=[float(xy[0]), float(xy[1]), top + 0.03])
    ball.add_freejoint()
    ball.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[BALL, 0, 0], mass=0.005, contype=1, conaffinity=3)
    model = spec.compile()
    data = mujoco.MjData(model)
    while data.time < 1.5:
        mujoco.mj_step(model, data)
    return float(data.body("ball").xpos[2]), top


@pytest.mark.parametrize("name, above", [("mug", "rim"), ("ring", "centre")])
def test_a_concave_object_keeps_its_inside_open_where_its_hull_would_fill_it(name: str, above: str) -> None:
    """MuJoCo collides a mesh as its hull: the mug's inside and the ring's hole would be filled and
    the ball would rest on top (checked: the same mesh collided as its hull holds it above its
    top). Decomposed into convex pieces, the ball falls into the mug, below its rim, and through
    the ring onto the floor (within 1 mm of its own radius)."""
    shape = MeshShape.from_file(OBJECTS / f"{name}.stl")
    assert "convex pieces" in shape.collision[1]
    height, top = _drop_ball(shape, above)
    if name == "mug":
        assert height < top - 0.02, f"the ball rests {1e3 * (top - height):.1f} mm below the rim"
    else:
        assert height == pytest.approx(BALL, abs=0.001), "through the hole, on the floor"
    hull = MeshShape.from_file(OBJECTS / f"{name}.stl", hull_tolerance=1.0)  # collided as its hull
    assert hull.collision[1] == "convex hull"
    on_hull, _ = _drop_ball(hull, above)
    assert on_hull >= top, "the hull fills it: the check can fail"


def _rest_on_table(name: str, support: bool) -> tuple[np.ndarray, np.ndarray, float]:
    """The library object ``name`` left 1 s on the grasp scene's table (its hand far above),
    standing on it through its hull (``support``, as ``insert_object`` builds it) or through its
    pieces (the hull geom, its pairs and the exclusion removed): its position, orientation and the
    mean number of its contacts over the last 0.2 s."""
    spec = mujoco.MjSpec.from_file(str(ROOT / "models" / "hand" / "scene_grasp.xml"))
    insert_object(spec, GraspObject(MeshShape.from_file(OBJECTS / f"{name}.stl"), 0.3, 0.8, (0.0, 0.0)))
    if not support:
        spec.delete(spec.geom("object_support"))
        pairs = [p for p in spec.pairs if p.name.startswith("support_")]
        for elem in pairs + [e for e in spec.excludes if e.bodyname2 == "world"]:
            spec.delete(elem)
    model = spec.compile()
    data = mujoco.MjData(model)
    body = model.body("object").id
    counts = []
    while data.time < 1.0:
        mujoco.mj_step(model, data)
        geoms = data.contact.geom[: data.ncon]
        counts.append(int(np.sum((model.geom_bodyid[geoms] == body).any(axis=1))))
    return data.xpos[body].copy(), data.xquat[body].copy(), float(np.mean(counts[-100:]))


@pytest.mark.parametrize("name", ["mug", "glass"])
def test_an_object_of_pieces_stands_on_the_table_through_its_hull_where_its_pieces_would(name: str) -> None:
    """A rigid body's lowest points over a flat table are its convex hull's lowest: the pieces' many
    contacts with the table (the mug's base spans several of them) are one hull's few. Standing on
    its hull, the object rests where it rests on its pieces (within 0.05 mm and 0.05°: the soft
    contacts' sink differs by how many share the weight), with fewer contacts, and the hull meets
    nothing but the world's flat geoms (no pad pair, no contact with the hand's bits). Beside a world
    geom that is not flat the rule does not hold, and the pieces meet the world themselves (as
    beside one without a name)."""
    on_hull, q_hull, n_hull = _rest_on_table(name, support=True)
    on_pieces, q_pieces, n_pieces = _rest_on_table(name, support=False)
    assert np.linalg.norm(on_hull - on_pieces) < 5e-5, (on_hull, on_pieces)
    assert 2 * np.degrees(np.arccos(min(1.0, abs(float(q_hull @ q_pieces))))) < 0.05
    assert n_hull < n_pieces, (n_hull, n_pieces)
    spec = mujoco.MjSpec.from_file(str(ROOT / "models" / "hand" / "scene_grasp.xml"))
    insert_object(spec, GraspObject(MeshShape.from_file(OBJECTS / f"{name}.stl"), 0.3, 0.8, (0.0, 0.0)))
    support = spec.geom("object_support")
    assert support.contype == 0 and support.conaffinity == 0
    assert sorted(p.geomname2 for p in spec.pairs if support.name in (p.geomname1, p.geomname2)) == ["floor", "table"]
    # a world geom that is not flat (a post the object could lean on): the pieces meet the world themselves
    spec = mujoco.MjSpec.from_file(str(ROOT / "models" / "hand" / "scene_grasp.xml"))
    spec.worldbody.add_geom(name="post", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], pos=[0.3, 0.3, 0.01],
                            contype=1, conaffinity=2)
    insert_object(spec, GraspObject(MeshShape.from_file(OBJECTS / f"{name}.stl"), 0.3, 0.8, (0.0, 0.0)))
    assert spec.geom("object_support") is None and not [e for e in spec.excludes if e.bodyname2 == "world"]
    # nor beside one without a name to pair it by (two unnamed planes would both answer to "")
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1], contype=1, conaffinity=3)
    insert_object(spec, GraspObject(MeshShape.from_file(OBJECTS / f"{name}.stl"), 0.3, 0.8, (0.0, 0.0)))
    assert spec.geom("object_support") is None


def test_a_convex_object_is_collided_as_its_hull_and_a_concave_one_as_pieces_cached_beside_it() -> None:
    can, mug = MeshShape.from_file(OBJECTS / "can.stl"), MeshShape.from_file(OBJECTS / "mug.stl")
    assert can.collision[1] == "convex hull" and len(can.collision[0]) == 1
    pieces, where, gap = mug.collision
    assert 2 <= len(pieces) <= mug.max_pieces and "cached" in where and gap > mug.hull_tolerance
    # the pieces cover the mug's volume without filling it: their volumes sum near the mug's,
    # far below its hull's (tolerance: CoACD's concavity threshold, 0.05 of the size, lets each
    # piece stand a little proud of the surface)
    volume = sum(trimesh.Trimesh(v, f).convex_hull.volume for v, f in pieces)
    surface = mug.build_mesh()
    assert surface.volume * 0.9 <= volume <= surface.volume * 1.6 < surface.convex_hull.volume


@pytest.mark.parametrize("scenario", sorted(p.name for p in (ROOT / "scenarios" / "objects").glob("*.toml")
                                             if (OBJECTS / f"{p.stem}.stl.pieces.npz").exists()))
def test_a_shipped_concave_object_reads_its_pieces_from_beside_its_mesh_on_a_fresh_machine(
        scenario: str, tmp_path: Path, monkeypatch) -> None:
    """With no user cache (a fresh machine), each library object that is decomposed finds its
    pieces beside its mesh: their key is its mesh as posed (``rest``), so a pose computed otherwise
    (trimesh 5.2 posed the screwdriver otherwise than the version its pieces were made with) would
    send it to CoACD at run time, tens of seconds and perhaps other pieces."""
    monkeypatch.setenv("HANDSIM_CACHE", str(tmp_path / "cache"))
    o = load_scenario(ROOT / "scenarios" / "objects" / scenario).config.object
    shape = MeshShape.from_file((ROOT / "scenarios" / "objects" / o.mesh).resolve(), rest=o.rest)
    assert shape.collision[1].endswith("(cached beside the mesh)"), shape.collision[1]


def _bad(tmp_path: Path, name: str, content: bytes | None) -> Path:
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    return path


@pytest.mark.parametrize("case, expect", [
    ("missing.stl", "does not exist"),
    ("dir", "is a directory"),
    ("notes.txt", "is not a mesh format"),
    ("empty.stl", "holds no triangles, no closed surface"),
    ("finned.stl", "is not a closed surface (2 open edges, 1 edges shared by more than two faces)"),
    ("millimetres.stl", "is it in millimetres? (scale = 0.001)"),
    ("tiny.stl", "smaller than a hand grasps"),
    ("flat.stl", "holds 1 triangle(s) on 3 vertices, no closed surface"),
    ("two.stl", "is 2 separate parts (of 50%, 50% of its volume), which no rigid object is"),
    ("crossed.stl", "passes through itself: its centre of mass"),
    ("nan.obj", "is degenerate: it encloses no volume (after it dropped 3 triangle(s) with non-finite"),
    ("obj_text.stl", "not in the .stl format its name says"),
    ("inches.stl", "is it in centimetres or inches? (scale = 0.01 or 0.0254)"),
])
def test_a_bad_mesh_file_is_refused_naming_what_is_wrong_and_what_is_allowed(tmp_path: Path, case: str, expect: str) -> None:
    if case == "dir":
        path = tmp_path / "dir.stl"
        path.mkdir()
    elif case == "missing.stl":
        path = tmp_path / case
    elif case == "notes.txt":
        path = _bad(tmp_path, case, b"not a mesh")
    elif case == "empty.stl":
        path = _bad(tmp_path, case, b"")
    elif case == "finned.stl":  # a box with a fin on one edge: that edge is three faces', no surface with holes
        box = trimesh.creation.box((0.04, 0.04, 0.04))
        a, b = box.edges_unique[0]
        fin = np.concatenate([box.vertices, [box.vertices[[a, b]].mean(axis=0) * 2.0]])
        faces = np.concatenate([box.faces, [[a, b, len(box.vertices)]]])
        path = _bad(tmp_path, case, trimesh.Trimesh(fin, faces, process=False).export(file_type="stl"))
    elif case == "millimetres.stl":
        path = _bad(tmp_path, case, trimesh.creation.box((50.0, 50.0, 50.0)).export(file_type="stl"))
    elif case == "flat.stl":
        path = _bad(tmp_path, case, trimesh.Trimesh([[0, 0, 0], [0.05, 0, 0], [0, 0.05, 0]], [[0, 1, 2]],
                                                    process=False).export(file_type="stl"))
    elif case == "two.stl":  # two balls apart: not one rigid body
        a, b = trimesh.creation.icosphere(2, 0.02), trimesh.creation.icosphere(2, 0.02)
        b.apply_translation([0.06, 0.0, 0.0])
        path = _bad(tmp_path, case, trimesh.util.concatenate([a, b]).export(file_type="stl"))
    elif case == "crossed.stl":  # a bulb whose profile runs up its neck, then down its globe from the top: through itself
        t = np.linspace(0.15, np.pi, 24)[::-1]
        globe = [(0.03 * np.sin(a), 0.075 - 0.03 * np.cos(a)) for a in t]
        profile = [(0, 0), (0.0105, 0), (0.0135, 0.004), (0.0135, 0.03), (0.016, 0.045),
                   *[(r, z) for r, z in globe if z > 0.05], (0, 0.105)]
        bulb = trimesh.creation.revolve(np.array(profile), sections=64)
        bulb.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
        assert bulb.is_watertight  # closed, each edge two faces': only its mass properties tell
        path = _bad(tmp_path, case, bulb.apply_translation(-bulb.bounds[0]).export(file_type="stl"))
    elif case == "nan.obj":  # a tetrahedron one of whose corners is NaN: three faces dropped, one left, no volume
        path = _bad(tmp_path, case, b"v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 nan\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    elif case == "obj_text.stl":  # an OBJ file named .stl
        path = _bad(tmp_path, case, trimesh.creation.box((0.05, 0.05, 0.05)).export(file_type="obj").encode())
    elif case == "inches.stl":  # a 3-inch ball written in inches
        path = _bad(tmp_path, case, trimesh.creation.icosphere(2, 1.5).export(file_type="stl"))
    else:
        path = _bad(tmp_path, case, trimesh.creation.box((0.002, 0.002, 0.002)).export(file_type="stl"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # one line, nothing printed before it
        with pytest.raises(ScenarioError) as err:
            MeshShape.from_file(path)
    assert expect in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("raised, package", [(ImportError("missing `pip install pycollada`"), "pycollada"),
                                             (ModuleNotFoundError("No module named 'lxml'"), "lxml")])
def test_a_format_whose_reader_is_not_installed_names_the_package(tmp_path: Path, monkeypatch, raised: ImportError,
                                                                  package: str) -> None:
    """trimesh reads .dae and .3mf through optional packages (pycollada, lxml) and raises ImportError
    without them, as it words it: the refusal names the package to install and the formats that need
    none, in one line."""
    path = tmp_path / "part.dae"
    path.write_text("<COLLADA/>")

    def load(*args: object, **kwargs: object) -> None:
        raise raised

    monkeypatch.setattr(trimesh, "load", load)
    with pytest.raises(ScenarioError) as err:
        MeshShape.from_file(path)
    message = str(err.value)
    assert f"reading .dae needs the {package} package, which is not installed (pip install {package})" in message
    assert ".stl, .obj, .ply, .off, .glb, .gltf" in message and "\n" not in message


def test_a_gltf_file_stands_up_its_own_way_and_an_stl_as_its_coordinates_say(tmp_path: Path) -> None:
    """glTF's up axis is +y (the glTF 2.0 specification), and trimesh reads its coordinates as
    stored: a bottle-shaped cylinder 20 cm tall along +y, as an upright bottle is written to a .glb,
    loads standing along +z, saying so in ``mended``; the same coordinates in an STL (no up axis but
    +z) load lying along +y, turned nowhere."""
    bottle = trimesh.creation.cylinder(radius=0.033, height=0.2, sections=32)
    bottle.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))  # its axis along +y
    assert bottle.extents[1] == pytest.approx(0.2)
    bottle.export(tmp_path / "bottle.glb")
    bottle.export(tmp_path / "bottle.stl")
    standing, lying = MeshShape.from_file(tmp_path / "bottle.glb"), MeshShape.from_file(tmp_path / "bottle.stl")
    assert standing.mesh().extents[2] == pytest.approx(0.2, rel=1e-6) and "turned from glTF's +y up to +z up" in standing.mended
    assert lying.mesh().extents[1] == pytest.approx(0.2, rel=1e-6) and not any("glTF" in n for n in lying.mended)



def _exported(tmp_path: Path, how: str) -> Path:
    """A 5 × 4 × 6 cm box written as a user's exporter might write it (``how``)."""
    box = trimesh.creation.box(extents=[0.05, 0.04, 0.06])
    if how == "glb scaled by its node":  # a CAD model in centimetres under a node scaling it to metres
        scene = trimesh.Scene()
        scene.add_geometry(trimesh.creation.box(extents=[5.0, 4.0, 6.0]), transform=np.diag([0.01, 0.01, 0.01, 1.0]))
        path = tmp_path / "box.glb"
        scene.export(path)
        return path
    if how == "obj of quads":
        path = tmp_path / "box.obj"
        path.write_text("v 0 0 0\nv 0.05 0 0\nv 0.05 0.04 0\nv 0 0.04 0\nv 0 0 0.06\nv 0.05 0 0.06\nv 0.05 0.04 0.06\n"
                        "v 0 0.04 0.06\nf 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n")
        return path
    if how == "off":
        path = tmp_path / "box.off"
    elif how == "far from its origin":  # a scan in its scanner's frame, a kilometre off
        box.apply_translation([1000.0, -500.0, 200.0])
        path = tmp_path / "far.stl"
    else:  # "a name with a space and umlauts"
        path = tmp_path / "küche tasse.stl"
    box.export(path)
    return path


@pytest.mark.parametrize("how", ["glb scaled by its node", "obj of quads", "off", "far from its origin",
                                 "a name with a space and umlauts"])
def test_a_mesh_exported_as_users_exporters_write_it_is_read_as_the_object_it_is(tmp_path: Path, how: str) -> None:
    """The same 5 × 4 × 6 cm box, as exporters write it: a glTF scene whose node scales a model in
    centimetres (the node's transform applied), an OBJ of quadrilaterals (split into triangles), an
    OFF file, an STL a kilometre from its origin (put down at ``position`` all the same), a file
    name with a space and non-ASCII letters: each is read at its size, closed, and planned on the
    table (found among unusual inputs tried by hand on 2026-12-25, every one of which ran or was
    refused in one line)."""
    path = _exported(tmp_path, how)
    shape = MeshShape.from_file(path)
    mesh = shape.mesh()
    # STL and glTF store float32: 6e-8 of a coordinate's size, 6e-5 m a kilometre out (two of its steps)
    tol = 1.2e-4 if how == "far from its origin" else 1e-8
    np.testing.assert_allclose(sorted(mesh.extents), [0.04, 0.05, 0.06], atol=tol)
    assert mesh.is_watertight and mesh.volume == pytest.approx(0.05 * 0.04 * 0.06, rel=50 * tol)
    scenario = tmp_path / "s.toml"
    model = ROOT / "models" / "hand" / "scene_grasp.xml"
    scenario.write_text(f'[scenario]\nkind = "grasp"\nmodel = "{model}"\n[object]\n'
                        f'shape = "mesh"\nmesh = "{path.name}"\nmass = 0.1\nfriction = 0.6\n')
    v = GraspVariant(load_scenario(scenario))
    v.reset_to_start()
    body = v.sim.data.xpos[v.object_body]  # its centre (a box's: its footprint's and its mass's) at position (0, 0)
    np.testing.assert_allclose(body, [0.0, 0.0, mesh.extents[2] / 2], atol=1e-4)  # resting on the table top (z = 0)
    assert v.plan.fingers

def test_a_closed_surfaces_winding_number_is_one_inside_and_zero_outside() -> None:
    """``winding_numbers`` on an icosphere of radius 3 cm: 1 at points within 2.9 cm of its centre,
    0 beyond 3.1 cm (its facets lie between 2.97 and 3 cm), whatever the direction."""
    from handsim.objects.shapes.mesh import winding_numbers

    ball = trimesh.creation.icosphere(3, 0.03)
    rng = np.random.default_rng(0)
    u = rng.normal(size=(40, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    r = np.concatenate([rng.uniform(0.0, 0.029, 20), rng.uniform(0.031, 0.1, 20)])
    w = winding_numbers(np.asarray(ball.triangles), u * r[:, None], budget=5000)  # several passes
    np.testing.assert_allclose(w[:20], 1.0, atol=1e-9)
    np.testing.assert_allclose(w[20:], 0.0, atol=1e-9)


def test_an_open_sheet_inside_a_closed_surface_is_dropped_and_one_outside_it_refused(tmp_path: Path) -> None:
    """A CAD export's leftover partition, a square sheet inside a closed box, is dropped (the box's
    volume, said in ``mended``); the same sheet beside the box, where a hand could touch it, leaves
    the mesh open and refused as before."""
    box = trimesh.creation.box((0.05, 0.05, 0.08))
    square = np.array([[-0.02, -0.02, 0.0], [0.02, -0.02, 0.0], [0.02, 0.02, 0.0], [-0.02, 0.02, 0.0]])
    for name, shift in (("inside.stl", 0.0), ("beside.stl", 0.06)):
        sheet = trimesh.Trimesh(square + [shift, 0.0, 0.0], [[0, 1, 2], [0, 2, 3]])
        trimesh.util.concatenate([box, sheet]).export(tmp_path / name)
    inner = MeshShape.from_file(tmp_path / "inside.stl")
    assert "dropped 1 open sheet(s) lying inside it (a model's leftover inner faces)" in inner.mended
    assert inner.mesh().volume == pytest.approx(0.05 * 0.05 * 0.08, rel=1e-6)
    with pytest.raises(ScenarioError, match="is not a closed surface"):
        MeshShape.from_file(tmp_path / "beside.stl")


def test_an_open_scan_is_capped_into_a_closed_surface() -> None:
    """A tube (a cylinder whose two ends are gone, each a hole of 32 edges, too large for
    trimesh's hole filling), as a scan of an object standing on a table leaves its base open, is
    closed by a fan from each hole's centroid, wound as its rim: one closed surface of the
    cylinder's volume (its 32-sided section's, to the STL's float32), said in ``mended``."""
    tube = trimesh.creation.cylinder(radius=0.02, height=0.06, sections=32)
    side = np.abs(tube.face_normals[:, 2]) < 0.5
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "tube.stl"
        trimesh.Trimesh(tube.vertices, tube.faces[side]).export(path)
        shape = MeshShape.from_file(path)
        mesh = shape.mesh()
    assert "capped 2 open boundary loop(s) (a scan's open base, say)" in shape.mended, shape.mended
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(16 * 0.02**2 * np.sin(2 * np.pi / 32) * 0.06, rel=1e-6)  # STL: float32


def test_a_triangle_written_twice_is_dropped() -> None:
    """An exporter that writes some triangles twice makes their edges four faces' (no closed
    surface): the copies are dropped, said in ``mended``, and the ball is the ball."""
    ball = trimesh.creation.icosphere(3, 0.03)
    doubled = trimesh.Trimesh(ball.vertices, np.concatenate([ball.faces, ball.faces[:50]]), process=False)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "doubled.ply"
        doubled.export(path)
        shape = MeshShape.from_file(path)
        mesh = shape.mesh()
    assert "dropped 50 duplicated triangle(s)" in shape.mended and mesh.is_watertight
    assert mesh.volume == pytest.approx(ball.volume, rel=1e-6)  # PLY: float32


def test_a_scale_that_is_not_positive_is_refused() -> None:
    with pytest.raises(ScenarioError, match="scale must be > 0"):
        MeshShape.from_file(OBJECTS / "can.stl", scale=0.0)


def _minimal(path: Path, mesh: str, mass: float, extra: str = "") -> Path:
    """A minimal mesh scenario at ``path``: kind, model, and the object's shape, mesh and mass."""
    path.write_text(f'[scenario]\nkind = "grasp"\nmodel = "{ROOT / "models/hand/scene_grasp.xml"}"\n'
                    f'[object]\nshape = "mesh"\nmesh = "{mesh}"\nmass = {mass}\n{extra}')
    return path


def _run_cli(path: Path, out: Path) -> tuple[int, list[str]]:
    """``handsim run path --out out`` in a process of its own: its exit code and stderr's lines."""
    res = subprocess.run([sys.executable, "-m", "handsim", "run", str(path), "--out", str(out)],
                         capture_output=True, text=True)
    return res.returncode, res.stderr.strip().splitlines()


def test_a_missing_mesh_ends_a_run_in_one_line_and_exit_2(tmp_path: Path) -> None:
    code, lines = _run_cli(_minimal(tmp_path / "gone.toml", "gone.stl", 0.1), tmp_path / "out")
    assert code == 2 and len(lines) == 1 and "gone.stl" in lines[0] and "does not exist" in lines[0], lines
    assert not (tmp_path / "out").exists()


def _dome(path: Path, radius: float, height: float) -> None:
    """A spherical cap ``height`` tall cut from a sphere of ``radius`` [m], lying on its base."""
    c = radius - height  # the cut's height above the sphere's centre
    ball = trimesh.creation.icosphere(subdivisions=4, radius=radius)
    a = np.linspace(0, 2 * np.pi, 96, endpoint=False)
    rim = np.column_stack([np.sqrt(radius**2 - c**2) * np.cos(a), np.sqrt(radius**2 - c**2) * np.sin(a), np.full_like(a, c)])
    dome = trimesh.convex.convex_hull(np.vstack([ball.vertices[ball.vertices[:, 2] > c], rim]))
    dome.apply_translation([0.0, 0.0, -c])
    dome.export(path)


def test_a_dome_the_grip_would_squeeze_out_of_the_hand_is_refused_naming_friction(tmp_path: Path) -> None:
    """A low dome (a cap 2 cm tall of a sphere of 4 cm: 6.9 cm across) slopes at 30° or more
    wherever a fingertip reaches it clear of the table, beyond half the friction cone at μ 0.6
    (15.5°), the margin the planner keeps above an equator: a grasp there presses it out of the
    hand, so it is refused before the run, one line naming the slope's bound and μ (a 6.9 cm
    ball, the same width, is planned: the refusal is the slope's, not the size's)."""
    _dome(tmp_path / "dome.stl", 0.04, 0.02)
    code, lines = _run_cli(_minimal(tmp_path / "dome.toml", "dome.stl", 0.1, "friction = 0.6\n"), tmp_path / "out")
    assert code == 2 and len(lines) == 1, lines
    assert "squeeze it out of the hand" in lines[0] and "mu 0.6" in lines[0] and "6.9 x 6.9 x 2.0 cm" in lines[0], lines
    assert not (tmp_path / "out").exists()
    trimesh.creation.icosphere(subdivisions=4, radius=0.0346).apply_translation([0, 0, 0.0346]).export(tmp_path / "ball.stl")
    ball = _minimal(tmp_path / "ball.toml", "ball.stl", 0.1, "friction = 0.6\n")
    assert GraspVariant(load_scenario(ball)).plan.fingers  # planned


def test_a_small_box_too_low_for_the_friction_rule_is_pinched_near_its_top_and_held(tmp_path: Path) -> None:
    """A sugar cube (1.6 cm): below its middle, and up to the friction rule's height above it
    (atan(μ)/2), a pad would come within 3 mm of the table; its faces stay square to the push
    higher up, so it is pinched there (at most 0.7 of its half height above its middle) and held
    through the perturbation test, as a person pinches it near its top. A pen (1 cm across),
    round, is refused as before: higher up its surface slopes, and the cage rule says so."""
    from handsim.grasp.planner import SQUARE_HIGHER

    trimesh.creation.box((0.016, 0.016, 0.016)).apply_translation([0, 0, 0.008]).export(tmp_path / "cube.stl")
    s = run_scenario(load_scenario(_minimal(tmp_path / "cube.toml", "cube.stl", 0.005, "friction = 0.7\n")),
                     tmp_path / "out", show_progress=False).summary
    assert s["ok"], s["reasons"]
    phi = s["plan"]["contact_angle_rad"]
    assert -np.arcsin(max(SQUARE_HIGHER)) - 1e-9 <= phi < -0.5 * np.arctan(0.7), phi  # above the friction rule's angle
    for fp in s["plan"]["fingers"].values():  # the faces it meets are square to the push there
        assert abs(fp["contact_world_m"][2] - 0.008) <= 0.7 * 0.008 + 1e-9
    pen = trimesh.creation.cylinder(radius=0.005, height=0.14, sections=48)
    pen.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    pen.apply_translation([0, 0, 0.005])
    pen.export(tmp_path / "pen.stl")
    with pytest.raises(ScenarioError, match="slopes towards the palm"):
        GraspVariant(load_scenario(_minimal(tmp_path / "pen.toml", "pen.stl", 0.01, "friction = 0.7\n")))


@pytest.mark.parametrize("friction", [0.5, 0.7, 1.0])
def test_a_fingertip_grasp_below_the_equator_squeezes_no_harder_than_friction_holds_with_the_grips_margin(
        friction: float) -> None:
    """Below the equator a grip squeezes the object towards the palm by Σ N sin φ; with the palm
    off it (a fingertip grasp), friction holds that, and the perturbation test's upward push too,
    only if tan φ ≤ μ / GRIP_SAFETY (the library's egg, μ 0.5, was planned at 19°, tan 0.35 >
    0.33, and rose out of its tripod pushed up in 4 of 20 draws of pose noise). At μ 1 the egg's
    contacts may lie lower (the bound is friction's, not a fixed angle); the palm on the object
    (an enveloping grasp, within PALM_RISE) carries the squeeze itself and is not bound."""
    from handsim.grasp.grip import GRIP_SAFETY
    from handsim.grasp.phases import PALM_RISE

    egg = (ROOT / "scenarios" / "objects" / "egg.toml").read_text().replace("../../", f"{ROOT}/")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "egg.toml"
        path.write_text(egg.replace("friction = 0.5", f"friction = {friction}"))
        v = GraspVariant(load_scenario(path))
    plan = v.plan
    assert plan.approach.name == "top" and plan.gap is None, "a fingertip grasp from above"
    palm_half = float(v.sim.model.geom_size[v.sim.hand.palm_geom][2])
    gap = plan.palm[2] - palm_half - (v.perceived.centre[2] + v.perceived.half_height)
    assert gap > PALM_RISE
    assert np.tan(plan.contact_angle) <= friction / GRIP_SAFETY + 1e-12, (plan.contact_angle, friction)
    assert plan.contact_angle > 0, "still below the equator: caged against its weight"
    if friction == 1.0:
        assert np.tan(plan.contact_angle) > 0.5 / GRIP_SAFETY, "lower contacts where friction allows them"


def test_a_cage_squeezes_and_a_push_towards_the_palm_come_together_within_frictions_margin(tmp_path: Path) -> None:
    """Below the equator friction carries the grip's squeeze towards the palm and the perturbation
    test's push that way (its weight, gravity cancelled) at once: μ Σ N cos φ ≥ GRIP_SAFETY (Σ N
    sin φ + m g), Σ N twice the pressing side's planned force. A lime (a 2.45 cm sphere of 67 g at
    μ 0.535, tools.unseen's draw that left the hand pushed up) planned without the push is set at
    tan φ ≤ μ / GRIP_SAFETY alone (19.1°), where the squeeze spends the whole margin; with it,
    lower, within the combined bound."""
    from handsim.grasp.grip import GRIP_SAFETY

    def planned(perturbation: bool) -> tuple[float, float, float]:
        path = tmp_path / f"lime-{perturbation}.toml"
        path.write_text(f'[scenario]\nkind = "grasp"\nmodel = "{ROOT / "models/hand/scene_grasp.xml"}"\n'
                        '[object]\nshape = "sphere"\nsize = [0.0245]\nmass = 0.067\nfriction = 0.535\n'
                        f'[evaluation]\nperturbation = {str(perturbation).lower()}\n')
        v = GraspVariant(load_scenario(path))
        pressing = [fp.force for fp in v.plan.fingers.values() if not fp.balancing]
        assert v.plan.gap is None and v.plan.approach.name == "top", "a fingertip grasp from above"
        return v.plan.contact_angle, 2.0 * float(np.sum(pressing)), v.obj.mass * float(np.linalg.norm(v.sim.model.opt.gravity))

    def margin(phi: float, total: float, push: float) -> float:  # friction over what it must carry, / GRIP_SAFETY
        return 0.535 * total * np.cos(phi) / (GRIP_SAFETY * (total * np.sin(phi) + push))

    phi, total, weight = planned(True)
    assert phi > 0, "still below the equator: caged against its weight"
    assert margin(phi, total, weight) >= 1.0 - 1e-9, (np.degrees(phi), total)
    phi0, _, _ = planned(False)
    assert np.tan(phi0) <= 0.535 / GRIP_SAFETY and phi0 > phi
    assert margin(phi0, total, weight) < 1.0, "that bound, at the same grip, leaves too little for the push"


def test_a_tapered_surface_leans_the_grip_along_the_fingers_planes_and_a_grip_from_the_load_carries_that_too(
        tmp_path: Path) -> None:
    """A pad presses along the surface's own normal, which on a taper leans out of the finger's plane
    (the planner's sections see only its part in the plane): a frustum 6 → 4.4 cm across over 10 cm,
    taken from the side, is pushed towards its wide end by sin α of the grip, every pad alike
    (α its half angle; exact on the mesh's facets to 1%). The grip from the load is raised so that
    friction carries the load and that lean with GRIP_SAFETY to spare, μ 2 n G = GRIP_SAFETY
    (load + s G); on a cylinder of the same size the leans are nothing and the grip is
    ``grip_for_load``'s to the bit."""
    from handsim.grasp.grip import GRIP_SAFETY, grip_for_load
    from handsim.grasp.planner import squeeze_off_plane

    frustum = trimesh.creation.revolve(np.array([[0, 0], [0.030, 0], [0.022, 0.10], [0, 0.10]]), sections=64)
    frustum.export(tmp_path / "frustum.stl")
    cylinder = trimesh.creation.cylinder(radius=0.026, height=0.10, sections=64).apply_translation([0, 0, 0.05])
    cylinder.export(tmp_path / "cylinder.stl")
    for name, alpha in (("frustum", np.arctan(0.008 / 0.10)), ("cylinder", 0.0)):
        v = GraspVariant(load_scenario(_minimal(tmp_path / f"{name}.toml", f"{name}.stl", 0.15, "friction = 0.7\n")))
        plan = v.plan
        assert plan.approach.name == "side", "an upright object of this size is taken from the side"
        total = sum(fp.force for fp in plan.fingers.values())
        lean = squeeze_off_plane(plan, v.perceived)
        pressing = sum(not fp.balancing for fp in plan.fingers.values())
        grip = float(np.mean([fp.force for fp in plan.fingers.values() if not fp.balancing]))
        if alpha:
            assert lean == pytest.approx(np.sin(alpha) * total, rel=0.01)
            assert grip > grip_for_load(v.load, 0.7, pressing)
            assert 0.7 * 2 * pressing * grip == pytest.approx(GRIP_SAFETY * (v.load + lean), rel=1e-6)
        else:
            assert lean <= 1e-9 * total
            assert grip == grip_for_load(v.load, 0.7, pressing)


def test_a_palm_that_would_bear_only_beyond_the_fingers_is_kept_off_the_object(tmp_path: Path) -> None:
    """The palm on the object bears on what comes within PALM_RISE of it, and that must lie between
    the fingers' planes, where their grip balances its push: a cylinder on a square base 7 mm
    wider than it (a toy cone's, which turned 15.9° in the lift and fell with its palm on the
    base) is taken with the palm off it, a plain cylinder with the palm on it (an enveloping
    grasp); planned on the object regardless, it is refused with that reason."""
    from handsim.grasp.approach import TurnedObject, approaches, floor
    from handsim.grasp.phases import PALM_ON
    from handsim.grasp.planner import plan_grasp, table_top

    base = trimesh.creation.box((0.07, 0.07, 0.006)).apply_translation([0, 0, 0.003])
    body = trimesh.creation.cylinder(radius=0.026, height=0.09, sections=64).apply_translation([0, 0, 0.051])
    base.union(body).export(tmp_path / "based.stl")
    body.apply_translation([0, 0, -0.006]).export(tmp_path / "plain.stl")
    gaps = {}
    for name in ("based", "plain"):
        v = GraspVariant(load_scenario(_minimal(tmp_path / f"{name}.toml", f"{name}.stl", 0.1, "friction = 0.7\n")))
        assert v.plan.approach.name == "side"
        gaps[name] = v.plan.gap
    assert gaps == {"based": None, "plain": PALM_ON}, gaps
    v = GraspVariant(load_scenario(tmp_path / "based.toml"))
    sim, obj, g = v.sim, v.perceived, v.config.grasp
    side = next(a for a in approaches(obj, "side"))
    mujoco.mj_resetData(sim.model, sim.data)  # the hand at its model pose, as the planner reads it
    mujoco.mj_forward(sim.model, sim.data)
    with pytest.raises(ScenarioError, match="bear only beyond the fingers' planes"):
        plan_grasp(sim, TurnedObject(obj, side.rotation), list(v.plan.fingers), 1.0, g.clearance, PALM_ON, g.palm_offset,
                   g.contact_angle_max, "based", floor=floor(side, obj.centre, table_top(sim)))


def test_no_plan_sets_two_fingers_into_each_other_with_their_pads_touching(tmp_path: Path) -> None:
    """With every pad just touching its contact (the exact IK of the pad's centre, in the hand at
    the planned palm and plane angles), no two of the plan's fingers' links overlap: a chess king
    (tools.unseen's, at its conditions' draw 1: scale 0.94, 41 g, μ 0.54, the pose told with noise)
    was planned with its thumb 6.4 mm into its index round the neck, and they pressed each other
    with 7.3 N; a placement no hand can take is now refused and the next one taken."""
    from ik.exact import solve_point
    from tools.unseen import FOURTH

    next(o for o in FOURTH if o.name == "chess_king").build().export(tmp_path / "chess_king.stl")
    path = tmp_path / "king.toml"
    path.write_text(f'[scenario]\nkind = "grasp"\nmodel = "{ROOT / "models/hand/scene_grasp.xml"}"\nseed = 669626\n'
                    '[object]\nshape = "mesh"\nmesh = "chess_king.stl"\nfriction = 0.535362\nmass = 0.041208\n'
                    'scale = 0.940914\n[perception]\nnoise = [0.007, 0.15]\n')
    v = GraspVariant(load_scenario(path))
    plan, sim = v.plan, v.sim
    m, d = sim.model, sim.data
    v.reset_to_start()  # the planned plane angles, the palm turned for the approach
    d.qpos[v._palm_qadr:v._palm_qadr + 3] = plan.palm
    mujoco.mj_kinematics(m, d)
    origin, rot = sim.plane_frames()
    pose = v.open.copy()
    for i, f in enumerate(sim.finger_names):
        if f in plan.fingers:
            fp = plan.fingers[f]
            pad = (fp.contact_world + fp.normal_world * sim.hand.tip_radius[i] - origin[i]) @ rot[i]
            t1, t2, _, err, reachable = solve_point(sim.hand.fingers[i], float(pad[0]), float(pad[1]))
            assert reachable and err < 1e-6, f
            pose[i] = (t1, t2)
    sim.set_pose(pose)
    mujoco.mj_kinematics(m, d)
    rows = [sim.finger_names.index(f) for f in plan.fingers]
    assert sim.hand.finger_gap(m, d, 0.01, rows) >= 0.0


def _twist_ratio(plan, obj) -> float:  # type: ignore[no-untyped-def]
    """The planned normal forces' twist about the palm's normal over what friction resists (each
    contact's μ F at its lever about the axis through the centre of mass)."""
    axis = np.asarray(plan.approach.describe()["palm_faces"], dtype=float)
    twist = resists = 0.0
    for fp in plan.fingers.values():
        r = np.asarray(fp.contact_world) - np.asarray(obj.com)
        twist += float(np.cross(r, -fp.force * np.asarray(fp.normal_world)) @ axis)
        resists += obj.friction * fp.force * float(np.linalg.norm(np.cross(r, axis)))
    return abs(twist) / resists


def test_a_grip_whose_thumb_lies_beyond_its_pressing_fingers_is_refused_for_the_twist_on_a_bar(tmp_path: Path) -> None:
    """A bar lying across the fingers (a marker: 1.9 cm across, 13.5 cm long): the middle, ring
    and little fingers press on one side and the thumb, beyond the middle finger, on the other, so
    no share of their forces puts the thumb's push on the line of theirs; their grip twists the
    bar about the vertical (planned that way it turned 67° in the lift and fell). The planner
    refuses it before the run, one line naming the twist; the index, middle and thumb, the thumb
    between them, are planned, their twist within the friction the load leaves (a third of it
    with the grip 1.5 times the load's need)."""
    bar = trimesh.creation.cylinder(radius=0.0095, height=0.135, sections=48)
    bar.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    bar.apply_translation([0, 0, 0.0095])
    bar.export(tmp_path / "bar.stl")
    beyond = _minimal(tmp_path / "beyond.toml", "bar.stl", 0.016,
                      'friction = 0.5\n[grasp]\napproach = "top"\nfingers = ["middle", "ring", "little", "thumb"]\n')
    code, lines = _run_cli(beyond, tmp_path / "out")
    assert code == 2 and len(lines) == 1, lines
    assert "twist it about the palm's normal" in lines[0] and "mu 0.5" in lines[0], lines
    assert not (tmp_path / "out").exists()
    among = _minimal(tmp_path / "among.toml", "bar.stl", 0.016,
                     'friction = 0.5\n[grasp]\nfingers = ["index", "middle", "thumb"]\n')
    v = GraspVariant(load_scenario(among))
    assert sorted(v.plan.fingers) == ["index", "middle", "thumb"]
    assert _twist_ratio(v.plan, v.perceived) <= 1 - 1 / 1.5


def test_an_object_balanced_on_a_rounded_end_is_refused_where_a_nudge_topples_it(tmp_path: Path) -> None:
    """An egg-shaped ellipsoid (4 × 4 × 8 cm) standing on its end: symmetric, it stands unnudged,
    but its end curves with a radius of 1 cm under a centre of mass 4 cm up, so tilted by 1° it
    topples. With ``rest = "file"`` refused in one line naming the toppling and the hint
    (rest = "stable"), nothing written; lying in its stable pose it is planned, and so it is by
    default (``rest = "auto"``: put down where it rests, the summary saying why and how); a
    ball (neutral: it rolls a facet and stays as high) passes the same check as the file has it."""
    egg = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    egg.apply_scale([0.02, 0.02, 0.04])
    egg.apply_translation([0.0, 0.0, 0.04])
    egg.export(tmp_path / "egg.stl")
    standing = _minimal(tmp_path / "standing.toml", "egg.stl", 0.06, 'friction = 0.8\nrest = "file"\n')
    code, lines = _run_cli(standing, tmp_path / "out")
    assert code == 2 and len(lines) == 1, lines
    assert "stands balanced" in lines[0] and "toppling" in lines[0] and 'rest = "stable"' in lines[0], lines
    assert not (tmp_path / "out").exists()
    lying = _minimal(tmp_path / "lying.toml", "egg.stl", 0.06, 'friction = 0.8\nrest = "stable"\n')
    planned = GraspVariant(load_scenario(lying))
    assert planned.plan.fingers and planned.rest_note is None
    auto = GraspVariant(load_scenario(_minimal(tmp_path / "auto.toml", "egg.stl", 0.06, "friction = 0.8\n")))
    described = auto.describe()["object"]
    assert described["rest"] == "stable" and np.allclose(described["resting_pose"], planned.describe()["object"]["resting_pose"])
    assert auto.rest_note is not None and described["mended"][0] == auto.rest_note
    assert auto.rest_note.startswith("did not rest as the file stands (+z up)") and "toppling" in auto.rest_note
    assert auto.plan.palm.tolist() == planned.plan.palm.tolist()
    trimesh.creation.icosphere(subdivisions=4, radius=0.03).apply_translation([0, 0, 0.03]).export(tmp_path / "ball.stl")
    ball = GraspVariant(load_scenario(_minimal(tmp_path / "ball.toml", "ball.stl", 0.06, "friction = 0.8\n")))
    assert ball.plan.fingers and ball.rest_note is None and ball.describe()["object"]["rest"] == "file"


def test_a_minimal_mesh_scenario_runs_and_its_summary_says_what_was_chosen(tmp_path: Path, capsys) -> None:
    """[scenario] with kind and model, [object] with shape, mesh and mass: every other key
    defaulted. The 0.5 l bottle (6.5 cm across, 20.5 cm tall, standing, 0.53 kg full) is taken
    from the side with the palm on it, the whole hand wrapped round it; the summary reports its
    geometry, its collision (concave at its neck: CoACD's pieces, cached beside the mesh) and the
    grasp the planner chose, the grip from its load; the verdict comes with its reasons. ``handsim
    run`` says the grasp on the line under its verdict."""
    import json

    from handsim.cli import main

    path = _minimal(tmp_path / "bottle.toml", str(OBJECTS / "bottle.stl"), 0.53)
    code = main(["run", str(path), "--out", str(tmp_path / "out")])
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    lines = capsys.readouterr().out.splitlines()
    assert code == (0 if s["ok"] else 1) and lines[0].startswith("bottle: ")
    assert lines[1] == (f"  grasp: enveloping from the side with {', '.join(s['grasp']['fingers'])}; grip "
                        f"{s['grasp']['grip_force_n']:.2f} N a pressing finger (from the load)"), lines
    obj, grasp = s["object"], s["grasp"]
    assert obj["collision_pieces"] >= 2 and "cached" in obj["collision"]
    np.testing.assert_allclose(sorted(obj["extents_m"]), [0.065, 0.065, 0.205], atol=0.002)
    assert grasp["approach"] == "side" and grasp["chosen"] and grasp["type"] == "enveloping"
    # the grip from the load: the weight, the 1 g push, the twist (m·g × 2 cm over its 3.25 cm half
    # width) and the lift's peak acceleration, 1.5 times over by friction
    load = 0.53 * (9.81 * (2 + 0.02 / 0.0325) + 10 * 0.12 / (3**0.5))
    assert grasp["grip_from_load"] and grasp["load_n"] == pytest.approx(load, rel=1e-2)
    assert s["ok"] == (not s["reasons"])


def test_distances_to_a_mesh_equal_the_brute_force_over_every_triangle() -> None:
    """The pruned point-to-mesh distance (``hull_gap``'s) is the minimum over every triangle:
    points near, on and far from a concave mesh (the mug), and random triangle soup."""
    from handsim.objects.geometry import _closest_points, distances

    rng = np.random.default_rng(3)
    mug = trimesh.load(OBJECTS / "mug.stl")
    cases = [(np.asarray(mug.triangles), np.concatenate([mug.sample(200, seed=1) + rng.normal(0, s, (200, 3))
                                                         for s in (0.0, 1e-3, 2e-2)]))]
    cases.append((rng.uniform(-1, 1, (300, 3, 3)), rng.uniform(-2, 2, (100, 3))))
    for tris, points in cases:
        brute = np.linalg.norm(_closest_points(tris[None], points[:, None]) - points[:, None], axis=-1).min(axis=1)
        np.testing.assert_array_equal(distances(tris, points), brute)


def test_a_mesh_is_cut_by_a_plane_as_trimesh_cuts_it_to_the_bit() -> None:
    """The planner's plane section (``geometry.mesh_plane``, hundreds a plan) gives trimesh's
    ``mesh_plane`` segments to the bit and in its order: vertical planes at random through meshes
    of the library (concave, decomposed, thin), primitives' meshes, and planes through a vertex
    (where trimesh's cases of a vertex or an edge on the plane apply)."""
    from handsim.objects.geometry import mesh_plane

    rng = np.random.default_rng(2)
    meshes = [trimesh.load(OBJECTS / f"{n}.stl") for n in ("mug", "ring", "marker", "apple")]
    meshes += [trimesh.creation.box((0.04, 0.06, 0.05)), trimesh.creation.cylinder(0.03, 0.12, sections=64)]
    cut = 0
    for mesh in meshes:
        v, f = np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces)
        plain = trimesh.Trimesh(v, f, process=False)
        for i in range(60):
            a = 0.0 if i % 6 == 0 else rng.uniform(0.0, np.pi)
            normal = np.array([-np.sin(a), np.cos(a), 0.0])
            origin = v[rng.integers(len(v))] if i % 3 == 0 else v.mean(axis=0) + rng.normal(0.0, 0.01, 3)
            want = trimesh.intersections.mesh_plane(plain, normal, origin)
            np.testing.assert_array_equal(mesh_plane(v, f, normal, origin), want)
            cut += len(want) > 0
    assert cut > 300  # the planes cut the meshes (an empty section equal to an empty one checks nothing)


def test_a_signal_during_a_decomposition_stops_the_run_at_once(tmp_path: Path) -> None:
    """CoACD decomposes in a child process (seconds to minutes in C++, where Python's handlers would
    wait): a SIGINT while it works kills it and ends the run with exit 130 and one line, nothing
    written. The mug, copied without its cached pieces, takes over 10 s to decompose here; the run
    ends well within 5 s of the signal, and its decomposing child is gone."""
    import os
    import signal
    import time

    (tmp_path / "mug.stl").write_bytes((OBJECTS / "mug.stl").read_bytes())
    text = (ROOT / "scenarios" / "objects" / "mug.toml").read_text()
    text = text.replace('mesh = "../../models/objects/mug.stl"', 'mesh = "mug.stl"')
    (tmp_path / "mug.toml").write_text(text.replace('model = "../../models', f'model = "{ROOT / "models"}'))
    env = dict(os.environ, HANDSIM_CACHE=str(tmp_path / "cache"))
    run = subprocess.Popen([sys.executable, "-m", "handsim", "run", str(tmp_path / "mug.toml"), "--out", str(tmp_path / "out")],
                           env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    children = Path(f"/proc/{run.pid}/task/{run.pid}/children")
    deadline = time.monotonic() + 300  # the run reaches the decomposition (imports, the mesh's checks) first
    while run.poll() is None and not children.read_text().split() and time.monotonic() < deadline:
        time.sleep(0.05)
    kids = [int(k) for k in children.read_text().split()]
    assert kids, "the decomposition runs in a child process"
    sent = time.monotonic()
    run.send_signal(signal.SIGINT)
    _, err = run.communicate(timeout=60)
    took = time.monotonic() - sent
    assert run.returncode == 130 and err.strip().splitlines() == [
        "handsim: interrupted by SIGINT before the run started; nothing written"], err
    assert took < 5.0, f"the run took {took:.1f} s to stop"
    assert not (tmp_path / "out").exists() and not (tmp_path / "cache" / "coacd").exists()
    time.sleep(0.5)
    for k in kids:
        status = Path(f"/proc/{k}/status")
        assert not status.exists() or "zombie" in status.read_text(), f"child {k} still runs"


def test_a_stable_pose_is_computed_once_and_read_back_the_same(tmp_path: Path, monkeypatch) -> None:
    """``rest = "stable"``: trimesh's stable poses (seconds on a large hull) are cached on disk,
    keyed by the mesh: a second shape of the same file rests exactly as the first without
    computing them; a damaged cache file is computed again."""
    monkeypatch.setenv("HANDSIM_CACHE", str(tmp_path / "cache"))
    calls = []
    compute = trimesh.poses.compute_stable_poses

    def counted(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202 - a counting wrapper
        calls.append(1)
        return compute(*args, **kwargs)

    monkeypatch.setattr(trimesh.poses, "compute_stable_poses", counted)
    block = trimesh.creation.box(extents=(0.03, 0.05, 0.02))
    block.apply_transform(trimesh.transformations.rotation_matrix(0.4, [1, 0, 0]))  # tipped: it must be turned to rest
    block.export(tmp_path / "block.stl")
    first = MeshShape.from_file(tmp_path / "block.stl", rest="stable").rest_transform
    second = MeshShape.from_file(tmp_path / "block.stl", rest="stable").rest_transform
    assert len(calls) == 1 and np.array_equal(first, second) and not np.allclose(first[:3, :3], np.eye(3))
    for cached in (tmp_path / "cache" / "poses").iterdir():
        cached.write_bytes(b"damaged")
    third = MeshShape.from_file(tmp_path / "block.stl", rest="stable").rest_transform
    assert len(calls) == 2 and np.array_equal(first, third)


def test_equally_probable_stable_poses_are_told_apart_by_their_tilt_not_by_rounding() -> None:
    """trimesh rates the screwdriver's handle facets equally probable up to its rounding (3e-8
    apart): the largest probability alone then picks a facet by that noise (another build of the
    same libraries turned it onto another facet than its shipped pieces were made for). Under
    noise of 1e-6 of the probabilities and any order of the poses, ``most_probable`` picks the
    same pose (its downward direction within 1e-12), where the largest probability picks several."""
    from handsim.objects.shapes.mesh import _down, most_probable

    mesh = MeshShape.from_file(OBJECTS / "screwdriver.stl", rest="file").build_mesh()
    transforms, probabilities = trimesh.poses.compute_stable_poses(mesh, n_samples=1)
    rng = np.random.default_rng(3)
    chosen, by_largest = [], set()
    for _ in range(20):
        order = rng.permutation(len(transforms))
        noisy = probabilities[order] * (1.0 + 1e-6 * rng.standard_normal(len(order)))
        chosen.append(_down(transforms[order][most_probable(transforms[order], noisy)]))
        by_largest.add(tuple(np.round(_down(transforms[order][int(np.argmax(noisy))]), 6)))
    assert np.abs(np.array(chosen) - chosen[0]).max() < 1e-12
    assert len(by_largest) > 1  # the noise does decide the largest: the test can tell the rules apart


def test_a_stable_pose_turns_the_object_down_by_its_least_tilt_keeping_the_files_yaw() -> None:
    """A box of 3 × 5 × 2 cm tipped 0.4 rad about x in its file rests on its largest face turned
    back by exactly that tilt: its edges along x and y again (extents 3, 5, 2 cm within 1e-9 m), its
    lowest point on z = 0, the turn 0.4 rad."""
    from handsim.objects.shapes.mesh import least_tilt, most_probable

    block = trimesh.creation.box(extents=(0.03, 0.05, 0.02))
    block.apply_transform(trimesh.transformations.rotation_matrix(0.4, [1, 0, 0]))
    transforms, probabilities = trimesh.poses.compute_stable_poses(block, n_samples=1)
    pose = least_tilt(block, transforms[most_probable(transforms, probabilities)])
    rested = block.copy().apply_transform(pose)
    assert np.allclose(rested.extents, (0.03, 0.05, 0.02), atol=1e-9), rested.extents
    assert abs(rested.bounds[0, 2]) < 1e-12
    assert np.isclose(np.arccos((np.trace(pose[:3, :3]) - 1) / 2), 0.4, atol=1e-9)


def test_a_stable_pose_on_a_slope_is_let_down_to_where_the_object_rests_and_it_rests_there(tmp_path: Path) -> None:
    """A lumpy potato (tools.unseen's, 20,480 faces): trimesh's most probable stable pose is a facet
    on a slope that keeps falling (a tilt of ``SETTLE_STEP`` lowers its centre of mass by 9 µm, past 1 µm; left alone
    there in MuJoCo it rolled 15.6° and 7.2 mm, and the run was refused). ``settled_down`` lets it
    down to a pose no tilt of 0.05°, 0.5° or 2° in 16 directions lowers (to 1e-12 m), and the
    grasp's own rest check, the physics, finds it at rest there: the minimal scenario plans.
    On a face that bears it (a box's) the pose is trimesh's to the bit."""
    from handsim.objects.shapes.mesh import SETTLE_STEP, _down, most_probable, settled_down
    from tools.unseen import FOURTH

    potato = next(o for o in FOURTH if o.name == "potato")
    mesh = potato.build()
    hull = np.asarray(mesh.convex_hull.vertices) - mesh.center_mass

    def lowest_tilt(d: np.ndarray, step: float) -> float:  # the least height of the tilts by step about d
        e1 = np.cross(d, [1.0, 0.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(d, e1)
        return min(float((hull @ (np.cos(step) * d + np.sin(step) * (np.cos(a) * e1 + np.sin(a) * e2))).max())
                   for a in np.linspace(0, 2 * np.pi, 16, endpoint=False))

    transforms, probabilities = trimesh.poses.compute_stable_poses(mesh, n_samples=1)
    d0 = _down(transforms[most_probable(transforms, probabilities)])
    assert lowest_tilt(d0, SETTLE_STEP) < float((hull @ d0).max()) - 1e-6  # trimesh's is on a slope (9 µm lower)
    d = settled_down(mesh, d0)
    for step in np.radians([0.05, 0.5, 2.0]):
        assert lowest_tilt(d, step) >= float((hull @ d).max()) - 1e-12, np.degrees(step)
    mesh.export(tmp_path / "potato.stl")
    scenario = _minimal(tmp_path / "potato.toml", "potato.stl", 0.2, 'friction = 0.6\nrest = "stable"\n')
    GraspVariant(load_scenario(scenario))  # the rest check would raise NotAtRest
    block = trimesh.creation.box(extents=(0.03, 0.05, 0.02))
    bt, bp = trimesh.poses.compute_stable_poses(block, n_samples=1)
    bd = _down(bt[most_probable(bt, bp)])
    assert np.array_equal(settled_down(block, bd), bd)


def test_a_contact_on_a_decomposed_object_where_it_was_told_implies_no_offset() -> None:
    """The hand's contacts and their normals are those of the surface MuJoCo collides (a decomposed
    mesh's convex pieces), which stands off the drawn mesh where the pieces bridge its hollows (the
    banana's inner curve, 12.6 mm under its hull). Matched against that surface, a contact on the
    banana lying where it was told (exact point and normal, 40 points on its pieces' outer
    surface) implies no offset (within 1e-9 m); matched against the drawn mesh, the same contacts
    implied offsets past ``RECENTRE_MIN`` (the re-centring moved the palm 6–20 mm along the banana in
    7 of 8 seeds of its library scenario, losing 4)."""
    from handsim.grasp.closed_loop import RECENTRE_MIN
    from handsim.objects.geometry import surface_match

    shape = MeshShape.from_file(OBJECTS / "banana.stl", rest="stable")
    told = GraspObject(shape, 0.12, 0.7, (0.0, 0.0))
    v, f = shape.touched_world(told.centre, 0.0)
    drawn_v, drawn_f = shape.world(told.centre, 0.0)
    planes = []  # each convex piece's faces as half-spaces: (normals, offsets)
    for pv, pf in shape.collision[0]:
        hull = trimesh.Trimesh(pv, pf).convex_hull
        planes.append((np.asarray(hull.face_normals), np.einsum("ij,ij->i", hull.face_normals, hull.triangles[:, 0])))
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = np.linalg.norm(n, axis=1)
    n /= np.maximum(area, 1e-30)[:, None]
    rng = np.random.default_rng(5)
    drawn, checked = [], 0
    for k in rng.choice(len(f), 400, p=area / area.sum()):
        point = rng.dirichlet([1, 1, 1]) @ tri[k]
        local = point - told.centre - shape.body_shift  # in the pieces' frame: on the outer surface, just outside
        # it lies outside every piece
        if n[k, 2] > 0.5 or any(np.all(fn @ (local + 5e-4 * n[k]) <= d) for fn, d in planes):
            continue  # a top (fingers touch sides and undersides) or a face between two pieces
        np.testing.assert_allclose(told.offset_from_contact(point, -n[k]), 0.0, atol=1e-9)
        q = surface_match(drawn_v, drawn_f, point, n[k])
        drawn.append(float(np.linalg.norm((point - q)[:2])))
        checked += 1
        if checked == 40:
            break
    assert checked == 40
    assert max(drawn) > RECENTRE_MIN, max(drawn)  # the drawn mesh would have moved the palm


def test_a_named_grasp_type_is_planned_with_its_fingers_and_a_table_that_contradicts_it_is_refused(tmp_path: Path) -> None:
    """[grasp] type names the grasp (issue 20): the fingertip wrap's cylinder, its fingers left to
    the planner, is planned as a tripod (two pressing fingers and the thumb), a pinch (one) and a
    wrap (three or more); "enveloping" searches the palm on it (gap 0 to the palm rise) and is
    labelled so; fingers of another grasp, or a gap that puts the palm on the object for a
    fingertip grasp, are refused in one line naming both keys."""
    from handsim.grasp import GraspVariant
    from handsim.grasp.phases import PALM_RISE
    from handsim.grasp.planner import grasp_type

    text = (ROOT / "scenarios" / "power_grasp_cylinder.toml").read_text().replace('model = "../models', f'model = "{ROOT}/models')
    without = re.sub(r"(?m)^fingers = .*$", "", text)

    def variant(kind: str, base: str = without, gap: str = "") -> GraspVariant:
        path = tmp_path / f"{kind}{len(base)}{gap}.toml"
        if gap:
            base = re.sub(r"(?m)^gap = .*$", gap, base)
        path.write_text(re.sub(r"(?m)^type = .*$", f'type = "{kind}"', base))
        return GraspVariant(load_scenario(path))

    for kind, pressing in (("tripod", {2}), ("pinch", {1}), ("wrap", {3, 4})):
        v = variant(kind)
        assert sum(not fp.balancing for fp in v.plan.fingers.values()) in pressing, (kind, list(v.plan.fingers))
        assert "thumb" in v.plan.fingers
        assert grasp_type(v.plan, v.gap[1]) == ("fingertip wrap" if kind == "wrap" else kind)
    env = variant("enveloping")
    assert env.gap == (0.0, PALM_RISE) and grasp_type(env.plan, env.gap[1]) == "enveloping"
    with pytest.raises(ScenarioError, match=r"press with 4 finger\(s\).*not the 1 pressing finger of \[grasp\] type = 'pinch'"):
        variant("pinch", base=text)
    with pytest.raises(ScenarioError, match=r"gap up to 4 mm puts the palm on the object.*type = 'tripod'"):
        variant("tripod", gap="gap = [0.0, 0.004]")
    with pytest.raises(ScenarioError, match=r"type = 'enveloping' puts the palm on the object.*starts at 10 mm"):
        variant("enveloping", gap="gap = [0.01, 0.03]")


@pytest.mark.parametrize(("name", "chosen", "approach"), [("tennis_ball", "enveloping", "top"), ("can", "enveloping", "side"),
                                                      ("wooden_block", "tripod", "top"), ("marker", "tripod", "top")])
def test_auto_takes_what_fills_the_hand_with_the_palm_on_it_and_what_does_not_with_the_fingertips(
        name: str, chosen: str, approach: str) -> None:
    """``type = "auto"`` tries the palm on the object first (an enveloping grasp, as a person takes
    a ball or a can in the whole hand), with three or more fingers pressing against the thumb, and
    where the palm cannot bear on it with the fingers wrapped (a 4 cm block, a marker lying) the
    fingertip grasps in the scenario's gap: the library's tennis ball from above and its standing
    can from the side are enveloped, the block and the marker pinched by a tripod. An enveloping
    plan carries its gap (0 to the palm rise), which the summary's type reads; the others the
    scenario's. A scenario that sets its own gap keeps it: the palm is not put on the object."""
    from handsim.config.scenario import read_toml, scenario_from_tables
    from handsim.grasp.phases import PALM_RISE
    from handsim.grasp.planner import grasp_type

    path = ROOT / "scenarios" / "objects" / f"{name}.toml"
    v = GraspVariant(load_scenario(path))
    d = v.describe()["grasp"]
    assert (d["type"], d["approach"]) == (chosen, approach), d
    pressing = sum(not fp.balancing for fp in v.plan.fingers.values())
    if chosen == "enveloping":
        assert v.plan.gap == v.gap == (0.0, PALM_RISE) and pressing >= 3, (v.gap, list(v.plan.fingers))
        p, raw = read_toml(path)
        own = GraspVariant(scenario_from_tables(p, {**raw, "grasp": {"gap": [0.003, 0.05]}}))
        assert own.plan.gap is None and own.gap == (0.003, 0.05) and own.describe()["grasp"]["type"] != "enveloping"
    else:
        assert v.plan.gap is None and v.gap == tuple(v.config.grasp.gap) and v.gap[1] > PALM_RISE
        assert grasp_type(v.plan, v.gap[1]) == chosen


def test_a_scans_loose_fragment_is_dropped_and_a_hollow_objects_inner_wall_kept() -> None:
    """A rigid object is one body: a speck beside it (under 1% of the volume, as a scan leaves) is
    dropped and noted in ``mended``; a hollow ball's inner wall, a shell inside the outer one, is
    part of it (its volume the shell's, outer minus inner)."""
    ball = trimesh.creation.icosphere(3, 0.03)
    speck = trimesh.creation.icosphere(1, 0.002)
    speck.apply_translation([0.05, 0.0, 0.0])
    inner = trimesh.creation.icosphere(3, 0.025)
    inner.invert()
    with tempfile.TemporaryDirectory() as tmp:
        specked, hollow = Path(tmp) / "specked.stl", Path(tmp) / "hollow.stl"
        trimesh.util.concatenate([ball, speck]).export(specked)
        trimesh.util.concatenate([ball, inner]).export(hollow)
        a, b = MeshShape.from_file(specked), MeshShape.from_file(hollow)
        assert any("dropped 1 loose fragment" in note for note in a.mended), a.mended
        np.testing.assert_allclose(a.extents, ball.extents, atol=1e-6)  # the speck gone
        vol = b.mesh().volume
        assert vol == pytest.approx(ball.volume + inner.volume, rel=1e-6) and vol < 0.6 * ball.volume


def test_fingers_jammed_into_each_other_fail_the_run_naming_them(tmp_path: Path, monkeypatch) -> None:
    """The doughnut's tripod with its planes turned as far as the aims ask (the planner without
    its rule of keeping the fingers apart) jams the index and middle fingers into each other from
    the approach on: the contact sensors between every two fingers report it
    (``metrics.finger_force_max_n``: over 50 N; 246 N measured), and the run fails naming the pair
    and the bound; the same doughnut planned with the rule has no finger touching another."""
    import handsim.grasp.planner as planner

    mesh = trimesh.creation.torus(major_radius=0.03, minor_radius=0.015, major_sections=48, minor_sections=20)
    mesh.apply_translation([0, 0, 0.015]).export(tmp_path / "doughnut.stl")
    path = _minimal(tmp_path / "doughnut.toml", "doughnut.stl", 0.07, "friction = 0.9\nmax_pieces = 1\n"
                    "[evaluation]\nperturbation = false\n")
    kept = run_scenario(path, tmp_path / "kept", show_progress=False).summary
    assert kept["metrics"]["finger_force_max_n"] == {}, kept["metrics"]["finger_force_max_n"]
    monkeypatch.setattr(planner, "_apart", lambda sim, psi0, psi, steps=8: psi)
    outcome = run_scenario(path, tmp_path / "jammed", show_progress=False)
    s = outcome.summary
    pressed = s["metrics"]["finger_force_max_n"]
    assert pressed["index and middle"] > 50.0, pressed
    assert any(r.startswith("the index and middle fingers pressed each other with up to") and "max_finger_force" in r
               for r in s["reasons"]), s["reasons"]
    assert not s["ok"]


def test_a_fine_mesh_is_simplified_and_a_noisy_scan_that_simplifying_would_open_is_kept_whole(tmp_path: Path) -> None:
    """A mesh of more than MAX_FACES faces is simplified to MAX_FACES (quadric decimation), its
    surface closed and its volume within 1%; a noisy scan of it (0.3 mm of noise on each vertex),
    whose decimation opens its surface at every target that at least halves it, is kept whole, said
    in ``mended``, not refused: it is a sound mesh, only a finer one than planning needs."""
    from handsim.objects.shapes.mesh import MAX_FACES

    fine = trimesh.creation.icosphere(subdivisions=6, radius=0.035)  # 81,920 faces
    assert len(fine.faces) > 2 * MAX_FACES
    noisy = fine.copy()
    noisy.vertices += np.random.default_rng(0).normal(scale=3e-4, size=noisy.vertices.shape)
    fine.export(tmp_path / "fine.stl")
    noisy.export(tmp_path / "noisy.ply")
    a, b = MeshShape.from_file(tmp_path / "fine.stl"), MeshShape.from_file(tmp_path / "noisy.ply")
    simplified = a.mesh()
    assert len(simplified.faces) == MAX_FACES and simplified.is_watertight, a.mended
    assert simplified.volume == pytest.approx(fine.volume, rel=0.01)
    assert f"simplified from {len(fine.faces)} to {MAX_FACES} faces" in a.mended
    kept = b.mesh()
    assert len(kept.faces) == len(noisy.faces) and kept.is_watertight
    assert any(n.startswith(f"kept its {len(noisy.faces)} faces: simplifying opened its surface") for n in b.mended), b.mended


@pytest.mark.parametrize("engine", ["manifold3d", None])
def test_crossing_shells_are_one_body_joined_or_said_to_overlap(tmp_path: Path, monkeypatch, engine: str | None) -> None:
    """Two boxes crossing as a plus sign, written as two shells (a CAD export's): one rigid body,
    not two; with trimesh's boolean engine (manifold3d) joined into one closed surface of the
    union's volume, without it kept and the double-counted overlap said in ``mended``. A file with
    a NaN vertex loses the triangles that use it, said so, and is mended like any hole."""
    if engine is None:
        monkeypatch.setitem(sys.modules, "manifold3d", None)  # import manifold3d raises ImportError
    else:
        pytest.importorskip("manifold3d")
    a, b = trimesh.creation.box((0.05, 0.03, 0.03)), trimesh.creation.box((0.03, 0.05, 0.03))
    path = tmp_path / "plus.stl"
    trimesh.util.concatenate([a, b]).export(path)
    shape = MeshShape.from_file(path)
    union = 2 * 0.05 * 0.03 * 0.03 - 0.03**3
    if engine is None:
        assert any("2 of its shells cross" in n and "manifold3d" in n for n in shape.mended), shape.mended
        assert shape.mesh().volume == pytest.approx(union + 0.03**3, rel=1e-6)
    else:
        assert "joined its 2 crossing shells into one" in shape.mended
        assert shape.mesh().volume == pytest.approx(union, rel=1e-6) and shape.mesh().is_watertight
    text = trimesh.creation.box((0.05, 0.05, 0.05)).export(file_type="stl_ascii")
    first = text.split("vertex")[1].split("\n")[0]
    (tmp_path / "nan.stl").write_text(text.replace(first, " nan nan nan", 1))
    nan = MeshShape.from_file(tmp_path / "nan.stl")
    assert nan.mended[0].startswith("dropped 1 triangle(s) with non-finite") and "filled its holes" in nan.mended
    assert nan.mesh().volume == pytest.approx(0.05**3, rel=1e-6)


@pytest.mark.parametrize("scenario", ["objects/apple.toml", "objects/tennis_ball.toml", "power_grasp_cylinder.toml",
                                      "tripod_sphere.toml"])
def test_open_fingertips_descend_a_clearance_beside_the_perceived_object_or_above_it(scenario: str) -> None:
    """The hand descends onto the grasp with its fingers open: each open fingertip, at the planned
    palm pose, is either beside the perceived object by at least the pre-contact clearance
    (``[grasp] clearance``, at least half a pad) in its finger's plane, or above it, so that an
    object less than the clearance from where it was perceived meets no open finger in the descent.
    (Computed here from the plan, the model's plane frames and the object's sections.)"""
    from handsim.grasp import GraspVariant
    from handsim.grasp.planner import horizontal

    v = GraspVariant(load_scenario(ROOT / "scenarios" / scenario))
    assert v.plan.approach.name == "top"
    sim, obj, clearance = v.sim, v.perceived, v.config.grasp.clearance
    origins, rots = sim.plane_frames()  # the planned plane angles, the palm at its start
    origins = origins + (np.asarray(v.plan.palm) - sim.data.xpos[sim.hand.palm_body])  # at the planned palm
    for name, fp in v.plan.fingers.items():
        k = sim.finger_names.index(name)
        finger, r_tip = sim.fingers[k], float(sim.hand.tip_radius[k])
        tip = origins[k] + rots[k] @ finger.tip(np.asarray(fp.theta_open)[None])[0]
        u = horizontal(rots[k])
        section = obj.section(origins[k], u)
        assert section is not None
        s, z = float(tip @ u), float(tip[2])
        side = 1.0 if float(origins[k] @ u) > section.centre[0] else -1.0
        beside = side * (s - section.centre[0]) - section.half_width
        above = z - r_tip - section.top
        assert beside >= max(0.5 * r_tip, clearance) - 1e-9 or above >= 0.0, (name, beside, above)


def test_a_first_decomposition_says_on_a_terminal_what_runs_and_for_how_long() -> None:
    """CoACD can take a minute on a first run: on a terminal a status line names the mesh and the
    seconds so far, cleared when it ends (on a pipe or a log: nothing, as the progress line)."""
    import io

    from handsim.objects.decompose import interruptible_coacd

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    a, b = trimesh.creation.box((0.04, 0.01, 0.01)), trimesh.creation.box((0.01, 0.04, 0.01))
    b.apply_translation([0.015, 0.015, 0.0])
    ell = trimesh.boolean.union([a, b])  # an L: concave, two pieces
    args = (np.asarray(ell.vertices, dtype=float), np.asarray(ell.faces, dtype=np.int64), 8)
    tty, pipe = Terminal(), io.StringIO()
    assert len(interruptible_coacd(*args, label="mesh 'ell.stl'", stream=tty)) >= 2
    interruptible_coacd(*args, label="mesh 'ell.stl'", stream=pipe)
    shown = tty.getvalue()
    assert "mesh 'ell.stl': decomposing into convex pieces with CoACD, once (cached after): 0 s" in shown
    assert shown.endswith("\r") and shown.rsplit("\r", 2)[-2].strip() == ""  # cleared at the end
    assert pipe.getvalue() == ""


def test_the_schemas_grasp_types_are_the_planners() -> None:
    """``[grasp] type`` allows "auto" and exactly the grasps the planner knows how many pressing
    fingers of (``planner.GRASP_TYPES``): the schema restates the names (it cannot import the
    planner, whose package imports the schema back), so they are held equal here."""
    import dataclasses

    from handsim.grasp.planner import GRASP_TYPES
    from handsim.tasks.schemas import GraspTable

    check = next(f for f in dataclasses.fields(GraspTable) if f.name == "type").metadata["schema"].check
    assert check.allowed == "one of " + ", ".join(repr(c) for c in ("auto", *GRASP_TYPES))


def test_fingers_turned_towards_an_objects_centre_turn_no_farther_than_keeps_them_apart(tmp_path: Path) -> None:
    """A doughnut lying (9 cm across, 3 cm thick) is taken by a tripod whose middle and ring
    fingers turn their planes towards its centre, the idle index and little fingers with them:
    every one of them at its joint's limit, the index's and middle's proximal links (knuckles at
    different depths) would overlap by about a millimetre with the fingers straight, as they
    approach, and jam (100 N between them in the run); the planner turns them only as far as
    keeps every two fingers' links apart (``HandModel.finger_gap`` ≥ 0), and still turns them."""
    mesh = trimesh.creation.torus(major_radius=0.03, minor_radius=0.015, major_sections=48, minor_sections=20)
    mesh.apply_translation([0, 0, 0.015]).export(tmp_path / "doughnut.stl")
    # planned on its mesh; collided as its hull (max_pieces = 1: no decomposition, which planning does not read)
    v = GraspVariant(load_scenario(_minimal(tmp_path / "doughnut.toml", "doughnut.stl", 0.07,
                                            "friction = 0.9\nmax_pieces = 1\n")))
    assert v.perceived.shape.collision[1] == "convex hull (max_pieces = 1)"  # one piece asked for: no CoACD
    hand, m = v.sim.hand, v.sim.model
    psi = np.asarray(v.plan.plane_angles, dtype=float)
    turning = [k for k in range(len(hand)) if hand.plane_joints[k] >= 0 and hand.finger_names[k] != "thumb"]
    d = mujoco.MjData(m)

    def gap(angles: np.ndarray) -> float:
        d.qpos[:] = m.qpos0
        d.qpos[m.jnt_qposadr[hand.plane_joints[turning]]] = angles[turning]
        mujoco.mj_kinematics(m, d)
        return hand.finger_gap(m, d)

    assert gap(psi) >= 0.0, psi
    assert min(abs(psi[k]) for k in turning) > 0.1 and len({np.sign(psi[k]) for k in turning}) == 1, psi
    at_limit = psi.copy()
    for k in turning:
        at_limit[k] = hand.plane_limits[k, 0] if psi[k] < 0 else hand.plane_limits[k, 1]
    assert gap(at_limit) < -5e-4, at_limit  # what the aims asked for: overlapping


def test_a_frictionless_mesh_is_refused_saying_friction_not_its_pose(tmp_path: Path) -> None:
    """A faceted ball with friction 0 slides off the facet it settles on: the rest check refuses
    it, and says that friction, not its pose, is what is missing (``rest = "stable"`` would not
    help)."""
    trimesh.creation.icosphere(3, 0.02).apply_translation([0, 0, 0.02]).export(tmp_path / "ball.stl")
    with pytest.raises(ScenarioError) as err:
        GraspVariant(load_scenario(_minimal(tmp_path / "ball.toml", "ball.stl", 0.01, "friction = 0.0\n")))
    text = str(err.value)
    assert "does not rest on the table" in text and "with friction = 0 nothing holds it still" in text, text
    assert 'rest = "stable"' not in text and "\n" not in text


@pytest.mark.parametrize("yaw", [0.0, 0.6, 1.4, 2.2, 3.0])
def test_the_approach_follows_the_object_whatever_way_it_is_turned_on_the_table(yaw: float) -> None:
    """A ball is as tall as it is wide: from above first, however it is turned (its facets made
    its turned footprint a tenth of a millimetre narrower than its height at 1.4 rad, and it was
    taken from the side and lost); a can standing is taken from the side first; a marker lying
    turned is faced along its own footprint axes (its first top approach across it, within the
    axes' quarter-degree search), not along the nearest of the fixed directions; a mug is taken
    from the side with its handle straight back from the palm (the direction of its centre of
    mass from its footprint's centre), where it lay 8–11° off it at these turns (and turned 17° in a push)."""
    from handsim.grasp.approach import approaches

    def obj(name: str) -> GraspObject:
        return GraspObject(MeshShape.from_file(OBJECTS / f"{name}.stl"), 0.1, 0.8, (0.0, 0.0), yaw=yaw)

    assert approaches(obj("tennis_ball"), "auto")[0].name == "top"
    assert approaches(obj("can"), "auto")[0].name == "side"
    first = approaches(obj("marker"), "top")[0]
    off = (first.yaw - yaw) % (np.pi / 2)
    assert min(off, np.pi / 2 - off) <= np.radians(0.25), (first.yaw, yaw)
    mug = obj("mug")
    side = approaches(mug, "side")[0]
    # its footprint's centre lies off its centre of mass towards the handle (the handle widens the footprint)
    handle = mug.centre[:2] - mug.com[:2]
    back = -side.away[:2]
    assert np.degrees(np.arccos(back @ handle / np.linalg.norm(handle))) <= 1e-6, (side.yaw, yaw)  # straight back


def test_every_unseen_object_is_one_closed_solid_on_the_table_with_a_name_of_its_own() -> None:
    """tools.unseen's sets (never shipped, built at run time): each a watertight solid of
    positive volume (a scan, ``*_scan``, is an open surface the loader caps) whose lowest point is
    on the table top (z = 0, as a file given with rest = "file" stands), within the sizes a mesh
    may have (5 mm to 0.5 m), its mass properties a rigid body's (``check_solid``), each name once
    (their outputs share a directory)."""
    from handsim.objects.shapes.mesh import check_solid
    from tools.unseen import SETS

    names = [obj.name for _, objects in SETS for obj in objects]
    assert len(names) == len(set(names)), names
    for _, objects in SETS:
        for obj in objects:
            mesh = obj.build()
            if obj.name.endswith("_scan"):
                assert not mesh.is_watertight, obj.name
                with tempfile.TemporaryDirectory() as tmp:
                    mesh.export(Path(tmp) / "scan.stl")
                    shape = MeshShape.from_file(Path(tmp) / "scan.stl")
                    assert any(m.startswith("capped") for m in shape.mended), (obj.name, shape.mended)
                    mesh = shape.build_mesh()  # in the file's frame
            assert mesh.is_watertight and mesh.volume > 0, obj.name
            check_solid(mesh, obj.name)
            assert abs(mesh.bounds[0][2]) < 1e-9, (obj.name, mesh.bounds[0][2])
            assert 0.005 <= mesh.extents.max() <= 0.5, (obj.name, mesh.extents)
            assert obj.mass > 0 and obj.friction > 0, obj.name


def test_no_finger_is_set_on_a_part_narrower_than_its_pad_so_a_wine_glass_is_held_by_its_bowl(tmp_path: Path) -> None:
    """A wine glass (tools.unseen: an 8 mm stem under a 7.6 cm bowl) taken from the side: the torque
    balance puts the grasp where its centre of mass is, the ring's and little's planes across the
    stem; the palm shifts up the glass until every finger's plane cuts a part at least as wide as
    its pad, and the glass, enveloped by its bowl, is held through the perturbation test."""
    from tools.unseen import wine_glass

    wine_glass().export(tmp_path / "wine.stl")
    # CoACD's pieces of the glass, computed once (12 s) and read from beside the mesh, as a shipped
    # object's are; regenerate with ``python -m tests.data.regenerate`` when the glass changes
    shutil.copy(DATA / "wine.stl.pieces.npz", tmp_path / "wine.stl.pieces.npz")
    scenario = load_scenario(_minimal(tmp_path / "wine.toml", "wine.stl", 0.18, "friction = 0.6\n"))
    v = GraspVariant(scenario)
    pads = dict(zip(v.sim.finger_names, v.sim.hand.tip_radius))
    assert len(v.plan.fingers) == 5
    for f, fp in v.plan.fingers.items():  # the glass stands at the origin: a contact's distance from its axis
        assert np.hypot(*fp.contact_world[:2]) >= pads[f], (f, fp.contact_world)
    s = run_scenario(scenario, tmp_path / "out", show_progress=False).summary
    assert "cached beside the mesh" in s["object"]["collision"], ("tests/data/wine.stl.pieces.npz is stale: "
                                                                   "python -m tests.data.regenerate", s["object"]["collision"])
    assert s["ok"], s["reasons"]


def test_a_thing_too_flat_for_the_pads_is_refused_with_its_height_and_the_lowest_side_a_pad_touches(tmp_path: Path) -> None:
    """A domino, 5 × 2.5 × 1 cm, lying flat: no placement keeps every pad 3 mm above the table, and
    the refusal says why in numbers a user can act on: how tall it stands, where its middle is, and
    how low on a vertical side the smallest pad of the fingers it names (radii read from the model)
    can touch."""
    from handsim.physics.simulation import Simulation

    box = trimesh.creation.box((0.05, 0.025, 0.01))
    box.apply_translation([0.0, 0.0, 0.005])
    box.export(tmp_path / "domino.stl")
    hand = Simulation(ROOT / "models/hand/scene_grasp.xml").hand
    with pytest.raises(ScenarioError) as err:
        GraspVariant(load_scenario(_minimal(tmp_path / "domino.toml", "domino.stl", 0.015)))
    message = str(err.value)
    named = re.search(r"no palm placement lets ([a-z, ]+) grasp it", message)
    assert named, message
    radius = dict(zip(hand.finger_names, hand.tip_radius))
    pad = float(min(radius[f] for f in named.group(1).split(", ")))
    assert "its contacts lie too low: a fingertip would come within 3 mm of the table" in message, message
    assert (f"(it stands 10 mm tall, its middle 5 mm up; a pad of {pad * 1e3:.1f} mm radius kept 3 mm above the table "
            f"touches a vertical side no lower than {(pad + 0.003) * 1e3:.0f} mm up)") in message, message
    assert "\n" not in message


def _unseen(name: str, tmp_path: Path) -> Path:
    """One of ``tools.unseen``'s objects written beside a minimal scenario of it (its mass and friction)."""
    from tools.unseen import SETS

    obj = next(o for _, objects in SETS for o in objects if o.name == name)
    obj.build().export(tmp_path / f"{name}.stl")
    return _minimal(tmp_path / f"{name}.toml", f"{name}.stl", obj.mass, f"friction = {obj.friction}\n")


def test_a_pad_that_would_land_over_a_low_objects_top_edge_is_squeezed_onto_its_touch_first(tmp_path: Path) -> None:
    """A power bank lying flat (9 × 6 × 2.2 cm, 200 g, μ 0.5; ``tools.unseen``'s): its thumb's
    straight squeeze line, the compliance-weighted press beyond its touch, meets the bank 5.5 mm
    above its touch, the pad's centre within its radius of the top, and in the run its pad met the
    rounded top edge 5.8 mm above its planned contact, facing 11° up, and pressed the bank down out
    of the grip as the lift began. Squeezed onto its touch first (by the squeeze's middle, then
    pressing), it meets the bank's flat side (2.7 mm above its planned contact: the pad lags its
    target, which by then presses in and up), the fingers within 1 mm of theirs, and holds it through the perturbation
    test. The box of the shipped grasp (6 cm tall) keeps every straight line."""
    from tools.landing import run_landings

    path = _unseen("power_bank", tmp_path)
    v = GraspVariant(load_scenario(path))
    through = {f for f, fp in v.plan.fingers.items() if fp.touch_first is not None}
    assert "thumb" in through, through
    thumb = v.active.index("thumb")
    squeeze = next(paths for phase, _, paths in v.schedule if phase.name == "squeeze")  # (T, A, 2), s = 1/T .. 1
    assert len(squeeze) % 2 == 0, len(squeeze)  # the default 0.4 s at 100 Hz: its middle a tick of its own
    np.testing.assert_allclose(squeeze[len(squeeze) // 2 - 1, thumb], v.plan.fingers["thumb"].touch_first, atol=1e-12)
    np.testing.assert_allclose(squeeze[-1, thumb], v.plan.fingers["thumb"].squeeze, atol=1e-12)
    ok, first = run_landings(path, tmp_path / "run")
    assert ok
    dz, facing = first["thumb"]  # above its planned contact [m], the surface's elevation there [°]
    flat_top = 0.022 - 0.005  # the bank's side is flat up to its 5 mm rounded edge
    assert v.plan.fingers["thumb"].contact_world[2] + dz < flat_top and abs(facing) <= 1.0, first  # 5.8 mm, 11° before
    assert all(abs(dz) <= 1e-3 for f, (dz, _) in first.items() if f != "thumb"), first
    box = GraspVariant(load_scenario(ROOT / "scenarios" / "box_grasp.toml"))
    assert all(fp.touch_first is None for fp in box.plan.fingers.values())


def test_the_fingers_squeeze_lines_pass_through_their_touch_and_the_thumbs_above_it() -> None:
    """``tools.landing`` on the shipped grasps from above: each pressing finger's straight squeeze
    line (its compliance-weighted press nearly along the way its pad comes in) meets the object
    within 1 mm of its planned touch (measured: at most 0.47 mm, the enveloping grasp's middle);
    the thumb's, whose press points 30-50° off its approach, 1-8 mm above it (measured 1.7-7.0 mm;
    docs/objects.md, "Where the pads land"), the offset the squeeze onto the touch
    (``planner._over_the_top``) answers where it would take the pad over a low object's top edge."""
    from tools.landing import landings

    for name in ("power_grasp_cylinder", "envelop_cylinder", "pinch_sphere", "box_grasp", "tripod_sphere"):
        got = landings(ROOT / "scenarios" / f"{name}.toml")
        assert not isinstance(got, str), (name, got)
        _, fingers = got
        assert set(fingers) >= {"thumb", "index"}, (name, fingers)
        for f, (dz, _, _) in fingers.items():
            if f == "thumb":
                assert 1e-3 <= dz <= 8e-3, (name, f, dz)
            else:
                assert abs(dz) <= 1e-3, (name, f, dz)
