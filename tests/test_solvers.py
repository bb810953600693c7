"""One interface for every solver: a scenario chooses it by name ([ik] solver), and each serves
the paper's finger and the hand's control loop."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handsim.runner import run_scenario
from ik import SOLVERS, Finger, IKResult, InputError, make_solver, solve_exact
from tests.conftest import MODELS, ROOT


def with_solver(tmp_path: Path, name: str, solver: str) -> Path:
    text = (ROOT / "scenarios" / f"{name}.toml").read_text().replace('model = "../models', f'model = "{MODELS}')
    assert "\n[ik]\n" in text
    path = tmp_path / f"{name}_{solver}.toml"
    path.write_text(text.replace("\n[ik]\n", f'\n[ik]\nsolver = "{solver}"\n'))
    return path


@pytest.mark.parametrize("solver", SOLVERS)
def test_every_solver_tracks_the_papers_curve_within_half_a_millimetre(tmp_path: Path, solver: str) -> None:
    s = run_scenario(with_solver(tmp_path, "paper_curve", solver), tmp_path / "run", show_progress=False).summary
    assert s["ok"], s["reasons"]
    assert max(t["sim_error_m"] for t in s["targets"]) <= 5e-4


@pytest.mark.parametrize("solver", ["exact", "dls"])
def test_the_grasp_controller_runs_on_any_solver(tmp_path: Path, solver: str) -> None:
    s = run_scenario(with_solver(tmp_path, "pinch_sphere", solver), tmp_path / "run", show_progress=False).summary
    assert s["ok"], s["reasons"]


@pytest.mark.parametrize("solver", SOLVERS)
def test_solve_and_track_return_the_one_result_type(paper_finger: Finger, solver: str) -> None:
    rng = np.random.default_rng(5)
    lim = paper_finger.coupled_limits
    theta = rng.uniform(lim[:, 0], lim[:, 1], size=(50, 2))
    targets = paper_finger.tip(theta)
    moved = paper_finger.tip(np.clip(theta + 0.02, lim[:, 0], lim[:, 1]))  # the next tick's targets
    ik = make_solver(solver, paper_finger, tolerance=5e-4)
    for res, goal in ((ik.solve(targets), targets), (ik.track(moved), moved)):
        assert isinstance(res, IKResult) and res.theta.shape == (50, 3) and res.solver == solver
        np.testing.assert_allclose(res.theta[:, 2], paper_finger.coupling * res.theta[:, 1], rtol=0, atol=1e-15)
        err = np.linalg.norm(paper_finger.tip(res.theta[:, :2]) - goal, axis=1)
        np.testing.assert_allclose(err, res.error, rtol=0, atol=1e-12)
        assert res.all_converged and err.max() <= 5e-4 + 1e-12
    assert solve_exact(paper_finger, moved).all_converged


def test_an_unknown_solver_is_refused_naming_the_choices(paper_finger: Finger) -> None:
    with pytest.raises(InputError, match="solver must be one of 'neural', 'exact', 'dls'"):
        make_solver("newton", paper_finger)
