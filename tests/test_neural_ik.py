"""The paper's neural IK: convergence, agreement with the exact solver, the gradient, robustness."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from handsim.curves import paper_curve
from ik import Finger, NeuralIK, UnreachableTargetError, solve_exact
from ik.neural import Networks, gradient, objective
from tests.conftest import FINGER_SCENE, random_theta12

TOL = 5e-4  # [m], the paper's ±0.5 mm
FINGERS = [
    Finger.from_mjcf(FINGER_SCENE),
    Finger((0.045, 0.025, 0.020), 0.75, name="short"),
    Finger((0.060, 0.035, 0.022), 0.45, name="long"),
]


def joint_bound(finger: Finger, *thetas: np.ndarray) -> np.ndarray:
    """(N,) joint-space distance [rad] a tip error of TOL can account for: TOL / σ_min(J), at the
    worse of the given configurations, with a factor 2 for the curvature between them; where the
    finger is nearly straight (σ_min → 0 at PIP = 0, its joint limit) the reach's own curvature
    bounds it instead: bending PIP by δ from straight shortens the reach by k δ² (k from the
    kinematics, ~0.024 m/rad² for these fingers), so δ ≤ √(TOL / k), again with a factor 2."""
    smin = np.min([np.linalg.svd(finger.jacobian(t[:, :2]), compute_uv=False)[:, -1] for t in thetas], axis=0)
    h = 1e-3  # [rad] the reach's second difference about the straight finger
    reach = np.hypot(*finger.tip(np.array([[0.0, -h], [0.0, 0.0], [0.0, h]])).T)
    k = -(reach[0] - 2 * reach[1] + reach[2]) / (2 * h * h)
    with np.errstate(divide="ignore"):
        first_order = 2 * TOL / smin
    return np.minimum(first_order, 2 * np.sqrt(TOL / k))


def assert_agrees_with_exact(finger: Finger, res, targets: np.ndarray) -> None:
    assert res.converged.all(), f"{(~res.converged).sum()} of {len(res)} did not converge"
    assert res.error.max() <= TOL
    np.testing.assert_allclose(finger.tip(res.theta[:, :2]), targets, atol=TOL)  # reported error is honest
    np.testing.assert_array_equal(res.theta[:, 2], finger.coupling * res.theta[:, 1])
    assert finger.within_limits(res.theta).all()
    exact = solve_exact(finger, targets).theta
    gap = np.linalg.norm(res.theta[:, :2] - exact[:, :2], axis=1)
    assert np.all(gap <= joint_bound(finger, res.theta, exact))


@pytest.mark.parametrize("finger", FINGERS, ids=lambda f: f.name)
def test_cold_batched_neural_ik_converges_on_every_reachable_target(finger: Finger) -> None:
    rng = np.random.default_rng(20)
    targets = finger.tip(random_theta12(finger, 2000, rng))
    res = NeuralIK(finger, tolerance=TOL, seed=1).solve(targets)
    assert_agrees_with_exact(finger, res, targets)


@pytest.mark.parametrize("finger", FINGERS, ids=lambda f: f.name)
def test_warm_started_networks_converge_on_the_next_tick(finger: Finger) -> None:
    rng = np.random.default_rng(21)
    theta = random_theta12(finger, 2000, rng)
    solver = NeuralIK(finger, tolerance=TOL, seed=2)
    solver.solve(finger.tip(theta))
    lim = finger.coupled_limits
    moved = np.clip(theta + rng.normal(0, 0.05, theta.shape), lim[:, 0], lim[:, 1])  # next control tick
    targets = finger.tip(moved)
    res = solver.solve(targets, warm_start=True)
    assert_agrees_with_exact(finger, res, targets)


@pytest.mark.parametrize("finger", FINGERS, ids=lambda f: f.name)
def test_path_of_arbitrary_successive_targets_converges(finger: Finger) -> None:
    rng = np.random.default_rng(22)
    targets = finger.tip(random_theta12(finger, 150, rng))  # large jumps between targets
    res = NeuralIK(finger, tolerance=TOL, seed=3).solve_path(targets)
    assert_agrees_with_exact(finger, res, targets)


def test_several_fingers_are_solved_in_one_batch() -> None:
    rng = np.random.default_rng(23)
    fingers = [FINGERS[i % 3] for i in range(600)]
    targets = np.array([f.tip(random_theta12(f, 1, rng))[0] for f in fingers])
    res = NeuralIK(fingers, tolerance=TOL).solve(targets)
    assert res.converged.all() and res.error.max() <= TOL
    for k, f in enumerate(FINGERS):
        rows = slice(k, None, 3)
        np.testing.assert_array_equal(res.theta[rows, 2], f.coupling * res.theta[rows, 1])
        np.testing.assert_allclose(f.tip(res.theta[rows, :2]), targets[rows], atol=TOL)


@pytest.mark.parametrize("points", [21, 41])
def test_paper_curve_assigned_successively_is_within_half_a_millimetre(points: int) -> None:
    finger = FINGERS[0]
    targets = paper_curve(points)  # eq. (10), x from 0.100 to 0 m
    res = NeuralIK(finger, tolerance=TOL).solve_path(targets)
    assert_agrees_with_exact(finger, res, targets)
    assert np.abs(finger.tip(res.theta[:, :2]) - targets).max() <= TOL  # per axis, as the paper states it


def test_same_seed_gives_identical_solutions() -> None:
    finger = FINGERS[0]
    targets = finger.tip(random_theta12(finger, 200, np.random.default_rng(24)))
    a = NeuralIK(finger, seed=7).solve(targets)
    b = NeuralIK(finger, seed=7).solve(targets)
    np.testing.assert_array_equal(a.theta, b.theta)
    np.testing.assert_array_equal(a.iterations, b.iterations)


def test_backpropagated_gradient_matches_finite_differences() -> None:
    rng = np.random.default_rng(25)
    finger = FINGERS[0]
    n = 20
    # include joint-limit violations so the penalty's gradient is checked too
    net = Networks.from_layers(rng.normal(0, 1, (n, 5, 3)), rng.normal(0, 0.5, (n, 3, 6)), rng.normal(0, 0.8, (n, 2, 4)))
    targets = finger.tip(random_theta12(finger, n, rng))
    g = gradient(net, targets, finger, slopes=1.7)
    h = 1e-6
    for name in ("w1", "w2", "w3"):
        w = getattr(net, name)
        fd = np.zeros_like(w)
        for idx in np.ndindex(w.shape[1:]):
            plus, minus = net.copy(), net.copy()
            getattr(plus, name)[(slice(None),) + idx] += h
            getattr(minus, name)[(slice(None),) + idx] -= h
            fd[(slice(None),) + idx] = (objective(plus, targets, finger, 1.7) - objective(minus, targets, finger, 1.7)) / (2 * h)
        # central differences: error ~h²·|J'''| + eps·J/h; J ~ 1e-3 m², so ~1e-12 absolute
        np.testing.assert_allclose(getattr(g, name), fd, rtol=1e-5, atol=1e-10)


def test_modified_error_step_moves_the_joints_by_the_gauss_newton_step() -> None:
    """The modified error's weight direction g realises, to first order, the joint step
    Δθ = J⁻¹ e that makes the linearised fingertip error vanish (no limit active here)."""
    from ik import neural
    from ik.finger import finger_arrays

    rng = np.random.default_rng(26)
    finger = FINGERS[0]
    n = 8
    solver = NeuralIK(finger, error="modified")
    theta = random_theta12(finger, n, rng) * 0.8 + 0.1  # well inside the limits
    targets = finger.tip(theta) + rng.normal(0, 2e-3, (n, 2))
    rows = neural._rows(finger_arrays(finger, n), targets)
    z = neural._inputs(rows)
    net = solver._init(rows)
    p = neural._forward(net, z, solver._slopes, rows)
    assert not p.active.any()
    g, v = neural._modified_error_step(net, z, p, rows)
    gauss_newton = np.linalg.solve(finger.jacobian(p.theta), p.e[:, :, None])[:, :, 0]  # J Δθ = e
    eps = 1e-7
    q = neural._forward(neural.Networks(net.w - eps * g.w), z, solver._slopes, rows)
    # forward differences: error ~eps·|θ''|·|g|² relative to the step, ~1e-5 here
    np.testing.assert_allclose((q.theta - p.theta) / eps, gauss_newton, rtol=1e-4, atol=1e-9)
    np.testing.assert_allclose((p.residual - q.residual) / eps, v, rtol=1e-4, atol=1e-9)


@pytest.mark.parametrize("finger", FINGERS, ids=lambda f: f.name)
def test_modified_error_converges_on_every_reachable_target(finger: Finger) -> None:
    rng = np.random.default_rng(27)
    targets = finger.tip(random_theta12(finger, 2000, rng))
    res = NeuralIK(finger, tolerance=TOL, seed=1, error="modified").solve(targets)
    assert_agrees_with_exact(finger, res, targets)


def test_tracking_five_fingers_converges_every_tick() -> None:
    """The control-loop path (track, five rows, the small-N kernels) on a moving target per finger."""
    rng = np.random.default_rng(28)
    fingers = [FINGERS[i % 3] for i in range(5)]
    solver = NeuralIK(fingers, tolerance=TOL, error="modified")
    start = np.array([random_theta12(f, 1, rng)[0] * 0.5 + 0.3 for f in fingers])
    for k in range(50):
        theta = start + 0.004 * k  # ~0.2 mm of fingertip per tick
        targets = np.array([f.tip(t[None])[0] for f, t in zip(fingers, theta)])
        res = solver.track(targets)
        assert res.converged.all() and res.error.max() <= TOL
        for f, row, t in zip(fingers, res.theta, targets):
            np.testing.assert_allclose(f.tip(row[None, :2])[0], t, atol=TOL)
            assert row[2] == f.coupling * row[1]


def test_unreachable_targets_are_refused_or_reported_never_solved() -> None:
    finger = FINGERS[0]
    targets = [[0.07, 0.05], [0.3, 0.0]]
    with pytest.raises(UnreachableTargetError, match="target 1"):
        NeuralIK(finger).solve(targets)
    res = NeuralIK(finger, max_iterations=100).solve(targets, best_effort=True)
    assert res.converged.tolist() == [True, False]


def test_nan_target_is_refused() -> None:
    with pytest.raises(ValueError, match="finite"):
        NeuralIK(FINGERS[0]).solve([[np.nan, 0.05]])


@settings(max_examples=60, deadline=None)
@given(
    xy=st.lists(st.tuples(st.floats(-0.2, 0.2), st.floats(-0.2, 0.2)), min_size=1, max_size=8),
    l1=st.floats(0.02, 0.08),
    l2=st.floats(0.01, 0.05),
    l3=st.floats(0.01, 0.04),
    lam=st.floats(0.1, 1.5),
)
def test_no_input_yields_nan_and_unreachable_is_never_converged(xy, l1, l2, l3, lam) -> None:
    try:
        finger = Finger((l1, l2, l3), lam)
    except ValueError:  # a non-unique coupled IK is refused at construction (tested below)
        assume(False)
    targets = np.array(xy)
    reachable = solve_exact(finger, targets, best_effort=True).converged
    res = NeuralIK(finger, max_iterations=300).solve(targets, best_effort=True)
    assert np.isfinite(res.theta).all() and np.isfinite(res.error).all()
    assert not res.converged[~reachable].any()
    assert np.all(res.error[res.converged] <= TOL)
    assert finger.within_limits(res.theta[res.converged]).all()
    if not reachable.all():
        with pytest.raises(UnreachableTargetError):
            NeuralIK(finger).solve(targets)


def test_finger_whose_tip_distance_is_not_monotone_is_refused() -> None:
    # Found by hypothesis: a short middle and long distal link, λ = 0.81 and 110° of PIP fold the
    # tip back towards the MCP and away again, so two θ2 give the same distance.
    with pytest.raises(ValueError, match="not monotone"):
        Finger((0.0625, 0.01171875, 0.03125), 0.8125)
