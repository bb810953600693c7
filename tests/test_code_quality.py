"""The sources stay lint-clean (ruff) and type-check (mypy): typed public API, one style."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT


def tool(name: str) -> str:
    path = shutil.which(name, path=str(Path(sys.executable).parent)) or shutil.which(name)
    if path is None:
        pytest.fail(f"{name} is part of the test extra: pip install -e '.[test]'")
    return path


def test_ruff_finds_nothing() -> None:
    res = subprocess.run([tool("ruff"), "check", "--quiet", str(ROOT)], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr


def test_mypy_type_checks_ik_and_handsim() -> None:
    res = subprocess.run([tool("mypy"), "--config-file", str(ROOT / "pyproject.toml")], capture_output=True, text=True,
                         cwd=ROOT)
    assert res.returncode == 0, res.stdout + res.stderr
