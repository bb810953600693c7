"""An object a user brings: a mesh file (any format trimesh reads: STL, OBJ, PLY, OFF, GLB/GLTF).

``[object] shape = "mesh"``, ``mesh = "FILE"`` (relative to the scenario file), ``scale`` (the
file's units to metres), ``rest`` ("file": as the file stands, +z up, or +y for glTF, whose own up
that is; "stable": its most probable
stable pose, trimesh's ``compute_stable_poses``; "auto", the default: as the file stands where it
rests so, else stable, which the grasp variant decides by letting it stand). The mesh is checked and, where it can be, mended
(vertices merged, holes filled, faces wound outward: said in the summary); a mesh of more faces
than ``MAX_FACES`` is simplified (quadric decimation, said too; kept whole where that would open its
surface). It collides as its convex hull when the hull keeps within ``[success] max_penetration``
of its surface or one piece is asked for, else as CoACD's convex pieces
(``handsim.objects.decompose``); it is drawn as the original mesh.
"""

from __future__ import annotations

import functools
import hashlib
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from handsim.errors import ScenarioError
from handsim.objects.shapes.base import Shape, set_inertia

if TYPE_CHECKING:
    import mujoco
    import trimesh

__all__ = ["MeshShape", "MAX_FACES", "LOADABLE", "POSE_TIE", "stable_pose", "most_probable", "least_tilt", "check_solid"]

MAX_FACES = 20_000  # more is simplified to this: a grasp's contacts need no more, and planning stays under a second
#: Formats whose own up axis is +y: glTF's (the glTF 2.0 specification, "Coordinate System and Units": +Y is up),
#: as Blender and the Objaverse's files write it; trimesh reads their coordinates as stored, so an upright bottle
#: would lie. Turned by +90° about x: +y to +z, +z to -y (as Genesis imports glTF, its pull request 2237).
Y_UP = (".glb", ".gltf")
Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
LOADABLE = (".stl", ".obj", ".ply", ".off", ".glb", ".gltf", ".dae", ".3mf")  # trimesh reads (.dae, .3mf: with pycollada, lxml)
# a mesh smaller than this across (in every direction) or larger (in any) is not an object for a hand [m]
SMALLEST, LARGEST = 0.005, 0.5


FRAGMENT = 0.01  # a separate part with less than this fraction of the volume is a loose fragment (a scan's speck)
APART = 1e-4  # [m] parts whose hulls are further apart than this are separate bodies


def _cap_holes(mesh: trimesh.Trimesh) -> int:
    """Close each loop of ``mesh``'s open edges (a scan's open base, a cut) with a fan of triangles
    from the loop's centroid, wound against the faces it borders (so that the winding stays
    consistent); in place. Returns how many loops were capped (0 where an edge is shared by more
    than two faces: not a surface with holes, left as it is)."""
    faces = np.asarray(mesh.faces)
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    undirected = np.sort(directed, axis=1)
    _, inverse, counts = np.unique(undirected, axis=0, return_inverse=True, return_counts=True)
    if (counts > 2).any():
        return 0
    open_edges = directed[counts[inverse.ravel()] == 1]  # (E, 2) a -> b as its face has it
    if not len(open_edges):
        return 0
    # the loops: connected components of the open edges (union-find over their vertices)
    parent = {int(v): int(v) for v in np.unique(open_edges)}

    def root(v: int) -> int:
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for a, b in open_edges.tolist():
        parent[root(a)] = root(b)
    loops: dict[int, list[int]] = {}
    for e, a in enumerate(open_edges[:, 0].tolist()):
        loops.setdefault(root(a), []).append(e)
    vertices = np.asarray(mesh.vertices, dtype=float)
    new_vertices, new_faces = [], []
    for k, edges in enumerate(loops.values()):
        ring = np.unique(open_edges[edges])
        centre = len(vertices) + k
        new_vertices.append(vertices[ring].mean(axis=0))
        new_faces += [[b, a, centre] for a, b in open_edges[edges].tolist()]
    mesh.vertices = np.concatenate([vertices, np.asarray(new_vertices)])
    mesh.faces = np.concatenate([faces, np.asarray(new_faces, dtype=faces.dtype)])
    return len(loops)


