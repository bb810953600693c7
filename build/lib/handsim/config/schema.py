"""The schema machinery of scenario files: a key's declaration (``Field``), plausibility checks,
table dataclasses whose fields carry their keys, and validation of raw TOML against a schema.

The bottom of the configuration: it imports nothing of handsim but its errors, so that every task
kind's tables (``handsim.tasks.schemas``) and the loader (``handsim.config.scenario``) build on it
without a cycle.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from dataclasses import field as dc_field
from typing import Any, get_type_hints

from handsim.errors import ScenarioError

__all__ = ["Field", "Check", "Schema", "key", "table_schema", "schema_of", "validate", "positive", "non_negative",
           "all_positive", "between", "one_of", "coerce", "REQUIRED"]

REQUIRED = object()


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
    default: Any = REQUIRED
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

def key(kind: str, default: Any = REQUIRED, check: Check | None = None, length: int | None = None, doc: str = "") -> Any:
    """A key of a scenario table, declared as a dataclass field: its ``Field`` (the schema entry)
    rides in the metadata; lists become tuples (the tables are frozen)."""
    f = Field(kind, tuple(default) if isinstance(default, list) else default, check, length, doc)
    if default is REQUIRED:
        return dc_field(metadata={"schema": f})
    return dc_field(default=f.default, metadata={"schema": f})


def table_schema(cls: type) -> dict[str, Field]:
    """The schema of a table dataclass: its keys, in order, each with its Field."""
    return {f.name: f.metadata["schema"] for f in fields(cls)}


def schema_of(config: type) -> Schema:
    """The schema of a kind's config dataclass: each of its tables' schemas, by table name."""
    hints = get_type_hints(config)
    return {f.name: table_schema(hints[f.name]) for f in fields(config)}


def _type_name(v: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "a list", dict: "a table"}.get(
        type(v), type(v).__name__
    )


def coerce(where: str, f: Field, v: Any) -> Any:
    """A value of key ``f`` checked and converted (numbers to float, lists to tuples); ``where``
    names it in the ScenarioError."""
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
                values[key] = coerce(where, f, given[key])
            elif f.default is REQUIRED:
                raise ScenarioError(f"{where} is missing ({f.doc})")
            else:
                values[key] = f.default
        out[table] = values
    return out
