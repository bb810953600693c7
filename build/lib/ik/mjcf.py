"""Read a finger's parameters from an MJCF model: the model file is the single source of truth.

It returns them as ``ik.Finger``'s keyword arguments (``Finger.from_mjcf`` and
``Finger.from_model`` build the finger), so this module does not import ``ik.finger``.

This is the one module of :mod:`ik` that touches MuJoCo, and only when called: reading the
*compiled* body offsets needs MuJoCo's compiler (includes, defaults and frames resolved as
MuJoCo resolves them). ``import ik`` and every solver work with numpy alone.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ik.errors import FingerNotFoundError, ModelError

__all__ = ["CHAINS", "chain_joints", "read_finger", "read_finger_file", "finger_names", "tendon_coupling"]

_PARALLEL = 1e-9  # |a x b| below which two unit joint axes count as parallel
_IN_LINE = 1e-9  # [m] offset below which the straight finger counts as a straight line


def _compile(path: str | Path):  # -> mujoco.MjModel
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - mujoco is a dependency of the package
        raise ModelError("reading MJCF needs MuJoCo: pip install 'mujoco>=4.0.1'") from exc
    p = Path(path)
    if p.is_dir():
        raise ModelError(f"model file {str(p)!r} is a directory; give an MJCF file (.xml)")
    if not p.is_file():
        raise ModelError(f"model file {str(p)!r} does not exist")
    try:
        return mujoco.MjModel.from_xml_path(str(p))
    except ValueError as exc:
        raise ModelError(f"model file {str(p)!r} does not compile: {mujoco_message(exc)}") from exc


def mujoco_message(exc: Exception) -> str:
    """MuJoCo's error as one line: its lines joined (an XML parse error's first line alone says
    only "XML parse error 8:"; its line number is on the next)."""
    return "; ".join(line.strip() for line in str(exc).strip().splitlines() if line.strip()).replace(":;", ":")


#: The three in-plane joints of a finger (θ1, θ2, θ3 of the paper), by the suffix of their names:
#: a finger's MCP, PIP, DIP; a thumb's CMC flexion, MCP, IP.
CHAINS: tuple[tuple[str, str, str], ...] = (("mcp", "pip", "dip"), ("cmc", "mcp", "ip"))


def _joint_names(model) -> list[str]:  # noqa: ANN001 - a mujoco.MjModel or MjSpec
    if hasattr(model, "njnt"):
        return [model.joint(i).name for i in range(model.njnt)]
    return [j.name for j in model.joints]


def finger_names(model) -> list[str]:  # noqa: ANN001 - a mujoco.MjModel or mujoco.MjSpec
    """Names of the fingers in a model, in joint order: '' for the single finger's unprefixed
    joints, else the prefixes; a finger is named by its distal joint (``dip``, or a thumb's ``ip``
    beside a ``cmc``)."""
    names = _joint_names(model)
    have = set(names)
    out = []
    for n in names:
        for chain in CHAINS:
            if n == chain[2] and chain[0] in have:
                out.append("")
            elif n.endswith("_" + chain[2]) and n[: -len(chain[2])] + chain[0] in have:
                out.append(n[: -len(chain[2]) - 1])
    return out


def chain_joints(model, finger: str | None) -> tuple[str, str, str]:  # noqa: ANN001 - a mujoco.MjModel or MjSpec
    """The names of a finger's θ1, θ2, θ3 joints (see :data:`CHAINS`)."""
    prefix = f"{finger}_" if finger else ""
    have = set(_joint_names(model))
    for chain in CHAINS:
        names = tuple(prefix + j for j in chain)
        if names[2] in have:
            return names  # type: ignore[return-value]
    raise FingerNotFoundError("model", finger, finger_names(model))


def tendon_coupling(model, pip: int, dip: int) -> float | None:  # noqa: ANN001 - a mujoco.MjModel
    """λ of a tendon coupling, or None: a fixed tendon over exactly the PIP and DIP joints (coefs a,
    b: the tendon's moment arms) pulled by an actuator, against joint springs k_pip, k_dip with rest
    angle 0. At rest in free motion each joint's spring balances the tendon's pull on it,
    k_pip θ2 = a F and k_dip θ3 = b F, so θ3 = λ θ2 with λ = (b k_pip) / (a k_dip)."""
    import mujoco

    for t in range(model.ntendon):
        adr, num = model.tendon_adr[t], model.tendon_num[t]
        if num != 2 or any(model.wrap_type[adr + w] != mujoco.mjtWrap.mjWRAP_JOINT for w in range(num)):
            continue
        coef = {int(model.wrap_objid[adr + w]): float(model.wrap_prm[adr + w]) for w in range(num)}
        if set(coef) != {pip, dip}:
            continue
        k_pip, k_dip = float(model.jnt_stiffness[pip]), float(model.jnt_stiffness[dip])
        if k_pip <= 0 or k_dip <= 0 or coef[pip] <= 0 or coef[dip] <= 0:
            continue
        return coef[dip] * k_pip / (coef[pip] * k_dip)
    return None


