"""The scenario format's reference tables, generated from the schema in :mod:`handsim.config.scenario`.

``docs/scenarios.md`` holds them below a marker line; ``python -m handsim.config.doc`` rewrites
that part, and a test checks that the document and the schema agree.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Any

from handsim.config.schema import REQUIRED, Field, Schema
from handsim.tasks import SCHEMAS

__all__ = ["MARKER", "reference", "update"]

MARKER = "<!-- The tables below are generated from handsim/tasks/schemas.py by `python -m handsim.config.doc`. -->"
DOC = Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"
_UNIT = re.compile(r"\s*\[([^\[\]]+)\]\s*$")
_TYPES = {"number": "float", "integer": "integer", "string": "string", "bool": "boolean", "numbers": "list of floats",
          "strings": "list of strings"}


def _toml(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return str(v)


def _row(key: str, f: Field) -> str:
    m = _UNIT.search(f.doc)
    unit, meaning = (m.group(1), f.doc[: m.start()]) if m else ("", f.doc)
    kind = _TYPES[f.kind] + (f" ({f.length})" if f.length else "")
    default = "required" if f.default is REQUIRED else ("none" if f.default is None else f"`{_toml(f.default)}`")
    allowed = f.check.allowed if f.check is not None else ""
    return f"| `{key}` | {kind} | {unit} | {default} | {allowed} | {meaning} |"


def _table(name: str, fields: dict[str, Field] | Any) -> list[str]:
    out = [f"#### `[{name}]`", "", "| key | type | unit | default | allowed | meaning |", "|---|---|---|---|---|---|"]
    return out + [_row(k, f) for k, f in fields.items()] + [""]


def reference(schemas: dict[str, Schema] = SCHEMAS) -> str:
    """Markdown: the tables every kind shares, then each kind's own."""
    kinds = list(schemas)
    shared = [t for t in schemas[kinds[0]] if all(schemas[k].get(t) == schemas[kinds[0]][t] for k in kinds)]
    lines = ["### Tables of every kind", ""]
    for t in shared:
        lines += _table(t, schemas[kinds[0]][t])
    for k in kinds:
        lines += [f"### Tables of `kind = \"{k}\"`", ""]
        for t, fields in schemas[k].items():
            if t not in shared:
                lines += _table(t, fields)
    return "\n".join(lines).rstrip() + "\n"


def update(path: Path = DOC) -> bool:
    """Rewrite the generated part of ``path``; True if it changed."""
    text = path.read_text()
    if MARKER not in text:
        raise SystemExit(f"{path} has no marker line {MARKER!r}")
    new = text[: text.index(MARKER) + len(MARKER)] + "\n\n" + reference()
    if new != text:
        path.write_text(new)
    return new != text


if __name__ == "__main__":
    print(f"{DOC}: {'updated' if update() else 'up to date'}")
    sys.exit(0)
