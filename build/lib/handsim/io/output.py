"""Output directories and files that are never half-written nor silently overwritten."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from handsim.errors import OutputError, OutputExistsError

__all__ = ["check_output", "prepare_output", "clear_outputs", "atomic_write_json", "atomic_replace"]

_PSEUDO = (Path("/proc"), Path("/sys"), Path("/dev"))  # kernel file systems: nowhere to keep results


def _first_missing(d: Path) -> Path | None:
    """The outermost directory of ``d`` that does not exist yet (None: ``d`` exists)."""
    missing = None
    for p in (d, *d.parents):
        if p.exists():
            break
        missing = p
    return missing


def check_output(directory: str | Path, force: bool) -> Path:
    """Refuse, before any work, an output that cannot hold a run's results; creates nothing.

    Raises:
        OutputExistsError: a non-empty directory without ``force``.
        OutputError: not a directory, under a non-directory, or inside /proc, /sys or /dev.
    """
    d = Path(directory)
    absolute = Path(os.path.abspath(d))
    for pseudo in _PSEUDO:
        if absolute == pseudo or pseudo in absolute.parents:
            raise OutputError(f"output directory {str(d)!r} is inside {pseudo}, a kernel file system; choose a directory on disk")
    if d.exists() and not d.is_dir():
        raise OutputError(f"output {str(d)!r} exists and is not a directory")
    for parent in d.parents:
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(f"output directory {str(d)!r} cannot be created: {str(parent)!r} is not a directory")
            break
    if d.is_dir():
        try:
            nonempty = any(d.iterdir())
        except OSError as exc:
            raise OutputError(f"output directory {str(d)!r} cannot be read: {exc.strerror}") from exc
        if nonempty and not force:
            raise OutputExistsError(f"output directory {str(d)!r} exists; pass --force to overwrite its results")
    return d


def prepare_output(directory: str | Path, force: bool) -> Path:
    """Create the output directory and prove it writable; on failure leave nothing behind.

    Raises:
        OutputExistsError, OutputError: as :func:`check_output`, or the directory cannot be
            created or written (read-only file system, permissions, ...).
    """
    d = check_output(directory, force)
    created = _first_missing(d)
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        _remove(created)
        raise OutputError(f"output directory {str(d)!r} cannot be created: {exc.strerror}") from exc
    try:
        fd, probe = tempfile.mkstemp(prefix=".write-test.", dir=d)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        _remove(created)
        raise OutputError(f"output directory {str(d)!r} is not writable: {exc.strerror}") from exc
    return d


def clear_outputs(directory: Path, names: tuple[str, ...]) -> None:
    """Remove what an earlier run or sweep wrote (``names``, files or directories) from
    ``directory``: ``--force`` replaces a directory's outputs, it does not mix old with new. Other
    files (a user's own) stay."""
    for name in names:
        p = directory / name
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        elif p.exists() or p.is_symlink():
            p.unlink()


def _remove(created: Path | None) -> None:
    """Remove the directories this call created (they hold nothing of anyone's)."""
    if created is not None:
        shutil.rmtree(created, ignore_errors=True)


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
