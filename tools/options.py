"""The tools' command lines: ``-h``/``--help`` prints the tool's docstring, and an option it does
not know is refused (it would otherwise be taken for the output directory and created)."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path


def checked(argv: list[str], doc: str | None, prog: str, usage: str, known: tuple[str, ...] = ()) -> int | None:
    """None where ``argv`` holds only ``known`` options (and positional arguments); else the exit
    code: 0 after printing ``doc`` for ``-h``/``--help``, 2 after naming an unknown option."""
    if {"-h", "--help"} & set(argv):
        print(doc or usage)
        return 0
    unknown = [a for a in argv if a.startswith("-") and a not in known]
    if unknown:
        print(f"{prog}: unknown option {unknown[0]!r}; usage: {usage}", file=sys.stderr)
        return 2
    return None


def output_dir(argv: list[str], prefix: str) -> Path:
    """The tool's output directory: its first argument, else a new temporary one named ``prefix``…; made."""
    out = Path(argv[0]) if argv else Path(tempfile.mkdtemp(prefix=prefix))
    out.mkdir(parents=True, exist_ok=True)
    return out
