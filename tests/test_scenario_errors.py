"""Bad scenario input ends in exit code 2 and one line naming what is wrong; nothing is written."""

from __future__ import annotations

from pathlib import Path

import pytest

from handsim.cli import main
from tests.conftest import ROOT

PAPER = (ROOT / "scenarios" / "paper_curve.toml").read_text()
MODEL_LINE = 'model = "../models/finger/scene.xml"'


def scenario(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text.replace(MODEL_LINE, f'model = "{ROOT / "models" / "finger" / "scene.xml"}"'))
    return p


def run(path: Path | str, out: Path, capsys) -> tuple[int, str]:
    """In-process (fast): an escaping exception would fail the test, as a traceback would."""
    code = main(["run", str(path), "--out", str(out)])
    return code, capsys.readouterr().err


def edit(old: str, new: str) -> str:
    assert old in PAPER, old
    return PAPER.replace(old, new)


CASES = {
    "missing file": (None, "does not exist"),
    "empty file": ("", "is empty"),
    "binary file": ("\x00\x01binary\xff", "is not UTF-8 text (TOML expected)"),
    "prose, not TOML": ("These are my notes about the finger.\n", "is not valid TOML"),
    "TOML syntax error names the line": (
        edit("points = 21", "points = = 21"),
        f"at line {PAPER.splitlines().index(next(x for x in PAPER.splitlines() if x.startswith('points'))) + 1}",
    ),
    "misspelt key suggests the nearest": (edit("tolerance = 5e-4 ", "tolerence = 5e-4 "), "did you mean 'tolerance'?"),
    "unknown table": (PAPER + "\n[physics]\ngravity = 1\n", "unknown key 'physics'"),
    "wrong type": (edit("points = 21", 'points = "many"'), "[path] points must be an integer, got a string 'many'"),
    "zero tolerance": (edit("tolerance = 5e-4 ", "tolerance = 0.0 "), "[ik] tolerance must be in"),
    "negative length": (PAPER + '\n[finger]\nlengths = [0.05, -0.03, 0.025]\n', "[finger] lengths must all be > 0"),
    "coupling outside (0, 1.5]": (PAPER + "\n[finger]\ncoupling = 1.7\n", "[finger] coupling must be in (0, 1.5]"),
    "model missing": (edit(MODEL_LINE, 'model = "nowhere.xml"'), "model 'nowhere.xml' does not exist"),
    "unknown finger lists the valid ones": (PAPER + '\n[finger]\nname = "index"\n', "no finger 'index'; fingers are: ''"),
    "unreachable target": (edit("x_start = 0.100 ", "x_start = 0.150 "), "reachable distances are"),
    "NaN in a target": (edit("x_start = 0.100 ", "x_start = nan "), "[path] x_start must be a finite number"),
    "missing required key": (edit(MODEL_LINE, ""), "[scenario] model is missing"),
    "unknown kind": (edit('kind = "finger_path"', 'kind = "dance"'), "kind must be one of"),
    "a grasp on a model with no hand": (
        '[scenario]\nkind = "grasp"\n' + MODEL_LINE + '\n[object]\nshape = "sphere"\nsize = [0.03]\nmass = 0.1\n',
        "has no palm (a body welded to a mocap target), no table (a geom named 'table'): kind 'grasp' needs a hand's "
        "grasp scene"),
}


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_bad_scenario_exits_2_with_one_line_and_writes_nothing(case: str, tmp_path: Path, capsys) -> None:
    text, message = CASES[case]
    if text is None:
        path = tmp_path / "nope.toml"
    elif isinstance(text, str) and "\x00" in text:
        path = tmp_path / "bin.toml"
        path.write_bytes(text.encode("latin-1"))
    else:
        path = scenario(tmp_path, text)
    out = tmp_path / "out"
    code, err = run(path, out, capsys)
    assert code == 2, (code, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert message in lines[0], lines[0]
    assert not out.exists()


def test_scenario_file_that_is_a_directory_is_refused(tmp_path: Path, capsys) -> None:
    code, err = run(tmp_path, tmp_path / "out", capsys)
    assert code == 2 and "is not a file" in err


def test_kind_of_the_wrong_type_is_refused(tmp_path: Path, capsys) -> None:
    """Found by the fuzz test: a list as [scenario] kind once raised TypeError."""
    path = scenario(tmp_path, PAPER.replace('kind = "finger_path"', "kind = []"))
    code, err = run(path, tmp_path / "out", capsys)
    assert code == 2 and "kind must be one of" in err


def test_a_loaded_scenario_is_typed_frozen_and_filled_with_defaults() -> None:
    """The loader builds one frozen dataclass per table once; nothing downstream reads string keys
    or changes what was loaded."""
    import dataclasses

    from handsim.config.scenario import load_scenario
    from handsim.tasks.schemas import GraspConfig, MotionTable, ObjectTable

    s = load_scenario(ROOT / "scenarios" / "pinch_sphere.toml")
    assert isinstance(s.config, GraspConfig) and isinstance(s.config.object, ObjectTable)
    assert s.config.object.size == (0.02,) and s.config.grasp.fingers == ("index", "thumb")
    assert s.config.motion.settle == MotionTable().settle == 0.2  # not in the file: the default
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.config.object.mass = 1.0  # type: ignore[misc]
