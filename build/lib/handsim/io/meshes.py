"""Triangle meshes of a model's bodies, built with trimesh from the MJCF geoms, for the recording."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh

__all__ = ["BodyMesh", "body_meshes"]

_VISUAL_GROUP = 2  # Menagerie convention: group 2 visual, group 3 collision


@dataclass(frozen=True)
class BodyMesh:
    """One body's geoms merged into a mesh in the body frame."""

    body_id: int
    name: str
    vertices: np.ndarray  # (V, 3) [m], body frame
    faces: np.ndarray  # (F, 3) int
    colors: np.ndarray  # (V, 4) uint8 RGBA
    normals: np.ndarray  # (V, 3) unit vertex normals (the viewer shades with them)


def _geom_mesh(model: mujoco.MjModel, g: int) -> trimesh.Trimesh | None:
    t = model.geom_type[g]
    size = model.geom_size[g]
    G = mujoco.mjtGeom
    if t == G.mjGEOM_CAPSULE:
        mesh = trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=[16, 16])
    elif t == G.mjGEOM_CYLINDER:
        mesh = trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=32)
    elif t == G.mjGEOM_BOX:
        mesh = trimesh.creation.box(extents=2 * size)
    elif t == G.mjGEOM_SPHERE:
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=size[0])
    elif t == G.mjGEOM_ELLIPSOID:
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        mesh.apply_scale(size)
    elif t == G.mjGEOM_MESH:
        mid = model.geom_dataid[g]
        va, vn = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
        fa, fn = model.mesh_faceadr[mid], model.mesh_facenum[mid]
        mesh = trimesh.Trimesh(model.mesh_vert[va : va + vn].copy(), model.mesh_face[fa : fa + fn].copy(), process=False)
    else:  # planes, heightfields: scenery, not bodies
        return None
    transform = np.eye(4)
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, model.geom_quat[g])
    transform[:3, :3] = rot.reshape(3, 3)
    transform[:3, 3] = model.geom_pos[g]
    mesh.apply_transform(transform)
    return mesh


def body_meshes(model: mujoco.MjModel) -> list[BodyMesh]:
    """A mesh per body with geoms: its visual geoms (group 2) if it has any, else all its geoms.
    The world body's (the table, say) is one of them; planes and heightfields are left out."""
    out = []
    for b in range(model.nbody):
        geoms = np.flatnonzero(model.geom_bodyid == b)
        visual = [g for g in geoms if model.geom_group[g] == _VISUAL_GROUP]
        chosen = visual or list(geoms)
        parts, colors = [], []
        for g in chosen:
            mesh = _geom_mesh(model, int(g))
            if mesh is None:
                continue
            mat = model.geom_matid[g]
            rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]
            parts.append(mesh)
            colors.append(np.tile((np.clip(rgba, 0, 1) * 255).astype(np.uint8), (len(mesh.vertices), 1)))
        if not parts:
            continue
        merged: trimesh.Trimesh = trimesh.util.concatenate(parts)  # type: ignore[assignment]
        out.append(BodyMesh(b, model.body(b).name or f"body{b}", np.asarray(merged.vertices), np.asarray(merged.faces),
                            np.concatenate(colors), np.asarray(merged.vertex_normals, dtype=np.float32)))
    return out
