"""Output directories and files that are never half-written nor silently overwritten."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from handsim.errors import OutputExistsError

__all__ = ["prepare_output", "atomic_write_json", "atomic_replace"]


def prepare_output(directory: str | Path, force: bool) -> Path:
    """Create the output directory; an existing non-empty one needs ``force``."""
    d = Path(directory)
    if d.exists() and not d.is_dir():
        raise OutputExistsError(f"output {str(d)!r} exists and is not a directory")
    if d.is_dir() and any(d.iterdir()) and not force:
        raise OutputExistsError(f"output directory {str(d)!r} exists; pass --force to overwrite its results")
    d.mkdir(parents=True, exist_ok=True)
    return d


def atomic_write_json(path: Path, obj: Any) -> None:
    """Write JSON to a temporary file beside ``path`` and rename it into place."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(obj, f, indent=2, sort_keys=False)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are for everyone to read
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_replace(tmp: Path, final: Path) -> None:
    """Move a finished temporary file into place."""
    os.replace(tmp, final)
