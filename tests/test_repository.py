"""The repository keeps its promises to a new user: the README's two commands exist, CI runs the
same test command, and every scenario file shipped is valid."""

from __future__ import annotations

import re
from pathlib import Path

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


def test_the_package_list_holds_every_package_of_the_tree() -> None:
    """pyproject lists the packages by name (the models ride along as handsim.models): a new
    subpackage missing from the list would be missing from a wheel."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for top in ("ik", "handsim") for p in (ROOT / top).rglob("__init__.py")}
    models = {"handsim.models", *(f"handsim.models.{d.name}" for d in (ROOT / "models").iterdir() if d.is_dir())}
    assert listed == found | models


def test_a_built_wheel_runs_every_command_outside_the_source_tree(tmp_path) -> None:
    """``pip install .`` (not editable), as a Ray cluster's nodes install it: the wheel, installed
    into a directory of its own and run from elsewhere, finds its subpackages and its models; a
    shipped scenario copied out of the repository still finds its model (the installed one), and
    runs, and is assessed (`handsim assess`, its sweeps made from it)."""
    import os
    import shutil
    import subprocess
    import sys

    wheels, site = tmp_path / "wheels", tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", str(wheels),
                    str(ROOT)], check=True, capture_output=True)
    (wheel,) = wheels.glob("handsim-*.whl")
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site), str(wheel)],
                   check=True, capture_output=True)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    shutil.copy(ROOT / "scenarios" / "pinch_sphere.toml", elsewhere / "pinch.toml")
    env = {**os.environ, "PYTHONPATH": str(site)}

    def handsim(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "handsim", *args], cwd=elsewhere, env=env, capture_output=True,
                              text=True, timeout=300)

    where = subprocess.run([sys.executable, "-c", "import handsim.paths as p; print(p.MODELS_DIR)"], cwd=elsewhere, env=env,
                           capture_output=True, text=True, check=True).stdout.strip()
    assert where.startswith(str(site)), where
    ik = handsim("ik", "0.08", "0.04", "--json")
    assert ik.returncode == 0 and '"converged": true' in ik.stdout, ik.stderr
    run = handsim("run", "pinch.toml", "--out", "run")
    assert run.returncode == 0 and "Traceback" not in run.stderr, run.stderr
    assert (elsewhere / "run" / "recording.rrd").is_file() and (elsewhere / "run" / "summary.json").is_file()
    assess = handsim("assess", "pinch.toml", "--out", "assess", "--masses", "1", "--draws", "1")
    assert assess.returncode == 0 and "Traceback" not in assess.stderr, assess.stderr
    assert (elsewhere / "assess" / "assessment.json").is_file() and (elsewhere / "assess" / "strength.toml").is_file()


@pytest.mark.parametrize("tool", ["unseen", "assessments", "capacity", "library", "lift_load", "grasp_range", "plan_digest",
                                  "landing"])
def test_a_tools_unknown_option_is_refused_not_taken_for_its_output_directory(tool: str, tmp_path: Path,
                                                                              monkeypatch, capsys) -> None:
    """``python -m tools.X --bogus`` once created a directory named ``--bogus`` and ran: each tool
    that takes an output directory refuses an option it does not know (exit 2, naming it and its
    usage) and prints its docstring for ``--help`` (exit 0), creating nothing (tools.library once ran on
    ``--help``, writing into a directory of that name)."""
    import importlib

    module = importlib.import_module(f"tools.{tool}")
    monkeypatch.chdir(tmp_path)
    assert module.main(["--bogus"]) == 2
    assert "unknown option '--bogus'" in capsys.readouterr().err
    assert module.main(["--help"]) == 0
    assert capsys.readouterr().out.strip() == (module.__doc__ or "").strip()
    assert list(tmp_path.iterdir()) == []