def _simplified(mesh: trimesh.Trimesh, where: str, notes: list[str]) -> trimesh.Trimesh:
    """``mesh`` (more than ``MAX_FACES`` faces) simplified by quadric decimation to ``MAX_FACES``,
    or, where that opens its surface (a scan's noisy surface decimates into a few edges of one face
    or of three), to twice as many, four times, ... while that at least halves it; kept whole where
    every one opens it (planning then takes longer: 82k faces about 3 s). Said in ``notes``."""
    n = len(mesh.faces)
    target = MAX_FACES
    while target == MAX_FACES or 2 * target <= n:
        try:
            out = mesh.simplify_quadric_decimation(face_count=target)
        except (ImportError, ModuleNotFoundError):
            raise ScenarioError(f"{where} has {n} faces, more than {MAX_FACES}: simplify it, or pip install "
                                "fast-simplification (handsim then simplifies it)") from None
        out.merge_vertices()
        if out.is_watertight and out.is_winding_consistent and out.volume > 0:
            notes.append(f"simplified from {n} to {len(out.faces)} faces")
            return out
        target *= 2
    notes.append(f"kept its {n} faces: simplifying opened its surface (planning takes longer)")
    return mesh


def _hull_gaps(main: trimesh.Trimesh, parts: list[trimesh.Trimesh]) -> list[float]:
    """The signed distance between the convex hull of ``main`` and each part's [m] (MuJoCo's
    ``mj_geomDistance`` on the two as mesh geoms; negative where they overlap: crossing shells,
    one inside the other)."""
    import mujoco

    spec = mujoco.MjSpec()
    for k, m in enumerate([main, *parts]):
        spec.add_mesh(name=f"part{k}", uservert=np.asarray(m.vertices, dtype=float).ravel().tolist())
        body = spec.worldbody.add_body(name=f"body{k}")
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"part{k}", contype=0, conaffinity=0)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return [float(mujoco.mj_geomDistance(model, data, 0, k, 1.0, None)) for k in range(1, len(parts) + 1)]


SHEET_SAMPLES = 256  # vertices of an open sheet tested for lying inside the closed parts (all, where it has fewer)


