"""Scenario files: TOML, read with the standard library, validated against a schema.

Every mistake ends in one ScenarioError naming the file, the key, what was given and what is
allowed. Paths inside a scenario (``model``) are relative to the scenario file.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from handsim.errors import ScenarioError

__all__ = ["Field", "Scenario", "load_scenario", "SCHEMAS", "validate"]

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

_COMMON: dict[str, Mapping[str, Field]] = {
    "scenario": {
        "name": Field("string", doc="scenario name"),
        "kind": Field("string", check=one_of("finger_path", "grasp"), doc="what the scenario does"),
        "description": Field("string", "", doc="one line for people"),
        "model": Field("string", doc="MJCF scene, relative to the scenario file"),
        "seed": Field("integer", 0, check=non_negative, doc="seed of the IK and of any noise"),
        "timestep": Field("number", 0.0, check=between(0, 0.05), doc="physics timestep, 0 keeps the model's [s]"),
    },
    "ik": {
        "tolerance": Field("number", 5e-4, check=between(1e-6, 0.01), doc="fingertip tolerance [m]"),
        "max_iterations": Field("integer", 2000, check=between(1, 1e6), doc="learning iterations per target"),
        "error": Field("string", "plain", check=one_of("plain", "modified"),
                       doc="back-propagate the plain error (the gradient) or the modified error (Gauss-Newton)"),
    },
    "recording": {
        "rate": Field("number", 100.0, check=between(1, 10000), doc="logging rate [Hz]"),
        "camera": Field("bool", False, doc="log MuJoCo-rendered frames"),
        "camera_rate": Field("number", 5.0, check=between(0.1, 60), doc="rendered frames per simulated second [Hz]"),
    },
}

FINGER_PATH: Schema = {
    **_COMMON,
    "finger": {
        "name": Field("string", "", doc="finger in the model ('' for the single finger)"),
        "lengths": Field("numbers", None, check=all_positive, length=3, doc="override (l1, l2, l3) [m]"),
        "coupling": Field("number", None, check=between(0, 1.5, lo_open=True), doc="override λ"),
    },
    "path": {
        "curve": Field("string", "paper", check=one_of("paper", "points"), doc="eq. (10) or explicit points"),
        "coefficients": Field("numbers", [-13.53, 0.86, 0.06], length=3, doc="(a, b, c) of y = a x² + b x + c [m]"),
        "x_start": Field("number", 0.100, doc="first x [m]"),
        "x_end": Field("number", 0.0, doc="last x [m]"),
        "points": Field("integer", 21, check=between(2, 100000), doc="number of targets on the curve"),
        "xy": Field("numbers", None, doc="explicit targets x0, y0, x1, y1, ... [m] when curve = 'points'"),
    },
    "control": {
        "settle_tolerance": Field("number", 1e-6, check=between(1e-9, 1e-3), doc="tip within this of the IK pose [m]"),
        "settle_speed": Field("number", 1e-3, check=positive, doc="joint speeds below this [rad/s]"),
        "min_hold": Field("number", 0.05, check=non_negative, doc="hold each target at least [s]"),
        "max_hold": Field("number", 1.0, check=positive, doc="hold each target at most [s]"),
    },
    "success": {
        "max_sim_error": Field("number", 5e-4, check=positive, doc="simulated tip within this of each target [m]"),
    },
}

HAND_FINGERS = ("index", "middle", "ring", "little", "thumb")


_HAND = ", ".join(repr(f) for f in HAND_FINGERS)
fingers_of_hand = Check(f"distinct names of {_HAND}",
                        lambda v: bool(v) and len(set(v)) == len(v) and all(f in HAND_FINGERS for f in v),
                        f"must list distinct fingers of {_HAND}")
pair = Check("[min, max] with 0 <= min < max", lambda v: 0 <= v[0] < v[1])


GRASP: Schema = {
    **_COMMON,
    "object": {
        "shape": Field("string", check=one_of("cylinder", "sphere", "box"), doc="object shape"),
        "size": Field("numbers", check=all_positive,
                      doc="cylinder: (radius, half_length), axis along y; sphere: (radius,); box: (hx, hy, hz) [m]"),
        "mass": Field("number", check=positive, doc="mass [kg]"),
        "friction": Field("number", 1.0, check=non_negative, doc="sliding friction coefficient"),
        "position": Field("numbers", [0.0, 0.0], length=2, doc="(x, y) of its centre on the table [m]"),
    },
    "grasp": {
        "fingers": Field("strings", list(HAND_FINGERS), check=fingers_of_hand, doc="fingers that close on the object"),
        "grip_force": Field("number", 2.0, check=between(0, 50, lo_open=True), doc="normal force of each finger [N]"),
        "clearance": Field("number", 0.01, check=between(0, 0.05), doc="pre-contact distance from the surface [m]"),
        "gap": Field("numbers", [0.003, 0.03], length=2, check=pair, doc="palm height above the object, searched [m]"),
        "palm_offset": Field("number", 0.03, check=between(0, 0.1), doc="palm x offset over the object, searched ± [m]"),
        "contact_angle_max": Field("number", 1.0, check=between(0, 1.4), doc="contact below the equator up to [rad]"),
    },
    "motion": {
        "approach_height": Field("number", 0.08, check=between(0, 0.3), doc="palm starts this high above the grasp [m]"),
        "settle": Field("number", 0.2, check=non_negative, doc="duration of the settle phase, the hand high and open [s]"),
        "descend": Field("number", 0.6, check=positive, doc="duration of the palm's descent to the grasp pose [s]"),
        "close": Field("number", 0.8, check=positive, doc="duration of the fingers' approach paths [s]"),
        "squeeze": Field("number", 0.4, check=positive, doc="duration of the squeeze to the planned forces [s]"),
        "lift_height": Field("number", 0.12, check=between(0, 0.3), doc="how far the palm rises [m]"),
        "lift": Field("number", 1.0, check=positive, doc="duration of the lift [s]"),
        "hold": Field("number", 2.0, check=non_negative, doc="duration of the hold, the palm still [s]"),
        "control_rate": Field("number", 100.0, check=between(1, 1000), doc="IK and servo targets per second [Hz]"),
    },
    "success": {
        "min_lift": Field("number", 0.10, check=non_negative, doc="object raised at least [m]"),
        "max_slip": Field("number", 0.005, check=positive, doc="object moves relative to the palm during the hold at most [m]"),
        "max_penetration": Field("number", 0.002, check=positive, doc="deepest contact penetration [m]"),
    },
}

SCHEMAS: dict[str, Schema] = {"finger_path": FINGER_PATH, "grasp": GRASP}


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
        v = [float(x) for x in v]
        if not all(math.isfinite(x) for x in v):
            raise ScenarioError(f"{where} must hold finite numbers, got {v!r}")
        if f.length is not None and len(v) != f.length:
            raise ScenarioError(f"{where} must hold {f.length} numbers, got {len(v)}")
    elif f.kind == "strings":
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            raise bad("a list of strings")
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
    for table, fields in schema.items():
        given = raw.get(table, {})
        if not isinstance(given, dict):
            raise ScenarioError(f"{source}: {table!r} must be a table [{table}], got {_type_name(given)}")
        for key in given:
            if key not in fields:
                raise _unknown(source, table, key, list(fields))
        values: dict[str, Any] = {}
        for key, f in fields.items():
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
    """A validated scenario: its tables with defaults filled in, and resolved paths."""

    path: Path
    kind: str
    name: str
    model: Path
    seed: int
    tables: dict[str, dict[str, Any]] = field(repr=False)

    def __getitem__(self, table: str) -> dict[str, Any]:
        return self.tables[table]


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
    head = raw.get("scenario")
    if not isinstance(head, dict):
        raise ScenarioError(f"{p}: missing the [scenario] table (with name, kind and model)")
    kind = head.get("kind")
    if not isinstance(kind, str) or kind not in SCHEMAS:
        choices = ", ".join(repr(k) for k in SCHEMAS)
        raise ScenarioError(f"{p}: [scenario] kind must be one of {choices}, got {kind!r}")
    tables = validate(str(p), raw, SCHEMAS[kind])
    model = (p.parent / tables["scenario"]["model"]).resolve()
    if not model.is_file():
        raise ScenarioError(f"{p}: [scenario] model {tables['scenario']['model']!r} does not exist (looked for {model})")
    return Scenario(p, kind, tables["scenario"]["name"], model, tables["scenario"]["seed"], tables)
