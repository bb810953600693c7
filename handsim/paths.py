"""Where the repository's models and scenarios live."""

from __future__ import annotations

from pathlib import Path

__all__ = ["REPO_ROOT", "MODELS_DIR", "SCENARIOS_DIR", "PAPER_FINGER_SCENE"]

REPO_ROOT = Path(__file__).resolve().parents[1]
MODELS_DIR = REPO_ROOT / "models"
SCENARIOS_DIR = REPO_ROOT / "scenarios"
PAPER_FINGER_SCENE = MODELS_DIR / "finger" / "scene.xml"
