"""Where handsim's models (and, in a source tree, its scenarios) live.

In the repository the models are ``models/``; an installed package (``pip install .``, a wheel)
carries the same files as ``handsim/models``. ``MODELS_DIR`` is whichever holds them.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["REPO_ROOT", "MODELS_DIR", "SCENARIOS_DIR", "PAPER_FINGER_SCENE", "find_model"]

_PACKAGE = Path(__file__).resolve().parent
REPO_ROOT = _PACKAGE.parent
_SOURCE_MODELS = REPO_ROOT / "models"
MODELS_DIR = _SOURCE_MODELS if (_SOURCE_MODELS / "finger" / "scene.xml").is_file() else _PACKAGE / "models"
SCENARIOS_DIR = REPO_ROOT / "scenarios"  # in a source tree only
PAPER_FINGER_SCENE = MODELS_DIR / "finger" / "scene.xml"


def find_model(name: str, relative_to: Path) -> tuple[Path, list[Path]]:
    """A scenario's ``model``: relative to the scenario file's directory; else, for a model that
    handsim ships, in ``MODELS_DIR`` ("hand/scene_grasp.xml", or a path through a ``models``
    directory such as the shipped scenarios' "../models/hand/scene_grasp.xml", wherever handsim is
    installed). Returns the first that is a file (else the first tried) and every place tried."""
    tried = [(relative_to / name).resolve()]
    parts = Path(name).parts
    if not Path(name).is_absolute():
        tried.append(MODELS_DIR / name)
        if "models" in parts:
            tried.append(MODELS_DIR.joinpath(*parts[len(parts) - parts[::-1].index("models"):]))
    found = next((p for p in tried if p.is_file()), tried[0])
    return found, tried
