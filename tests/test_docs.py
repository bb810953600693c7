"""The documentation tells the truth: the README's code runs, its links resolve, and the scenario
reference names exactly the keys the schema accepts."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from handsim.config.doc import DOC, MARKER, reference
from handsim.tasks import SCHEMAS
from tests.conftest import ROOT

README = (ROOT / "README.md").read_text()
SNIPPETS = [(doc, code) for doc in ("README.md", "docs/api.md")
            for code in re.findall(r"```python\n(.*?)```", (ROOT / doc).read_text(), re.S)]


def test_readme_has_python_snippets() -> None:
    assert sum(doc == "README.md" for doc, _ in SNIPPETS) >= 2 and sum(doc == "docs/api.md" for doc, _ in SNIPPETS) >= 4


@pytest.mark.parametrize("index", range(len(SNIPPETS)), ids=lambda i: f"{SNIPPETS[i][0]}-{i}")
def test_every_readme_python_snippet_runs_as_written(index: int) -> None:
    """The README's and docs/api.md's snippets, from the repository's root."""
    res = subprocess.run([sys.executable, "-c", SNIPPETS[index][1]], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip(), "each snippet prints what it shows"


@pytest.mark.parametrize("doc", [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))], ids=lambda p: p.name)
def test_every_relative_link_resolves(doc) -> None:
    for target in re.findall(r"\]\(([^)#\s]+)", doc.read_text()):
        if not re.match(r"[a-z]+://", target):
            assert (doc.parent / target).exists(), f"{doc.name} links to {target}, which does not exist"


def _documented_keys() -> dict[str, set[tuple[str, str]]]:
    """{kind or 'every': {(table, key)}} from the reference tables of docs/scenarios.md."""
    out: dict[str, set[tuple[str, str]]] = {}
    section = table = None
    for line in DOC.read_text().split(MARKER, 1)[1].splitlines():
        if m := re.match(r'### Tables of (?:every kind|`kind = "(\w+)"`)', line):
            section = m.group(1) or "every"
            out[section] = set()
        elif m := re.match(r"#### `\[(\w+)\]`", line):
            table = m.group(1)
        elif (m := re.match(r"\| `(\w+)` \|", line)) and section and table:
            out[section].add((table, m.group(1)))
    return out


def test_scenario_doc_names_exactly_the_schemas_keys() -> None:
    documented = _documented_keys()
    for kind, schema in SCHEMAS.items():
        keys = {(t, k) for t, fields in schema.items() for k in fields}
        assert documented["every"] | documented[kind] == keys, kind


def test_scenario_doc_reference_is_generated_from_the_current_schema() -> None:
    text = DOC.read_text()
    assert text.split(MARKER, 1)[1].strip() == reference().strip(), "run: python -m handsim.config.doc"
