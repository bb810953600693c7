"""MuJoCo's OpenGL backend, chosen only when something is to be rendered.

MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported, and imports that backend's
bindings then (with ``osmesa`` and no libOSMesa, MuJoCo 4.0.1 fails in that import). So:

- commands that render nothing call :func:`without_rendering` first: MuJoCo then imports no GL
  backend (``MUJOCO_GL=disable``), and no missing or broken GL library can stop them;
- whatever renders calls :func:`select_backend` first: a ``MUJOCO_GL`` the user set is kept
  (and its library checked), else GLFW where there is a display, else EGL, else OSMesa,
  whichever library loads. None: a :class:`RenderingUnavailable` naming what to install.

Both must run before ``mujoco`` is imported; afterwards the backend is fixed and they only report it.
"""

from __future__ import annotations

import os
import sys

from handsim.errors import HandsimError

__all__ = ["RenderingUnavailable", "select_backend", "without_rendering", "backend_loads", "INSTALL_HINT"]

#: The shared libraries each backend needs: every group must have one member that loads.
_LIBRARIES: dict[str, tuple[tuple[str, ...], ...]] = {
    "egl": (("EGL",), ("OpenGL", "GL")),
    "osmesa": (("OSMesa",),),
    "glx": (("GL",),),
}
_HEADLESS_ORDER = ("egl", "osmesa")
_OFF = ("disable", "disabled", "off", "false", "0")
_KNOWN = ("glfw", "egl", "osmesa", "glx", "cgl", "wgl")  # the values MuJoCo's MUJOCO_GL accepts

INSTALL_HINT = ("install a software OpenGL: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri (EGL, then "
                "MUJOCO_GL=egl) or apt-get install libosmesa6 (MUJOCO_GL=osmesa)")


class RenderingUnavailable(HandsimError):
    """No OpenGL backend can render here (exit 2)."""


def _loads(name: str) -> bool:
    """Whether the shared library ``name`` (as in ``-lname``) can be loaded into this process."""
    import ctypes.util  # here: only what renders pays for it

    path = ctypes.util.find_library(name)
    if path is None:
        return False
    try:
        ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
    except OSError:
        return False
    return True


def _missing(backend: str) -> list[str]:
    """The library groups of ``backend`` of which no member loads (empty: it can start)."""
    return [" or ".join(f"lib{n}" for n in group) for group in _LIBRARIES.get(backend, ())
            if not any(_loads(n) for n in group)]


def backend_loads(backend: str) -> bool:
    """Whether the libraries of an offscreen backend ('egl', 'osmesa', 'glx') load here."""
    return not _missing(backend)


def _has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def select_backend() -> str:
    """Choose the backend for rendering and set ``MUJOCO_GL``, before ``mujoco`` is imported.

    Returns:
        The backend MuJoCo will use ('glfw', 'egl', 'osmesa', ...).

    Raises:
        RenderingUnavailable: the user's ``MUJOCO_GL`` cannot load its library, or (none set)
            there is no display and neither EGL nor OSMesa loads.
    """
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if "mujoco" in sys.modules:  # too late to choose: report what MuJoCo was imported with
        return user or "glfw"
    if user:
        if user in _OFF:
            raise RenderingUnavailable(f"rendering is off (MUJOCO_GL={user}); unset MUJOCO_GL or set it to egl or osmesa")
        if user not in _KNOWN:
            raise RenderingUnavailable(f"MUJOCO_GL={user} is not a backend MuJoCo knows; allowed: {', '.join(_KNOWN)} "
                                       "(or unset it: handsim then picks EGL or OSMesa headless)")
        missing = _missing(user)
        if missing:
            raise RenderingUnavailable(f"MUJOCO_GL={user} but {', '.join(missing)} cannot be loaded; {INSTALL_HINT}")
        return user
    if _has_display():
        return "glfw"
    for backend in _HEADLESS_ORDER:
        if not _missing(backend):
            os.environ["MUJOCO_GL"] = backend
            return backend
    raise RenderingUnavailable(f"offscreen rendering needs OpenGL, and neither EGL nor OSMesa loads here; {INSTALL_HINT}")


def without_rendering() -> None:
    """For what renders nothing: MuJoCo imports no GL backend, unless the user chose one that loads."""
    if "mujoco" in sys.modules:
        return
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if user and (user in _OFF or (user in _KNOWN and (user not in _LIBRARIES or not _missing(user)))):
        return  # the user's choice, and it cannot fail to import (glfw imports without a display)
    os.environ["MUJOCO_GL"] = "disable"
