"""The repository keeps its promises to a new user: the README's two commands exist, CI runs the
same test command, and every scenario file shipped is valid."""

from __future__ import annotations

import re

import pytest

from handsim.config.scenario import load_scenario
from tests.conftest import ROOT


def test_readme_commands_are_make_targets_and_ci_runs_the_readme_test_command() -> None:
    """What matters, not the headings: the README gives the main job and the tests as two
    commands in one block, both are Makefile targets, and CI runs the same test command."""
    readme = (ROOT / "README.md").read_text()
    blocks = [[line.split("#")[0].strip() for line in b.splitlines() if line.strip()]
              for b in re.findall(r"```bash\n(.*?)```", readme, re.S)]
    assert ["make demo", "make test"] in blocks, "a block of exactly the two set-up commands"
    makefile = (ROOT / "Makefile").read_text()
    for target in ("demo", "test"):
        assert re.search(rf"^{target}:", makefile, re.M), target
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()
          if line.strip() and not line.startswith("#")]
    assert "make test" in ci


@pytest.mark.parametrize("path", sorted((ROOT / "scenarios").glob("*.toml")), ids=lambda p: p.name)
def test_every_shipped_scenario_is_valid(path) -> None:
    scenario = load_scenario(path)
    assert scenario.model.is_file()
