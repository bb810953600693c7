"""Scenario files: TOML, read with the standard library, validated against a schema.

Every mistake ends in one ScenarioError naming the file, the key, what was given and what is
allowed. Paths inside a scenario (``model``) are relative to the scenario file.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from dataclasses import field as dc_field
from pathlib import Path
from typing import Any, get_type_hints

from handsim.config.schema import validate
from handsim.errors import ScenarioError
from handsim.paths import find_model
from handsim.tasks import KINDS

__all__ = ["Scenario", "load_scenario", "scenario_from_tables", "read_toml"]


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: its kind's config (one frozen dataclass per table, defaults filled
    in, built once here) and resolved paths.

    Attributes:
        config: the kind's config dataclass (``handsim.tasks.schemas``): ``config.ik.tolerance``...
    """

    path: Path
    kind: str
    name: str
    model: Path
    seed: int
    config: Any = dc_field(repr=False)


def read_toml(path: str | Path) -> tuple[Path, dict[str, Any]]:
    p = Path(path)
    if not p.exists():
        raise ScenarioError(f"scenario file {str(p)!r} does not exist")
    if not p.is_file():
        raise ScenarioError(f"scenario file {str(p)!r} is not a file")
    try:
        text = p.read_bytes().decode("utf-8")
    except OSError as exc:
        raise ScenarioError(f"scenario file {str(p)!r} cannot be read: {exc.strerror}") from exc
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"scenario file {str(p)!r} is not UTF-8 text (TOML expected)") from exc
    if not text.strip():
        raise ScenarioError(f"scenario file {str(p)!r} is empty; it needs at least a [scenario] table")
    try:
        return p, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"scenario file {str(p)!r} is not valid TOML: {exc}") from exc


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises:
        ScenarioError: missing or unreadable file, TOML syntax error, unknown key, wrong type,
            implausible value, or a model file that does not exist.
    """
    p, raw = read_toml(path)
    return scenario_from_tables(p, raw)


def scenario_from_tables(p: Path, raw: Mapping[str, Any], source: str | None = None) -> Scenario:
    """Validate a scenario's raw tables (as read from ``p``, or edited: a sweep's variant).

    Args:
        p: the file the tables come from; paths inside are relative to it.
        raw: the TOML document.
        source: how messages name it (default: the file).
    """
    src = source or str(p)
    head = raw.get("scenario")
    if not isinstance(head, dict):
        raise ScenarioError(f"{src}: missing the [scenario] table (with name, kind and model)")
    kind = head.get("kind")
    if not isinstance(kind, str) or kind not in KINDS:
        choices = ", ".join(repr(k) for k in KINDS)
        raise ScenarioError(f"{src}: [scenario] kind must be one of {choices}, got {kind!r}")
    k = KINDS[kind]
    tables = validate(src, raw, k.schema)
    hints = get_type_hints(k.config)
    config = k.config(**{t: hints[t](**values) for t, values in tables.items()})
    model, tried = find_model(config.scenario.model, p.parent)
    if not model.is_file():
        where = " and ".join(str(t) for t in dict.fromkeys(tried))
        what = "is a directory" if model.is_dir() else "does not exist"
        raise ScenarioError(f"{src}: [scenario] model {config.scenario.model!r} {what} (looked for {where}); give an MJCF "
                            "file, relative to the scenario file")
    return Scenario(p, kind, config.scenario.name or p.stem, model, config.scenario.seed, config)
