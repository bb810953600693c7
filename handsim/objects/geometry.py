"""The geometry the planner and the closed loop ask of any object's surface, computed from its
triangle mesh (trimesh), whatever its shape: its section by a finger's vertical plane, a contact
on that section along a ray from its centre with the surface normal there, a clearance test, and
the point of the surface a sensed contact implies (the support point along the sensed normal).
"""

from __future__ import annotations

import numpy as np

CREASE = np.radians(30.0)  # boundary segments meeting at less than this are one smooth curve (smoothing groups)

__all__ = ["Section", "MeshSection", "plane_section", "surface_match", "surface_normal", "closest_on_triangles",
           "distances", "revolution_twist", "closest_points", "face_normals"]


class Section:
    """An object's cross-section by a vertical plane, in plane coordinates (s, z): s along the
    plane's horizontal unit u (s = p·u for a world point p), z up.

    Attributes:
        centre: (2,) the centre of the section's bounding box (s, z) [m].
        half_width: its half extent along s [m].
        top: the z of its highest point [m].
    """

    centre: np.ndarray
    half_width: float
    top: float

    def contact(self, side: float, phi: float) -> tuple[np.ndarray, np.ndarray] | None:  # pragma: no cover - abstract
        raise NotImplementedError

    def outside(self, sz: np.ndarray, margin: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError


class MeshSection(Section):
    """The section of a triangle mesh by a plane: its boundary as segments (S, 2, 2) in (s, z).

    ``contact(side, phi)`` is the outermost boundary point on ``side`` at the height ``sin φ`` of
    the section's half height below its centre, with the boundary's outward unit normal there: on
    a circle the point φ below the equator with its radial normal; on a rectangle the side face's
    point with the face's normal; on any outline the same rule, from the outline alone.
    """

    def __init__(self, segments: np.ndarray) -> None:
        self.segments = np.asarray(segments, dtype=float)  # (S, 2, 2)
        pts = self.segments.reshape(-1, 2)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        self.centre = 0.5 * (lo + hi)
        self.half_width = float(0.5 * (hi[0] - lo[0]))
        self.half_height = float(0.5 * (hi[1] - lo[1]))
        self.top = float(hi[1])
        self._a = self.segments[:, 0]
        self._d = self.segments[:, 1] - self.segments[:, 0]
        self._contacts: dict[tuple[float, float], tuple[np.ndarray, np.ndarray] | None] = {}

    def contact(self, side: float, phi: float) -> tuple[np.ndarray, np.ndarray] | None:
        key = (side, phi)  # the planner asks each section the same few contacts at every palm placement
        if key not in self._contacts:
            self._contacts[key] = self._contact(side, phi)
        return self._contacts[key]

    def _contact(self, side: float, phi: float) -> tuple[np.ndarray, np.ndarray] | None:
        h = self.centre[1] - self.half_height * np.sin(phi)  # the contact's height: φ "below the equator"
        a, e = self._a, self._d
        with np.errstate(divide="ignore", invalid="ignore"):
            w = (h - a[:, 1]) / e[:, 1]
        hit = np.isfinite(w) & (w >= 0.0) & (w <= 1.0)
        if not hit.any():
            return None
        s = a[:, 0] + w * e[:, 0]
        k = int(np.flatnonzero(hit)[np.argmax(side * s[hit])])  # the outermost crossing on that side
        if side * (s[k] - self.centre[0]) <= 0:
            return None
        point = np.array([s[k], h])
        d = np.array([side, 0.0])  # outward, roughly: the side the finger is on
        n = self._edge_normal(k, d)
        # the boundary's normal at the point, smooth across the joints of a curve's polygon (a
        # circle's 256 facets: the radial normal, not a facet's), sharp at corners (a box's)
        ends = []
        for end, weight in ((0, 1.0 - w[k]), (1, w[k])):
            joint = self.segments[k, end]
            near = np.flatnonzero(np.linalg.norm(self.segments - joint, axis=2).min(axis=1) < 1e-9)
            others = [j for j in near if j != k]
            m = n
            if others:
                nb = self._edge_normal(int(others[0]), d, like=n)
                if nb @ n >= np.cos(CREASE):
                    m = (n + nb) / np.linalg.norm(n + nb)
            ends.append((m, weight))
        smooth = ends[0][0] * ends[0][1] + ends[1][0] * ends[1][1]
        return point, smooth / np.linalg.norm(smooth)

    def _edge_normal(self, k: int, d: np.ndarray, like: np.ndarray | None = None) -> np.ndarray:
        """Segment k's unit normal, turned the way of ``like`` (else along the ray ``d``: outward)."""
        n = np.array([self._d[k, 1], -self._d[k, 0]])
        n /= np.linalg.norm(n)
        return n if n @ (d if like is None else like) >= 0 else -n

    def outside(self, sz: np.ndarray, margin: float) -> np.ndarray:
        """(M,) True where points (M, 2) lie outside the section and at least ``margin`` from it."""
        q = np.asarray(sz, dtype=float)
        # a point more than ``margin`` beyond the boundary's bounding box (on either axis) is
        # outside it and farther than ``margin``: only the others are measured against the segments
        far = ((np.abs(q[:, 0] - self.centre[0]) > self.half_width + margin)
               | (np.abs(q[:, 1] - self.centre[1]) > self.half_height + margin))
        result = far.copy()
        if not far.all():
            result[~far] = self._outside(q[~far], margin)
        return result

    def _outside(self, sz: np.ndarray, margin: float) -> np.ndarray:
        p = sz[:, None, :]  # (M, 1, 2)
        a, e = self._a[None], self._d[None]  # (1, S, 2)
        ee = np.maximum(np.einsum("...i,...i->...", e, e), 1e-30)
        w = np.clip(np.einsum("...i,...i->...", p - a, e) / ee, 0.0, 1.0)
        dist = np.linalg.norm(p - (a + w[..., None] * e), axis=2).min(axis=1)
        # inside: a ray towards +s crosses the boundary an odd number of times
        y0, y1 = self.segments[None, :, 0, 1], self.segments[None, :, 1, 1]
        x0, x1 = self.segments[None, :, 0, 0], self.segments[None, :, 1, 0]
        py, px = p[:, :, 1], p[:, :, 0]
        straddles = (y0 > py) != (y1 > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_at = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
        crossings = np.count_nonzero(straddles & (x_at > px), axis=1)
        return (crossings % 2 == 0) & (dist >= margin)


def plane_section(vertices: np.ndarray, faces: np.ndarray, origin: np.ndarray, u: np.ndarray) -> MeshSection | None:
    """The section of a mesh (world vertices (V, 3), faces (F, 3)) by the vertical plane through
    ``origin`` along the horizontal unit ``u``; None where the plane misses it."""
    normal = np.array([-u[1], u[0], 0.0])
    segs = mesh_plane(np.asarray(vertices, dtype=float), np.asarray(faces), normal, np.asarray(origin, dtype=float))
    if len(segs) < 3:
        return None
    sz = np.stack([segs @ u, segs[..., 2]], axis=-1)  # (S, 2, 2)
    return MeshSection(sz)


def mesh_plane(vertices: np.ndarray, faces: np.ndarray, normal: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """(S, 2, 3) the segments where the plane through ``origin`` with unit ``normal`` cuts the
    triangles ``faces`` (F, 3) of ``vertices`` (V, 3): ``trimesh.intersections.mesh_plane``, step
    for step and to the bit (its three cases, in its order), on plain arrays and on the faces the
    plane can cut alone (a vertex on each side or on it): a planner cuts a mesh hundreds of times,
    and trimesh's tracked arrays and its sorting of every face's signs were most of each cut."""
    from trimesh import tol
    from trimesh.grouping import unique_value_in_row
    from trimesh.intersections import plane_lines

    dots = np.dot(vertices - origin, normal)
    signs = np.zeros(len(vertices), dtype=np.int8)
    signs[dots < -tol.merge] = -1
    signs[dots > tol.merge] = 1
    per_vertex = signs[faces.T]  # (3, F)
    side = per_vertex[0] + per_vertex[1] + per_vertex[2]  # ±3: the face lies wholly on one side
    near = (side > -3) & (side < 3)
    faces, per_face = faces[near], per_vertex[:, near].T
    ordered = np.sort(per_face, axis=1)
    coded = np.zeros(len(ordered), dtype=np.int8) + 14
    for i in range(3):
        coded += ordered[:, i] << 3 - i
    basic = (coded == 4) | (coded == 12)  # one vertex on one side, two on the other
    one_vertex = coded == 8  # one on the plane, the others either side
    one_edge = coded == 16  # an edge on it, the third vertex above (trimesh keeps this one of the two)
    lines = []
    s, f = per_face[basic], faces[basic]
    unique = unique_value_in_row(s, unique=[-1, 1])
    edges = np.column_stack((f[unique], f[np.roll(unique, 1, axis=1)], f[unique],
                             f[np.roll(unique, 2, axis=1)])).reshape((-1, 2))
    points, valid = plane_lines(origin, normal, vertices[edges.T], line_segments=False)
    if not valid.all():  # a degenerate face's edge along the plane (trimesh asserts here): that face left out
        full = np.full((len(valid), 3), np.nan)
        full[valid] = points
        points = full.reshape((-1, 2, 3))[valid.reshape((-1, 2)).all(axis=1)]
    lines.append(points.reshape((-1, 2, 3)))
    s, f = per_face[one_vertex], faces[one_vertex]
    on = f[s == 0]
    through = f[s != 0].reshape((-1, 2))
    points, valid = plane_lines(origin, normal, vertices[through.T], line_segments=False)
    lines.append(np.column_stack((vertices[on[valid]], points)).reshape((-1, 2, 3)))
    s, f = per_face[one_edge], faces[one_edge]
    lines.append(vertices[f[s == 0].reshape((-1, 2))])
    return np.vstack(lines)


# How a sensed contact is matched to the perceived surface: a normal SIGMA_NORMAL off weighs like a
# point SIGMA_POINT off (the sensed normal is the sharper cue where the surface curves, the point
# where it is flat: along a cylinder's axis, across a box's face)
SIGMA_NORMAL = 0.05  # [rad], about 3°
SIGMA_POINT = 0.01  # [m]


def surface_match(vertices: np.ndarray, faces: np.ndarray, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The point of a mesh's surface that best explains a sensed contact at ``point`` (3,) whose
    outward normal is ``normal`` (3,): over every face (flat-shaded), the nearest point of the face
    to the contact, scored by its distance from the contact (``SIGMA_POINT``) and the face's normal
    from the sensed one (``SIGMA_NORMAL``). On a sphere the point whose normal is the sensed one;
    on a cylinder the same around the axis and the nearest along it; on a box's face the nearest."""
    q, _ = _matched(vertices[faces], point, normal)
    return q


def surface_normal(tris: np.ndarray, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(3,) the outward unit normal of the face of the triangles (T, 3, 3) that best explains a
    contact at ``point`` (3,) with roughly the outward normal ``normal`` (3,), as ``surface_match``
    scores them: the surface's own normal there, in 3D (where a plane's section gives only the
    normal's part in the plane)."""
    _, n = _matched(tris, point, normal)
    return n


def _matched(tri: np.ndarray, point: np.ndarray, normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The point and the unit normal of the face of ``tri`` (T, 3, 3) that best explains the contact."""
    p = np.asarray(point, dtype=float)
    m = np.asarray(normal, dtype=float)
    m = m / np.linalg.norm(m)
    fn = face_normals(tri)
    q = _closest_points(tri, p)  # (F, 3)
    cost = np.einsum("fi,fi->f", q - p, q - p) / SIGMA_POINT**2 + np.einsum("fi,fi->f", fn - m, fn - m) / SIGMA_NORMAL**2
    k = int(np.argmin(cost))
    return q[k], fn[k]


def face_normals(tris: np.ndarray) -> np.ndarray:
    """(T, 3) the unit normal of each triangle (T, 3, 3), by its winding (0 for a degenerate one)."""
    fn = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    return fn / np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-30)


def closest_points(tris: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(T, 3) the point of each triangle (T, 3, 3) nearest to ``p`` (3,)."""
    return _closest_points(tris, p)


def closest_on_triangles(tris: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The point of the triangles (T, 3, 3) nearest to ``p`` (3,)."""
    q = _closest_points(tris, p)
    return q[int(np.argmin(np.linalg.norm(q - p, axis=1)))]


def distances(tris: np.ndarray, points: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """(P,) the distance of each point (P, 3) from the nearest of the triangles (T, 3, 3) [m].

    Each point is measured against the triangles that may be nearest only: a triangle's distance
    is at least its bounding sphere's (centroid distance less its farthest vertex), and the
    nearest vertex bounds the answer from above, so a triangle whose sphere lies beyond that
    bound (with a nanometre to spare for the rounding of the bounds) cannot hold it. The nearest
    vertex and the centroids within reach come from k-d trees (scipy's), so that a scan's 80,000
    triangles cost what a few hundred did."""
    from scipy.spatial import cKDTree

    tris = np.asarray(tris, dtype=float)
    points = np.asarray(points, dtype=float)
    centre = tris.mean(axis=1)  # (T, 3)
    radius = np.linalg.norm(tris - centre[:, None], axis=2).max(axis=1)  # (T,)
    verts = cKDTree(np.unique(tris.reshape(-1, 3), axis=0))
    centres = cKDTree(centre)
    widest = float(radius.max())
    out = np.empty(len(points))
    for i in range(0, len(points), chunk):
        p = points[i : i + chunk]  # (c, 3)
        upper, _ = verts.query(p)  # (c,) the nearest vertex
        near = centres.query_ball_point(p, upper + widest + 1e-9)  # every centroid that may be in reach
        pi = np.repeat(np.arange(len(p)), [len(n) for n in near])
        ti = np.concatenate([np.asarray(n, dtype=int) for n in near])
        reach = upper[pi] + radius[ti] + 1e-9  # a centroid farther than this: not nearest
        keep = np.einsum("ij,ij->i", p[pi] - centre[ti], p[pi] - centre[ti]) <= reach * reach
        pi, ti = pi[keep], ti[keep]
        d = np.linalg.norm(_closest_points(tris[ti], p[pi]) - p[pi], axis=-1)  # the candidates' own distances
        best = np.full(len(p), np.inf)
        np.minimum.at(best, pi, d)
        out[i : i + chunk] = best
    return out


def _closest_points(tris: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(..., T, 3) the point of each triangle (..., T, 3, 3) nearest to ``p`` (..., 3) or (..., 1, 3)
    (Ericson, Real-Time Collision Detection, 5.1.5: the Voronoi regions of each triangle's
    vertices, edges and face)."""
    a, b, c = tris[..., 0, :], tris[..., 1, :], tris[..., 2, :]
    a, b, c, p = np.broadcast_arrays(a, b, c, p)
    ab, ac, ap = b - a, c - a, p - a

    def dot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.einsum("...i,...i->...", x, y)

    d1, d2 = dot(ab, ap), dot(ac, ap)
    bp, cp = p - b, p - c
    d3, d4, d5, d6 = dot(ab, bp), dot(ac, bp), dot(ab, cp), dot(ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v, w = vb / denom, vc / denom
        out = a + ab * v[..., None] + ac * w[..., None]  # inside the face
        t_ab, t_ac = d1 / (d1 - d3), d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    regions = [
        ((d1 <= 0) & (d2 <= 0), a),
        ((d3 >= 0) & (d4 <= d3), b),
        ((d6 >= 0) & (d5 <= d6), c),
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + ab * t_ab[..., None]),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + ac * t_ac[..., None]),
        ((va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0), b + (c - b) * t_bc[..., None]),
    ]
    taken = np.zeros(d1.shape, dtype=bool)
    for mask, point in regions:
        pick = mask & ~taken
        out[pick] = point[pick]
        taken |= pick
    return out


def revolution_twist(vertices: np.ndarray, faces: np.ndarray, centre: np.ndarray) -> float:
    """How far a surface is from one of revolution about the vertical through ``centre`` [rad]:
    of its side faces' normals, the angle out of the vertical plane through the axis and the
    face, at the 95th percentile of their area (0 for a sphere, a standing can or an egg on its
    end; large for a box or a lying cylinder). A mesh's facets add their own: a 32-gon's are
    π/32 ≈ 0.1 rad at most, which is the tolerance ``Shape.radial`` uses."""
    tri = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    c = tri.mean(axis=1) - np.asarray(centre, dtype=float)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = np.linalg.norm(n, axis=1)
    r = np.linalg.norm(c[:, :2], axis=1)
    side = (area > 0) & (r > 1e-9) & (np.abs(n[:, 2]) < 0.999 * np.maximum(area, 1e-300))
    if not side.any():
        return 0.0
    n, c, r, area = n[side] / area[side, None], c[side], r[side], area[side]
    tangent = np.column_stack([-c[:, 1], c[:, 0]]) / r[:, None]  # horizontal, across the plane through the axis
    twist = np.arcsin(np.clip(np.abs(np.einsum("ij,ij->i", n[:, :2], tangent)), 0.0, 1.0))
    order = np.argsort(twist)
    cum = np.cumsum(area[order]) / area.sum()
    return float(twist[order][np.searchsorted(cum, 0.95)])