def winding_numbers(tris: np.ndarray, points: np.ndarray, budget: int = 2_000_000) -> np.ndarray:
    """(P,) The winding number of a closed surface (T, 3, 3) about each point (P, 3): 1 inside, 0
    outside (the sum of its triangles' signed solid angles over 4π, Van Oosterom & Strackee, IEEE
    Trans. Biomed. Eng. 30 (1983) 125–126), with no spatial index (trimesh's ``contains`` needs rtree)."""
    out = np.empty(len(points))
    chunk = max(1, budget // max(1, len(tris)))  # points a pass: about ``budget`` point-triangle pairs (150 MB)
    for i in range(0, len(points), chunk):
        d = tris[None] - points[i:i + chunk, None, None]  # (c, T, 3, 3): each corner from each point
        a, b, c = d[..., 0, :], d[..., 1, :], d[..., 2, :]
        la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
        det = np.einsum("ptk,ptk->pt", a, np.cross(b, c))
        den = la * lb * lc + np.einsum("ptk,ptk->pt", a, b) * lc + np.einsum("ptk,ptk->pt", b, c) * la \
            + np.einsum("ptk,ptk->pt", c, a) * lb
        out[i:i + chunk] = 2.0 * np.arctan2(det, den).sum(axis=1) / (4.0 * np.pi)
    return out


def _without_inner_sheets(mesh: trimesh.Trimesh) -> tuple[trimesh.Trimesh, int]:
    """The mesh without its open parts that lie wholly inside its closed ones (a CAD export's
    leftover partition, a scan's inner faces: the surface a hand touches is the closed parts'), and
    how many it dropped; unchanged where no open part lies wholly inside (it is refused or filled)."""
    import trimesh

    parts = mesh.split(only_watertight=False)
    closed = [p for p in parts if p.is_watertight and p.volume > 0]
    sheets = [p for p in parts if not p.is_watertight]
    if not closed or not sheets:
        return mesh, 0
    tris = np.concatenate([np.asarray(p.triangles) for p in closed])
    lo, hi = tris.reshape(-1, 3).min(axis=0), tris.reshape(-1, 3).max(axis=0)

    def inside(sheet: trimesh.Trimesh) -> bool:
        v = np.asarray(sheet.vertices)
        if (v < lo).any() or (v > hi).any():
            return False  # reaches out of the closed parts' bounds
        v = v[np.linspace(0, len(v) - 1, min(len(v), SHEET_SAMPLES)).astype(int)]  # a connected sheet: its spread
        return bool((winding_numbers(tris, v) > 0.5).all())

    inner = [q for q in sheets if inside(q)]
    if not inner:
        return mesh, 0
    kept = [p for p in parts if not any(p is q for q in inner)]
    joined = trimesh.util.concatenate(kept)
    assert isinstance(joined, trimesh.Trimesh)
    return joined, len(inner)


def _one_body(mesh: trimesh.Trimesh, where: str, notes: list[str]) -> trimesh.Trimesh:
    """The mesh as one rigid body: its loose fragments (separate closed parts of less than
    ``FRAGMENT`` of the volume, a scan's specks) dropped, noted; refused if two or more parts of
    real volume lie apart (their hulls more than ``APART`` from each other), which no rigid body
    does; parts that cross or touch (a CAD export's overlapping shells) or nest (a hollow
    object's inner wall) are one body."""
    import trimesh

    parts = mesh.split(only_watertight=False)
    if len(parts) < 2:
        return mesh
    total = sum(abs(p.volume) for p in parts)
    kept = [p for p in parts if abs(p.volume) >= FRAGMENT * total]
    largest = max(kept, key=lambda p: abs(p.volume))
    others = [p for p in kept if p is not largest]
    gaps = _hull_gaps(largest, others)
    apart = [p for p, gap in zip(others, gaps) if gap > APART]
    if apart:
        vols = sorted((abs(p.volume) / total for p in [largest, *apart]), reverse=True)
        raise ScenarioError(f"{where} is {len(apart) + 1} separate parts (of {', '.join(f'{100 * v:.0f}%' for v in vols)} "
                            "of its volume), which no rigid object is: give one object per file, or join them")
    if len(kept) < len(parts):
        notes.append(f"dropped {len(parts) - len(kept)} loose fragment(s) under {100 * FRAGMENT:g}% of its volume")
        joined = trimesh.util.concatenate(kept)
        assert isinstance(joined, trimesh.Trimesh)
        mesh = joined
    crossing = [p for p, gap in zip(others, gaps) if gap < -APART and p.volume > 0]  # not an inner wall (wound inward)
    if crossing:
        try:
            import manifold3d  # noqa: F401 - trimesh's boolean engine, optional
        except ImportError:
            notes.append(f"{len(crossing) + 1} of its shells cross: where they overlap its volume counts twice in its "
                         "centre of mass and inertia (pip install manifold3d to join them)")
        else:
            union = trimesh.boolean.union([largest, *crossing], engine="manifold")
            rest = [p for p in kept if p is not largest and not any(p is c for c in crossing)]
            joined = trimesh.util.concatenate([union, *rest]) if rest else union
            assert isinstance(joined, trimesh.Trimesh)
            mesh = joined
            notes.append(f"joined its {len(crossing) + 1} crossing shells into one")
    return mesh


def check_solid(mesh: trimesh.Trimesh, where: str) -> None:
    """Refuse a closed surface that passes through itself: the volume it encloses is not a solid's
    (a region wound twice counts twice, one wound inside out counts negative), and the mass
    properties it gives are not a rigid body's. Two facts of every solid tell it, whatever its
    shape: its centre of mass lies within its bounds (a mean of its points), and its principal
    moments of inertia are positive and each at most the sum of the other two (I₁ + I₂ ≥ I₃, an
    equality only for a flat body). A light bulb whose profile doubled back through its globe had
    its centre of mass 11 mm beyond its end and negative moments; MuJoCo refused the model."""
    lo, hi = mesh.bounds
    tol = 1e-3 * float(np.max(hi - lo))
    com = np.asarray(mesh.center_mass, dtype=float)
    moments = np.linalg.eigvalsh(np.asarray(mesh.moment_inertia, dtype=float))  # ascending, at density 1
    inside = bool(np.all(com >= lo - tol) and np.all(com <= hi + tol))
    rigid = bool(moments[0] > 0 and moments[0] + moments[1] >= moments[2] * (1 - 1e-6))
    if not (inside and rigid):
        why = (f"its centre of mass {np.round(com, 4).tolist()} m lies outside its bounds" if not inside
               else f"its principal moments of inertia {np.array2string(moments, precision=3)} are not a solid's")
        raise ScenarioError(f"{where} passes through itself: {why}, so the volume it encloses is not a solid's; "
                            "give a surface that does not intersect itself (e.g. in Blender: 3D-Print toolbox, "
                            "Intersect Faces, then Make Manifold)")


# trimesh rates a symmetric object's equivalent poses (a polygonal handle's facets, a ball's
# faces) equally up to its arithmetic's noise: up to 2.3e-6 apart relative to the largest over the
# library and the unseen sets, where poses that differ differ by 1.6e-3 or more. Taking the
# largest left the choice among equals to that noise: another build of the same libraries turned
# the screwdriver onto another facet of its handle than its shipped pieces were made for.
POSE_TIE = 1e-4  # relative: probabilities this close are the same pose's


def _down(transform: np.ndarray) -> np.ndarray:
    """The direction, in the file's frame, that a stable pose turns straight down (unit)."""
    return np.asarray(transform, dtype=float)[:3, :3].T @ np.array([0.0, 0.0, -1.0])


def most_probable(transforms: np.ndarray, probabilities: np.ndarray) -> int:
    """The index of the stable pose to rest in: of those within ``POSE_TIE`` of the most probable
    (equally probable but for trimesh's rounding), the one tilted least from the file's own
    orientation (the file's pose as a hint), then the one whose downward direction comes first in
    lexicographic order, both compared rounded, so that no difference of rounding decides."""
    p = np.asarray(probabilities, dtype=float)
    tied = np.flatnonzero(p >= p.max() * (1.0 - POSE_TIE))
    downs = [_down(transforms[k]) for k in tied]
    keys = [(round(float(np.arccos(np.clip(-d[2], -1.0, 1.0))), 6), tuple(np.round(d, 6).tolist())) for d in downs]
    return int(tied[min(range(len(tied)), key=keys.__getitem__)])


def least_tilt(mesh: trimesh.Trimesh, transform: np.ndarray) -> np.ndarray:
    """The stable pose ``transform`` rests ``mesh`` in, as the least rotation that turns its
    downward direction down (trimesh's transforms add a turn about the vertical of their own
    making: the object's yaw stays the file's, as ``[object] yaw`` turns it), lowered onto z = 0."""
    return _turned_down(mesh, _down(transform))


# trimesh's stable poses are its hull's facets on which the centre of mass stands; on a finely
# faceted rounded hull (a scan of a potato, a revolved avocado: thousands of facets) the most
# probable can be a facet a fraction of a degree wide on a slope that keeps falling: left alone on
# the table the object rolled 15.6° and 7.2 mm off it. From that facet the object is let down the
# slope as it rocks when a person puts it down: tilted step by step while a tilt lowers its centre
# of mass, from SETTLE_STEP (twice the rest check's nudge, REST_NUDGE in handsim.grasp.variant: a
# well narrower than that is a balance, not a rest) down to SETTLE_END. On a facet that bears it
# (a box's face, a handle's flat) no tilt lowers it and the pose is trimesh's to the bit.
SETTLE_STEP, SETTLE_END = np.radians(2.0), np.radians(0.01)
SETTLE_DIRECTIONS = 8  # tilt axes in the horizontal plane, evenly spaced


def settled_down(mesh: trimesh.Trimesh, down: np.ndarray) -> np.ndarray:
    """The downward direction (unit, in ``mesh``'s frame) in which ``mesh`` comes to rest when put
    down with ``down`` pointing down and let rock: the local minimum of its centre of mass's height
    above its lowest point, descended from ``down`` over tilts (``SETTLE_STEP`` comment)."""
    hull = np.asarray(mesh.convex_hull.vertices, dtype=float) - np.asarray(mesh.center_mass, dtype=float)
    d = np.asarray(down, dtype=float)  # unit already (``_down``): kept to the bit where no tilt lowers it

    def height(u: np.ndarray) -> float:  # the centre of mass above the lowest point, u pointing down
        return float((hull @ u).max())

    h, step = height(d), float(SETTLE_STEP)
    while step >= SETTLE_END:
        e1 = np.cross(d, [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(d, e1)
        best = None
        for k in range(SETTLE_DIRECTIONS):
            a = 2 * np.pi * k / SETTLE_DIRECTIONS
            u = np.cos(step) * d + np.sin(step) * (np.cos(a) * e1 + np.sin(a) * e2)
            hu = height(u)
            if hu < h - 1e-12 and (best is None or hu < best[0]):
                best = (hu, u)
        if best is None:
            step /= 2
        else:
            h, d = best[0], best[1] / np.linalg.norm(best[1])
    return d


def _turned_down(mesh: trimesh.Trimesh, d: np.ndarray) -> np.ndarray:
    """The least rotation turning ``d`` (in the file's frame) straight down, lowered onto z = 0."""
    down = np.array([0.0, 0.0, -1.0])
    axis, c = np.cross(d, down), float(np.clip(d @ down, -1.0, 1.0))
    s = float(np.linalg.norm(axis))
    if s < 1e-12:  # down already, or straight up: no turn, or half a turn about x
        rot = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        k = axis / s
        kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        rot = np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)
    pose = np.eye(4)
    pose[:3, :3] = rot
    pose[2, 3] = -float((np.asarray(mesh.vertices) @ rot.T)[:, 2].min())
    return pose


def stable_pose(mesh: trimesh.Trimesh) -> tuple[np.ndarray, float, float] | None:
    """trimesh's most probable stable pose of ``mesh`` (its 4×4 transform, probability, and the
    angle [rad] ``settled_down`` let it down from trimesh's facet; None: none found; among equally
    probable ones, ``most_probable``'s, let down its slope by ``settled_down`` and turned by
    ``least_tilt``), cached on disk beside the decompositions (``decompose.cache_dir()``), keyed
    by the mesh's vertices and faces and trimesh's version: trimesh takes seconds on a hull of
    thousands of faces (the egg's 5,888: 5 s), and every variant of a sweep makes its shape anew."""
    import trimesh

    from handsim.objects.decompose import cache_dir, mesh_key, write_npz

    key = mesh_key(mesh, f"compute_stable_poses n_samples=1 trimesh {trimesh.__version__} tie {POSE_TIE} least tilt"
                         f" settled {SETTLE_STEP:.6g} {SETTLE_END:.6g} {SETTLE_DIRECTIONS}")
    path = cache_dir() / "poses" / f"{key}.npz"
    try:
        with np.load(path) as data:
            if str(data["key"]) == key:
                return np.asarray(data["pose"], dtype=float), float(data["probability"]), float(data["settled"])
    except (OSError, KeyError, ValueError):
        pass  # not cached, or a damaged file: computed again
    transforms, probabilities = trimesh.poses.compute_stable_poses(mesh, n_samples=1)
    if not len(transforms):
        return None
    k = most_probable(transforms, probabilities)
    d0 = _down(transforms[k])
    d = settled_down(mesh, d0)
    pose, probability = _turned_down(mesh, d), float(probabilities[k])
    settled = float(np.arccos(np.clip(d @ d0, -1.0, 1.0)))
    try:
        write_npz(path, {"key": np.array(key), "pose": pose, "probability": np.array(probability),
                         "settled": np.array(settled)})
    except OSError:
        pass  # a cache that cannot be written: computed again next time
    return pose, probability, settled


@dataclass(frozen=True)
class MeshShape(Shape):
    """A mesh from a file, scaled, resting as the file has it or in its most stable pose."""

    path: str
    digest: str  # of the file's bytes: a changed file is another shape (the plan cache, the decomposition)
    scale: float = 1.0
    rest: str = "file"
    max_pieces: int = 32
    hull_tolerance: float = 0.002  # [m] the hull may stand this far from the surface and still be collided as

    name = "mesh"
    size_doc = "(not used: the mesh file's own size, times scale)"
    size_names = ()

    @classmethod
    def from_file(cls, path: Path, scale: float = 1.0, rest: str = "file", max_pieces: int = 32,
                  hull_tolerance: float = 0.002) -> MeshShape:
        """Read and check a mesh file (``ScenarioError`` naming what is wrong and what is allowed)."""
        if path.is_dir():
            raise ScenarioError(f"mesh {str(path)!r} is a directory; give a mesh file ({', '.join(LOADABLE)})")
        if not path.is_file():
            raise ScenarioError(f"mesh {str(path)!r} does not exist (a path relative to the scenario file)")
        if path.suffix.lower() not in LOADABLE:
            raise ScenarioError(f"mesh {str(path)!r}: {path.suffix or 'no extension'} is not a mesh format trimesh "
                                f"reads; allowed: {', '.join(LOADABLE)}")
        if not scale > 0:
            raise ScenarioError(f"[object] scale must be > 0 (the file's units to metres), got {scale}")
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise ScenarioError(f"mesh {str(path)!r} cannot be read: {exc.strerror}") from exc
        shape = cls(str(path), hashlib.sha256(data).hexdigest()[:16], float(scale), rest, max_pieces, hull_tolerance)
        shape.mended  # noqa: B018 - read and check it now: a bad file is refused here, in one line
        return shape

    # -- the mesh ---------------------------------------------------------------------------------
    @functools.cached_property
    def _loaded(self) -> tuple[trimesh.Trimesh, tuple[str, ...], np.ndarray]:
        import trimesh

        where = f"mesh {self.path!r}"
        try:
            loaded = trimesh.load(self.path, force="mesh", process=False)
        except ImportError as exc:  # a format whose reader is an optional package of trimesh's (.dae, .3mf)
            named = re.search(r"pip install ([\w.-]+)|No module named '([\w.-]+)'", str(exc))
            package = getattr(exc, "name", None) or (next(g for g in named.groups() if g) if named else "its reader")
            raise ScenarioError(f"{where}: reading {Path(self.path).suffix.lower()} needs the {package} package, "
                                f"which is not installed (pip install {package}); or convert it to one of "
                                f"{', '.join(LOADABLE[:6])}") from None
        except Exception as exc:  # trimesh raises many kinds on a file that is not a mesh
            raise ScenarioError(f"{where} is not a mesh trimesh can read: {str(exc).splitlines()[0][:160]}") from None
        if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0 or len(loaded.vertices) < 4:
            what = (f"{len(loaded.faces)} triangle(s) on {len(loaded.vertices)} vertices"
                    if isinstance(loaded, trimesh.Trimesh) and len(loaded.faces) else "no triangles")
            fmt = Path(self.path).suffix.lower()
            raise ScenarioError(f"{where} holds {what}, no closed surface (an empty, flat or point-cloud file, or one "
                                f"not in the {fmt} format its name says); give a closed surface")
        with warnings.catch_warnings():  # a degenerate mesh's mass properties divide by 0: refused below, in one line
            warnings.simplefilter("ignore", RuntimeWarning)
            return self._checked(loaded, where)

    def _checked(self, loaded: trimesh.Trimesh, where: str) -> tuple[trimesh.Trimesh, tuple[str, ...], np.ndarray]:
        """The loaded mesh scaled, mended where it can be, checked, and posed (``_loaded``)."""
        import trimesh

        mesh = loaded.copy()
        mesh.apply_scale(self.scale)
        notes: list[str] = []
        if Path(self.path).suffix.lower() in Y_UP:  # its own up is +y: stood up the file's way, on the table's +z
            mesh.apply_transform(Y_UP_TO_Z_UP)
            notes.append("turned from glTF's +y up to +z up")
        finite: np.ndarray = np.isfinite(np.asarray(mesh.vertices)).all(axis=1)
        if not finite.all():
            bad = ~finite[mesh.faces].all(axis=1)
            mesh.update_faces(~bad)
            mesh.remove_unreferenced_vertices()
            notes.append(f"dropped {int(bad.sum())} triangle(s) with non-finite (NaN or infinite) vertices")
        mesh.merge_vertices()
        mesh.update_faces(mesh.nondegenerate_faces())
        unique = mesh.unique_faces()
        if not unique.all():  # a face written twice (an exporter's): its edges would be four faces'
            mesh.update_faces(unique)
            notes.append(f"dropped {int((~unique).sum())} duplicated triangle(s)")
        mesh.remove_unreferenced_vertices()
        if len(mesh.faces) == 0:
            raise ScenarioError(f"{where} is degenerate: every triangle has no area")
        if not mesh.is_watertight:
            mesh, inner = _without_inner_sheets(mesh)
            if inner:
                notes.append(f"dropped {inner} open sheet(s) lying inside it (a model's leftover inner faces)")
        if not mesh.is_watertight:
            trimesh.repair.fill_holes(mesh)
            capped = 0 if mesh.is_watertight else _cap_holes(mesh)
            if not mesh.is_watertight:
                _, counts = np.unique(mesh.edges_sorted, axis=0, return_counts=True)
                open_edges, shared = int((counts == 1).sum()), int((counts > 2).sum())
                edges = ", ".join(w for w in (f"{open_edges} open edges" if open_edges else "",
                                              f"{shared} edges shared by more than two faces" if shared else "") if w)
                raise ScenarioError(f"{where} is not a closed surface ({edges}) and its holes could not "
                                    "be filled: its volume, and so its inertia and what is inside it, are undefined; "
                                    "close it (e.g. in Blender: 3D-Print toolbox, Make Manifold)")
            notes.append(f"capped {capped} open boundary loop(s) (a scan's open base, say)" if capped else "filled its holes")
        if not mesh.is_winding_consistent or mesh.volume < 0:
            trimesh.repair.fix_winding(mesh)
            trimesh.repair.fix_inversion(mesh)
            notes.append("wound its faces outward")
        if not mesh.volume > 0:
            dropped = next((f" (after it {n})" for n in notes if "non-finite" in n), "")
            raise ScenarioError(f"{where} is degenerate: it encloses no volume{dropped}")
        mesh = _one_body(mesh, where, notes)
        check_solid(mesh, where)
        if len(mesh.faces) > MAX_FACES:
            mesh = _simplified(mesh, where, notes)
        ext = mesh.extents
        if ext.max() > LARGEST:
            hint = ("; is it in millimetres? (scale = 0.001)" if ext.max() > 5
                    else "; is it in centimetres or inches? (scale = 0.01 or 0.0254)")
            raise ScenarioError(f"{where} is {np.round(ext, 4).tolist()} m across, larger than a hand holds (at most "
                                f"{LARGEST} m in any direction){hint}")
        if ext.max() < SMALLEST:
            hint = "; is it in metres already? (scale = 1)" if self.scale < 1 else ""
            raise ScenarioError(f"{where} is {np.round(ext, 5).tolist()} m across, smaller than a hand grasps (at "
                                f"least {SMALLEST} m across){hint}")
        pose = np.eye(4)
        if self.rest == "stable":
            stable = stable_pose(mesh)
            if stable is not None:
                pose, probability, settled = stable
                mesh.apply_transform(pose)
                down = f", let down its slope {np.degrees(settled):.1f}° from trimesh's facet" if settled > 0 else ""
                notes.append(f"rests in its most probable stable pose (p = {probability:.2f}{down})")
        elif self.rest not in ("file", "auto"):
            raise ScenarioError(f"[object] rest must be 'auto', 'file' (as the file stands, +z up) or 'stable' (its most "
                                f"probable stable pose), got {self.rest!r}")
        return mesh, tuple(notes), pose

    def build_mesh(self) -> trimesh.Trimesh:
        return self._loaded[0].copy()

    @property
    def rest_transform(self) -> np.ndarray:
        """(4, 4) what turned the file's mesh (scaled) to rest as it does (identity: as the file
        stands), before its body frame's centring."""
        return self._loaded[2].copy()

    @property
    def mended(self) -> tuple[str, ...]:
        """What was done to the file's mesh (merged, filled, rewound, simplified, turned)."""
        return self._loaded[1]

    @functools.cached_property
    def collision(self) -> tuple[list[tuple[np.ndarray, np.ndarray]], str, float]:
        """Its collision geometry in the file's frame (as ``build_mesh``): convex pieces
        [(vertices, faces)], how they came ("convex hull" or the decomposition's origin), and the
        hull's largest gap from the surface [m]."""
        from handsim.objects.decompose import decompose, hull_gap

        mesh = self._loaded[0]
        gap = hull_gap(mesh)
        if gap <= self.hull_tolerance or self.max_pieces == 1:  # convex, or one piece asked for: its hull
            hull = mesh.convex_hull
            how = "convex hull" if gap <= self.hull_tolerance else "convex hull (max_pieces = 1)"
            return [(np.asarray(hull.vertices, dtype=float), np.asarray(hull.faces, dtype=np.int64))], how, gap
        pieces, where = decompose(mesh, self.max_pieces, beside=Path(self.path), source=f"mesh {self.path!r}")
        return pieces, f"{len(pieces)} convex pieces ({where})", gap

    def build_collision_mesh(self) -> trimesh.Trimesh:
        import trimesh

        joined = trimesh.util.concatenate([trimesh.Trimesh(v, f, process=False) for v, f in self.collision[0]])
        assert isinstance(joined, trimesh.Trimesh)
        return joined

    def add_geom(self, body: mujoco.MjsBody, spec: mujoco.MjSpec, mass: float, geom: dict[str, Any]) -> None:
        """Its visual mesh (the original, drawn, not collided) and its collision pieces, each a
        mesh geom of its own; the inertia the original mesh's (uniform density)."""
        import mujoco

        mesh = self._mesh
        name = geom["name"]
        set_inertia(body, mesh, mass)
        spec.add_mesh(name=f"{name}_visual_mesh", uservert=np.asarray(mesh.vertices, dtype=float).ravel().tolist(),
                      userface=np.asarray(mesh.faces, dtype=int).ravel().tolist())
        body.add_geom(name=f"{name}_visual", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"{name}_visual_mesh", contype=0,
                      conaffinity=0, group=2, mass=0, density=0, rgba=geom.get("rgba", [0.7, 0.7, 0.7, 1.0]))
        pieces, _, _ = self.collision
        shift = self.body_shift
        for k, (v, f) in enumerate(pieces):
            v = np.asarray(v, dtype=float) + shift  # into the body frame, as the surface was
            piece = name if k == 0 else f"{name}_{k}"
            spec.add_mesh(name=f"{piece}_mesh", uservert=np.asarray(v, dtype=float).ravel().tolist(),
                          userface=np.asarray(f, dtype=int).ravel().tolist())
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"{piece}_mesh", **{**geom, "name": piece, "group": 3})
