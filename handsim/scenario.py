"""Scenario files: TOML, read with the standard library, validated against a schema.

Every mistake ends in one ScenarioError naming the file, the key, what was given and what is
allowed. Paths inside a scenario (``model``) are relative to the scenario file.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from dataclasses import field as dc_field
from pathlib import Path
from typing import Any, get_type_hints

from handsim.errors import ScenarioError

__all__ = ["Field", "Check", "key", "table_schema", "schema_of", "ScenarioTable", "IKTable", "RecordingTable", "Scenario",
           "load_scenario", "scenario_from_tables", "read_toml", "validate", "COMMON"]

_REQUIRED = object()


@dataclass(frozen=True)
class Field:
    """One key of a scenario table.

    Args:
        kind: "number", "integer", "string", "bool", "numbers" (a list of numbers) or "strings".
        default: value when absent; leave out for a required key.
        check: returns None if the value is plausible, else a phrase saying what is allowed.
        length: required length of a "numbers" list (None: any).
        doc: one line, with the unit.
    """

    kind: str
    default: Any = _REQUIRED
    check: Check | None = None
    length: int | None = None
    doc: str = ""


class Check:
    """A plausibility check of a value, with the phrase that says what it allows (for messages
    and for docs/scenarios.md)."""

    def __init__(self, allowed: str, ok: Callable[[Any], bool], message: str | None = None) -> None:
        self.allowed = allowed
        self._ok = ok
        self._message = message or f"must be {allowed}"

    def __call__(self, v: Any) -> str | None:
        return None if self._ok(v) else self._message


positive = Check("> 0", lambda v: v > 0)
non_negative = Check(">= 0", lambda v: v >= 0)
all_positive = Check("each > 0", lambda v: all(x > 0 for x in v), "must all be > 0")


def between(lo: float, hi: float, lo_open: bool = False) -> Check:
    return Check(f"in {'(' if lo_open else '['}{lo:g}, {hi:g}]", lambda v: (lo < v if lo_open else lo <= v) and v <= hi)


def one_of(*choices: str) -> Check:
    return Check("one of " + ", ".join(repr(c) for c in choices), lambda v: v in choices)


Schema = Mapping[str, Mapping[str, Field]]

def key(kind: str, default: Any = _REQUIRED, check: Check | None = None, length: int | None = None, doc: str = "") -> Any:
    """A key of a scenario table, declared as a dataclass field: its ``Field`` (the schema entry)
    rides in the metadata; lists become tuples (the tables are frozen)."""
    f = Field(kind, tuple(default) if isinstance(default, list) else default, check, length, doc)
    if default is _REQUIRED:
        return dc_field(metadata={"schema": f})
    return dc_field(default=f.default, metadata={"schema": f})


def table_schema(cls: type) -> dict[str, Field]:
    """The schema of a table dataclass: its keys, in order, each with its Field."""
    return {f.name: f.metadata["schema"] for f in fields(cls)}


def schema_of(config: type) -> Schema:
    """The schema of a kind's config dataclass: each of its tables' schemas, by table name."""
    hints = get_type_hints(config)
    return {f.name: table_schema(hints[f.name]) for f in fields(config)}


@dataclass(frozen=True)
class ScenarioTable:
    """``[scenario]``: what the scenario is."""

    name: str = key("string", doc="scenario name")
    kind: str = key("string", doc="what the scenario does: one of the kinds in handsim.tasks.KINDS")
    model: str = key("string", doc="MJCF scene, relative to the scenario file")
    description: str = key("string", "", doc="one line for people")
    seed: int = key("integer", 0, check=non_negative, doc="seed of the IK and of any noise")
    timestep: float = key("number", 0.0, check=between(0, 0.05), doc="physics timestep, 0 keeps the model's [s]")


@dataclass(frozen=True)
class IKTable:
    """``[ik]``: the solver and its settings."""

    solver: str = key("string", "neural", check=one_of("neural", "exact", "dls"),
                      doc="the paper's neural IK, the exact reference, or damped least squares")
    tolerance: float = key("number", 5e-4, check=between(1e-6, 0.01), doc="fingertip tolerance [m]")
    max_iterations: int = key("integer", 2000, check=between(1, 1e6), doc="learning iterations per target")
    error: str = key("string", "plain", check=one_of("plain", "modified"),
                     doc="back-propagate the plain error (the gradient) or the modified error (Gauss-Newton)")


@dataclass(frozen=True)
class RecordingTable:
    """``[recording]``: what the recording holds."""

    rate: float = key("number", 100.0, check=between(1, 10000), doc="logging rate [Hz]")
    camera: bool = key("bool", False, doc="log MuJoCo-rendered frames")
    camera_rate: float = key("number", 5.0, check=between(0.1, 60), doc="rendered frames per simulated second [Hz]")


#: The tables every kind has.
COMMON: dict[str, Mapping[str, Field]] = {"scenario": table_schema(ScenarioTable), "ik": table_schema(IKTable),
                                          "recording": table_schema(RecordingTable)}


def _type_name(v: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "a list", dict: "a table"}.get(
        type(v), type(v).__name__
    )


def _coerce(where: str, f: Field, v: Any) -> Any:
    def bad(what: str) -> ScenarioError:
        return ScenarioError(f"{where} must be {what}, got {_type_name(v)} {v!r}")

    if f.kind == "number":
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise bad("a number" + (f" ({f.doc})" if f.doc else ""))
        v = float(v)
        if not math.isfinite(v):
            raise ScenarioError(f"{where} must be a finite number, got {v!r}")
    elif f.kind == "integer":
        if isinstance(v, bool) or not isinstance(v, int):
            raise bad("an integer")
    elif f.kind == "string":
        if not isinstance(v, str):
            raise bad("a string")
    elif f.kind == "bool":
        if not isinstance(v, bool):
            raise bad("true or false")
    elif f.kind == "numbers":
        if not isinstance(v, list) or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in v):
            raise bad("a list of numbers")
        v = tuple(float(x) for x in v)
        if not all(math.isfinite(x) for x in v):
            raise ScenarioError(f"{where} must hold finite numbers, got {list(v)!r}")
        if f.length is not None and len(v) != f.length:
            raise ScenarioError(f"{where} must hold {f.length} numbers, got {len(v)}")
    elif f.kind == "strings":
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            raise bad("a list of strings")
        v = tuple(v)
    if f.check is not None and v is not None:
        problem = f.check(v)
        if problem:
            raise ScenarioError(f"{where} {problem}, got {v!r}")
    return v


def _unknown(source: str, table: str, key: str, allowed: list[str]) -> ScenarioError:
    near = difflib.get_close_matches(key, allowed, n=1)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    where = f"[{table}] " if table else ""
    return ScenarioError(f"{source}: unknown key {where}{key!r}{hint} (allowed: {', '.join(allowed)})")


def validate(source: str, raw: Mapping[str, Any], schema: Schema) -> dict[str, dict[str, Any]]:
    """Check raw TOML against a schema; returns every table with defaults filled in."""
    out: dict[str, dict[str, Any]] = {}
    for table in raw:
        if table not in schema:
            raise _unknown(source, "", table, list(schema))
    for table, keys in schema.items():
        given = raw.get(table, {})
        if not isinstance(given, dict):
            raise ScenarioError(f"{source}: {table!r} must be a table [{table}], got {_type_name(given)}")
        for key in given:
            if key not in keys:
                raise _unknown(source, table, key, list(keys))
        values: dict[str, Any] = {}
        for key, f in keys.items():
            where = f"{source}: [{table}] {key}"
            if key in given:
                values[key] = _coerce(where, f, given[key])
            elif f.default is _REQUIRED:
                raise ScenarioError(f"{where} is missing ({f.doc})")
            else:
                values[key] = f.default
        out[table] = values
    return out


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
    from handsim.tasks import KINDS  # the registry: each kind's schema, declared once

    kind = head.get("kind")
    if not isinstance(kind, str) or kind not in KINDS:
        choices = ", ".join(repr(k) for k in KINDS)
        raise ScenarioError(f"{src}: [scenario] kind must be one of {choices}, got {kind!r}")
    k = KINDS[kind]
    tables = validate(src, raw, k.schema)
    hints = get_type_hints(k.config)
    config = k.config(**{t: hints[t](**values) for t, values in tables.items()})
    model = (p.parent / config.scenario.model).resolve()
    if not model.is_file():
        raise ScenarioError(f"{src}: [scenario] model {config.scenario.model!r} does not exist (looked for {model})")
    return Scenario(p, kind, config.scenario.name, model, config.scenario.seed, config)
