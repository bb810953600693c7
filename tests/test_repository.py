"""The repository keeps its promises to a new user: the README's two commands exist, CI runs the
same test command, and every scenario file shipped is valid."""

from __future__ import annotations

import re

import pytest

from handsim.scenario import load_scenario
from tests.conftest import ROOT


def test_readme_commands_are_make_targets_and_ci_runs_the_readme_test_command() -> None:
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"## Two commands.*?```bash\n(.*?)```", readme, re.S)
    assert block, "the README's 'Two commands' section has a bash block"
    commands = [line.split("#")[0].strip() for line in block.group(1).splitlines() if line.strip()]
    assert commands == ["make demo", "make test"]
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
