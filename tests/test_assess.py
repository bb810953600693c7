"""``handsim assess``: whether the hand holds a scenario's object, how strongly and how surely,
each answer read back from its own sweep's rows; bad input refused in one line, nothing written."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from handsim.cli import main
from handsim.errors import OutputExistsError
from handsim.sweep.assess import DRAWS, FACTORS, NOISE, assess, why, wilson
from tests.conftest import ROOT

PINCH = ROOT / "scenarios" / "pinch_sphere.toml"


def rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_the_assessment_is_what_its_two_sweeps_rows_say(tmp_path: Path) -> None:
    """The pinch at 1, 2 and 4 times its mass, then pushed at twice its weight; three pose-noise
    draws. Each answer is recomputed here from results.csv: the heaviest mass held with every
    lighter one held, the count of draws held and its Wilson interval."""
    a = assess(PINCH, tmp_path / "a", factors=(1, 2, 4), draws=3, show_progress=False)
    r = a.report
    assert json.loads((tmp_path / "a" / "assessment.json").read_text()) == r
    strong = rows(tmp_path / "a" / "strength" / "results.csv")
    assert [float(x["object.mass"]) for x in strong[:3]] == pytest.approx([0.05, 0.1, 0.2], rel=1e-12)
    assert strong[3]["evaluation.perturbation_g"] == "2.0" and float(strong[3]["object.mass"]) == 0.05
    ok = [x["ok"] == "True" for x in strong]
    assert r["holds"]["ok"] == ok[0] is True and a.exit_code == 0
    assert r["strength"]["ok"] == ok[:3]
    first_false = ok[:3].index(False) if False in ok[:3] else 3
    assert r["strength"]["held_up_to_kg"] == [0.05, 0.1, 0.2][first_false - 1]
    assert (r["strength"]["first_not_held"] is None) == (first_false == 3)
    assert r["strength"]["pushed_with_twice_its_weight"]["ok"] == ok[3]
    assert r["strength"]["grip"] == "from the load"  # the shipped pinch leaves grip_force unset
    sure = rows(tmp_path / "a" / "sureness" / "results.csv")
    assert len(sure) == 3 and {x["perception.noise"] for x in sure} == {"[0.007, 0.15]"}
    assert len({x["scenario.seed"] for x in sure}) == 3, "each draw its own seed"
    k = sum(x["ok"] == "True" for x in sure)
    assert r["sureness"]["ok"] == k and r["sureness"]["wilson_95"] == list(wilson(k, 3))
    assert sum(f["count"] for f in r["sureness"]["failures"]) == 3 - k
    assert r["grasp"]["type"] == "pinch" and r["object"]["mass_kg"] == 0.05
    # an existing assessment is refused without --force or --resume; resumed, nothing is run again
    with pytest.raises(OutputExistsError):
        assess(PINCH, tmp_path / "a", factors=(1, 2, 4), draws=3, show_progress=False)
    before = (tmp_path / "a" / "sureness" / "results.csv").read_bytes()
    again = assess(PINCH, tmp_path / "a", factors=(1, 2, 4), draws=3, resume=True, show_progress=False)
    assert again.report == r and (tmp_path / "a" / "sureness" / "results.csv").read_bytes() == before


def test_a_signal_while_the_second_sweep_plans_keeps_the_first_and_says_how_to_continue(
        tmp_path: Path, monkeypatch, capsys) -> None:
    """SIGINT arriving while the sureness sweep plans its first window (``run_sweep`` raises
    ``Interrupted`` there, before it writes anything of its own): the assessment stops with 130,
    saying its finished rows are kept and how to continue, not that nothing was written (the
    strength sweep and both sweep files are on disk)."""
    import signal

    import handsim.sweep.assess as assess_module
    from handsim.errors import Interrupted
    from handsim.sweep.run import SweepOutcome

    calls: list[str] = []

    def sweep(file: Path, out_dir: Path, **kw: object) -> SweepOutcome:
        calls.append(Path(file).name)
        if len(calls) == 2:
            raise Interrupted(signal.SIGINT)
        Path(out_dir).mkdir(parents=True)
        (Path(out_dir) / "results.csv").write_text("index,ok\n")
        return SweepOutcome(Path(out_dir), 0, False, {})

    monkeypatch.setattr(assess_module, "run_sweep", sweep)
    code = main(["assess", str(PINCH), "--out", str(tmp_path / "a")])
    out, err = capsys.readouterr()
    assert code == 130 and calls == ["strength.toml", "sureness.toml"], (code, calls, err)
    assert "INTERRUPTED; the finished rows are kept in" in out and "--resume" in out, out
    assert "nothing written" not in err, err
    assert (tmp_path / "a" / "strength" / "results.csv").is_file() and (tmp_path / "a" / "sureness.toml").is_file()


def test_the_wilson_interval_matches_its_closed_form_and_holds_the_rate() -> None:
    lo, hi = wilson(19, 20)  # (p + z²/2n ± z √(p(1-p)/n + z²/4n²)) / (1 + z²/n), z = 1.96
    assert lo == pytest.approx(0.7639, abs=1e-4) and hi == pytest.approx(0.9911, abs=1e-4)
    assert wilson(0, 5)[0] == 0.0 and wilson(5, 5)[1] == 1.0 and wilson(0, 0) == (0.0, 1.0)
    for k in range(11):
        lo, hi = wilson(k, 10)
        assert lo <= k / 10 <= hi


def test_failures_are_counted_by_their_first_reason_with_its_numbers_left_out() -> None:
    assert why("perturbation twist_x: twisted with 1 × its weight × 20 mm for 1 s the object turned 94.7°; object rose") == \
        "perturbation twist_x: twisted with … × its weight × … mm for … s the object turned …°"
    assert why("object rose 0.0 mm, less than min_lift = 100 mm") == why("object rose -3.5 mm, less than min_lift = 100 mm")
    assert why("perturbation -y: pushed") == "perturbation -y: pushed"  # a direction is not a number
    assert why("refused before the run: x.toml: [object] out of reach").startswith("refused before the run: x.toml")


@pytest.mark.parametrize(("args", "message"), [
    (["scenarios/paper_curve.toml"], "needs a scenario of kind 'grasp', not 'finger_path'"),
    (["nope.toml"], "scenario file 'nope.toml' does not exist"),
    ([str(PINCH), "--masses", "2,1"], "the mass factors must start at 1"),
    ([str(PINCH), "--masses", "1,x"], "is not a comma-separated list of numbers"),
    ([str(PINCH), "--noise", "0.2,0.1"], "σ of the position (0..0.05 m)"),
    ([str(PINCH), "--draws", "0"], "must be in 1..10000"),
])
def test_bad_input_is_refused_in_one_line_and_nothing_is_written(tmp_path: Path, args: list[str], message: str,
                                                                  capsys, monkeypatch) -> None:
    monkeypatch.chdir(ROOT)
    try:
        code = main(["assess", *args, "--out", str(tmp_path / "out")])
    except SystemExit as exc:  # argparse's own refusals (a bad --masses, --draws)
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not (tmp_path / "out").exists()


def test_the_command_lines_help_names_the_assessments_own_defaults(capsys) -> None:
    """The defaults live in ``handsim.sweep.assess`` (the command passes only what is given); its
    help states them, and says the same."""
    with pytest.raises(SystemExit):
        main(["assess", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert f"default: {','.join(f'{f:g}' for f in FACTORS)}" in text
    assert f"default: {DRAWS})" in text and f"default: {NOISE[0]:g},{NOISE[1]:g}" in text