def read_finger(model, finger: str | None = None, source: str = "model", data=None) -> dict[str, Any]:  # noqa: ANN001
    """A finger's parameters (``ik.Finger``'s keyword arguments) from a compiled ``mujoco.MjModel``.

    ``data``: an ``MjData`` of the model already forwarded at ``qpos0`` (the straight fingers), to
    share between the fingers of one model; None makes one."""
    import mujoco

    prefix = "" if not finger else f"{finger}_"
    available = finger_names(model)
    if (finger or "") not in available:
        raise FingerNotFoundError(source, finger, available)

    def jid(name: str) -> int:
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if i < 0:
            raise ModelError(f"{source}: finger {finger!r} has no joint {name!r}")
        if model.jnt_type[i] != mujoco.mjtJoint.mjJNT_HINGE:
            raise ModelError(f"{source}: joint {name!r} must be a hinge")
        return int(i)

    jnames = chain_joints(model, finger)
    j = [jid(n) for n in jnames]
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, prefix + "tip")
    if sid < 0:
        raise ModelError(f"{source}: finger {finger!r} has no fingertip site {prefix + 'tip'!r}")

    # Coupling: a joint equality dip = a0 + a1*pip with a0 = a2 = a3 = a4 = 0.
    lam = None
    for e in range(model.neq):
        if model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT and model.eq_obj1id[e] == j[2] and model.eq_obj2id[e] == j[1]:
            c = np.asarray(model.eq_data[e][:5])
            if np.any(c[[0, 2, 3, 4]] != 0):
                raise ModelError(f"{source}: coupling of {jnames[2]} to {jnames[1]} must be polycoef='0 λ 0 0 0', got {c}")
            lam = float(c[1])
    if lam is None:
        lam = tendon_coupling(model, j[1], j[2])
    if lam is None:
        raise ModelError(f"{source}: no coupling of {jnames[2]} to {jnames[1]}: neither a joint equality with "
                         f"joint1={jnames[2]!r} and joint2={jnames[1]!r}, nor a fixed tendon over both joints "
                         "with joint stiffness on each")

    for i, n in zip(j, jnames):
        if not model.jnt_limited[i]:
            raise ModelError(f"{source}: joint {n!r} must have a range")
        if model.qpos0[model.jnt_qposadr[i]] != 0:
            raise ModelError(f"{source}: joint {n!r} must have ref 0 (the straight finger)")
    limits = tuple((float(model.jnt_range[i, 0]), float(model.jnt_range[i, 1])) for i in j)

    if data is None:
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)  # qpos0: the straight finger
    anchors = np.array([data.xanchor[i] for i in j])  # (3, 3) [m]
    axes = np.array([data.xaxis[i] for i in j])  # (3, 3) unit
    tip = np.array(data.site_xpos[sid])
    for k in (1, 2):
        if np.linalg.norm(np.cross(axes[0], axes[k])) > _PARALLEL or axes[0] @ axes[k] < 0:
            raise ModelError(f"{source}: finger {finger!r} is not planar: the axes of {jnames[0]} and {jnames[k]} differ")
    points = np.vstack([anchors, tip])  # MCP, PIP, DIP, tip
    seg = np.diff(points, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    ex = seg[0] / lengths[0]
    ez = axes[0]
    if abs(ex @ ez) > _PARALLEL:
        raise ModelError(f"{source}: finger {finger!r}: the proximal link is not perpendicular to the joint axis")
    ey = np.cross(ez, ex)
    offsets = (points - points[0]) - np.outer((points - points[0]) @ ex, ex)
    if np.max(np.linalg.norm(offsets, axis=1)) > _IN_LINE:
        raise ModelError(f"{source}: finger {finger!r} is not straight at zero angles (MCP, PIP, DIP and tip must be in line)")
    return {
        "lengths": (float(lengths[0]), float(lengths[1]), float(lengths[2])),
        "coupling": lam,
        "limits": limits,
        "name": finger or "finger",
        "origin": points[0],
        "rotation": np.column_stack([ex, ey, ez]),
    }


def read_finger_file(path: str | Path, finger: str | None = None) -> dict[str, Any]:
    """Compile an MJCF file and read one finger's parameters from it; see :func:`read_finger`."""
    return read_finger(_compile(path), finger, source=str(path))
