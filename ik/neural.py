"""The paper's neural inverse kinematics (seed paper, Sec. 2.2-2.3 and 3).

A 2-5-3-2 multilayer network maps the desired fingertip (x_d, y_d) to (θ1, θ2); θ3 = λ·θ2. It is
not trained on a data set: for each target it *learns online*, through the finger's forward
kinematics, until the fingertip error is within tolerance.

Network (eqs. 4-5). Inputs z = (1, x_d/L, y_d/L), L = l1 + l2 + l3 (input scaling). Each hidden
neuron j is a sigmoid with slope s_j, h_j = 1 / (1 + exp(-s_j Σ_i w_ji z_i)); a bias neuron
h_0 = 1 feeds the next layer (input layer and both hidden layers). Outputs, from
u_l = Σ_k w_lk h_k (k = 0..3, the bias included):

    θ1 = u_1            (linear)
    θ2 = u_2²           (the square: θ2 >= 0, a PIP never hyper-extends)
    θ3 = λ θ2

Error (eq. 6) J = ½ (e_x² + e_y²), e = p_d - FK(θ), plus a joint-limit penalty
½ k Σ viol(θ)² with k = L² [m²/rad²] (a violation of 1 rad weighs like a whole-finger error), so
that learning is pushed back inside the limits; an answer outside them is never "converged".
Weights are updated along the back-propagated gradient (eqs. 7-9): the chain rule from J through
the FK Jacobian, the output layer, and both hidden layers.

Dynamic learning rate. The paper takes its rule from its ref. [11], unpublished here, and gives
only its parameters β = 0.0015, σ = 0.5, P = 3, Q = 5. Our rule, of the additive-increase /
multiplicative-decrease family, uses exactly those four:

* The learning rate η(t) is the step length along -∇J. Each iteration it is the minimiser of the
  linearised J along the gradient, η* = |g|² / |v|² (v: the fingertip displacement per unit η, by
  forward-mode differentiation), capped so the fingertip moves at most ρ(t):
  η(t) = min(η*, ρ(t) / |v|).
* ρ(t) [m] is a trust radius in fingertip space, adapted by the state of learning:
  after P consecutive decreases of J, ρ += β (β = 0.0015 m = 1.5 mm: additive increase);
  when J rises, the step is undone and ρ = σ · (the displacement just tried) (multiplicative
  decrease, σ = 0.5);
  after Q consecutive rises the network is stuck (for example θ2 = u_2² at u_2 ≈ 0, where the
  gradient of the square vanishes) and is re-initialised from the seeded generator.
* Why: in metres a raw learning rate has no natural scale (the useful η spans decades between a
  stretched and a curled finger); a radius in fingertip space does, comparable to the ±0.5 mm
  tolerance, which is where β = 1.5 mm fits. ``benchmarks/bench_ik.py`` compares it with a fixed η.

Learning for a target stops when the Euclidean fingertip error is within the tolerance (which
implies the paper's per-axis ±tolerance) and the joints are inside their limits, or at the
iteration cap. In a path, each target starts from the weights and ρ left by the previous one
("assigned successively after the previous learning").

Batched mode: N independent networks, one per target (and per finger: lengths and λ per row), all
learning in parallel in numpy; finished rows drop out of the working set.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from ik import kinematics
from ik.exact import check_targets
from ik.finger import Finger, FingerArrays
from ik.result import IKResult

__all__ = ["NeuralIK", "Networks", "gradient", "objective"]

H1, H2 = 5, 3  # neurons on the two hidden layers (paper: 2-5-3-2)
_W1, _W2, _W3 = H1 * 3, H2 * (H1 + 1), 2 * (H2 + 1)  # weights per layer, bias columns included
NW = _W1 + _W2 + _W3  # 41 weights per network


class Networks:
    """Weights of N networks, stored flat (N, 41) so that one numpy operation updates them all.

    Layer views (N, fan_out, 1 + fan_in), column 0 multiplying the bias neuron: ``w1`` (N, 5, 3),
    ``w2`` (N, 3, 6), ``w3`` (N, 2, 4).
    """

    __slots__ = ("w",)

    def __init__(self, w: np.ndarray) -> None:
        self.w = w  # (N, 41)

    @classmethod
    def from_layers(cls, w1: np.ndarray, w2: np.ndarray, w3: np.ndarray) -> Networks:
        n = w1.shape[0]
        return cls(np.concatenate([w1.reshape(n, -1), w2.reshape(n, -1), w3.reshape(n, -1)], axis=1))

    @property
    def w1(self) -> np.ndarray:
        return self.w[:, :_W1].reshape(-1, H1, 3)

    @property
    def w2(self) -> np.ndarray:
        return self.w[:, _W1 : _W1 + _W2].reshape(-1, H2, H1 + 1)

    @property
    def w3(self) -> np.ndarray:
        return self.w[:, _W1 + _W2 :].reshape(-1, 2, H2 + 1)

    def take(self, idx: np.ndarray) -> Networks:
        return Networks(self.w[idx])

    def put(self, idx: np.ndarray, other: Networks) -> None:
        self.w[idx] = other.w

    def copy(self) -> Networks:
        return Networks(self.w.copy())

    def __len__(self) -> int:
        return int(self.w.shape[0])


def _sigmoid(a: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * a))  # = 1/(1+e^-a), without overflow


# Layout of a forward pass, one row per network: (name, width).
_PASS = (("h1", H1 + 1), ("h2", H2 + 1), ("u", 2), ("theta", 2), ("jac", 4), ("residual", 4), ("active", 2), ("J", 1))
_OFF = {}
_o = 0
for _name, _width in _PASS:
    _OFF[_name] = (_o, _o + _width)
    _o += _width


class _Pass:
    """Forward pass of N networks, stored flat (N, 25): activations h1 (bias first), h2, output
    sums u, (θ1, θ2) [rad], the FK Jacobian [m/rad], the residual (e_x, e_y, sqrt(k)·limit
    violations) [m], which joints are outside their limits, and J [m²]."""

    __slots__ = ("s",)

    def __init__(self, s: np.ndarray) -> None:
        self.s = s

    def _get(self, name: str) -> np.ndarray:
        a, b = _OFF[name]
        return self.s[:, a:b]

    h1 = property(lambda self: self._get("h1"))
    h2 = property(lambda self: self._get("h2"))
    u = property(lambda self: self._get("u"))
    theta = property(lambda self: self._get("theta"))
    jac = property(lambda self: self._get("jac").reshape(-1, 2, 2))
    residual = property(lambda self: self._get("residual"))
    active = property(lambda self: self._get("active"))
    J = property(lambda self: self.s[:, _OFF["J"][0]])


def _forward(net: Networks, z: np.ndarray, slopes: tuple[np.ndarray, np.ndarray], fa: _Rows) -> _Pass:
    n = z.shape[0]
    ones = np.ones((n, 1))
    h1 = np.concatenate([ones, _sigmoid(slopes[0] * np.einsum("nji,ni->nj", net.w1, z))], axis=1)
    h2 = np.concatenate([ones, _sigmoid(slopes[1] * np.einsum("nkj,nj->nk", net.w2, h1))], axis=1)
    u = np.einsum("nlk,nk->nl", net.w3, h2)
    theta = np.stack([u[:, 0], u[:, 1] * u[:, 1]], axis=1)
    tip, jac = kinematics.coupled_forward_and_jacobian(fa.lengths, fa.coupling, theta)
    viol = theta - np.clip(theta, fa.lo, fa.hi)
    residual = np.concatenate([fa.target - tip, fa.sqrt_k[:, None] * viol], axis=1)
    J = 0.5 * np.einsum("ni,ni->n", residual, residual)
    return _Pass(np.concatenate([h1, h2, u, theta, jac.reshape(n, 4), residual, viol != 0, J[:, None]], axis=1))


def _dr_dtheta(p: _Pass, fa: _Rows) -> np.ndarray:
    """(N, 4, 2): derivative of the residual with respect to (θ1, θ2)."""
    n = p.s.shape[0]
    d = np.zeros((n, 4, 2))
    d[:, :2, :] = -p.jac
    active = p.active
    d[:, 2, 0] = fa.sqrt_k * active[:, 0]
    d[:, 3, 1] = fa.sqrt_k * active[:, 1]
    return d


def _backprop(net: Networks, z: np.ndarray, slopes: tuple[np.ndarray, np.ndarray], p: _Pass, dth: np.ndarray) -> Networks:
    """Back-propagate a cotangent on the outputs (θ1, θ2), (N, 2), to all weights (eqs. 7-9)."""
    n = z.shape[0]
    du = np.stack([dth[:, 0], 2.0 * p.u[:, 1] * dth[:, 1]], axis=1)  # δ_o
    h2p = p.h2
    g3 = du[:, :, None] * h2p[:, None, :]
    h2 = h2p[:, 1:]
    d2 = np.einsum("nlk,nl->nk", net.w3[:, :, 1:], du) * h2 * (1.0 - h2) * slopes[1]  # δ_h2
    h1p = p.h1
    g2 = d2[:, :, None] * h1p[:, None, :]
    h1 = h1p[:, 1:]
    d1 = np.einsum("nkj,nk->nj", net.w2[:, :, 1:], d2) * h1 * (1.0 - h1) * slopes[0]  # δ_h1
    g1 = d1[:, :, None] * z[:, None, :]
    return Networks(np.concatenate([g1.reshape(n, -1), g2.reshape(n, -1), g3.reshape(n, -1)], axis=1))


def _backward(net: Networks, z: np.ndarray, slopes: tuple[np.ndarray, np.ndarray], p: _Pass, fa: _Rows) -> Networks:
    """∇_w J by back-propagation through the kinematics (eqs. 7-9)."""
    return _backprop(net, z, slopes, p, np.einsum("nri,nr->ni", _dr_dtheta(p, fa), p.residual))


def _output_jacobian(net: Networks, z: np.ndarray, slopes: tuple[np.ndarray, np.ndarray], p: _Pass) -> np.ndarray:
    """(N, 2, 41) ∂(θ1, θ2)/∂w: both outputs back-propagated at once."""
    n = z.shape[0]
    du = np.zeros((n, 2, 2))  # [row, output θ_l, output sum u_m]
    du[:, 0, 0] = 1.0
    du[:, 1, 1] = 2.0 * p.u[:, 1]
    h2p, h1p = p.h2, p.h1
    g3 = du[:, :, :, None] * h2p[:, None, None, :]  # (N, 2, 2, 4)
    h2 = h2p[:, 1:]
    d2 = np.einsum("nmk,nlm->nlk", net.w3[:, :, 1:], du) * (h2 * (1.0 - h2) * slopes[1])[:, None, :]  # (N, 2, 3)
    g2 = d2[:, :, :, None] * h1p[:, None, None, :]  # (N, 2, 3, 6)
    h1 = h1p[:, 1:]
    d1 = np.einsum("nkj,nlk->nlj", net.w2[:, :, 1:], d2) * (h1 * (1.0 - h1) * slopes[0])[:, None, :]  # (N, 2, 5)
    g1 = d1[:, :, :, None] * z[:, None, None, :]  # (N, 2, 5, 3)
    return np.concatenate([g1.reshape(n, 2, -1), g2.reshape(n, 2, -1), g3.reshape(n, 2, -1)], axis=2)


def _inv2(m: np.ndarray) -> np.ndarray:
    """Inverse of (N, 2, 2) matrices, in closed form."""
    det = m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0]
    inv = np.empty_like(m)
    inv[:, 0, 0], inv[:, 1, 1] = m[:, 1, 1], m[:, 0, 0]
    inv[:, 0, 1], inv[:, 1, 0] = -m[:, 0, 1], -m[:, 1, 0]
    return inv / det[:, None, None]


def _modified_error_step(net: Networks, z: np.ndarray, slopes: tuple[np.ndarray, np.ndarray], p: _Pass,
                         fa: _Rows) -> tuple[Networks, np.ndarray]:
    """Back-propagation of the modified error: the minimum-norm Gauss-Newton direction.

    In joint space, Δθ = -(RᵀR + μI)⁻¹ Rᵀ r (R = ∂r/∂θ, the FK Jacobian and the limit penalty);
    the weight change that realises Δθ with the least norm is Bᵀ K⁻¹ Δθ, with B = ∂θ/∂w and
    K = B Bᵀ the network's 2x2 tangent kernel. Returned with the sign of a gradient (the caller
    steps along its negative), so the dynamic rate and the trust radius apply unchanged. μ is
    1e-9 of the trace, relative: it only guards singular poses.

    Returns:
        the direction g (N, 41) and v (N, 4), the residual change per unit step along +g: since
        B g = B Bᵀ K⁻¹ (-Δθ) = -Δθ, v = R (-Δθ), with no forward-mode pass needed.
    """
    r_mat = _dr_dtheta(p, fa)  # (N, 4, 2)
    b = _output_jacobian(net, z, slopes, p)  # (N, 2, 41)
    rtr = np.einsum("nri,nrj->nij", r_mat, r_mat)
    mu = 1e-9 * (rtr[:, 0, 0] + rtr[:, 1, 1]) + 1e-18
    rtr[:, 0, 0] += mu
    rtr[:, 1, 1] += mu
    dth = np.einsum("nij,nj->ni", _inv2(rtr), np.einsum("nri,nr->ni", r_mat, p.residual))  # = -Δθ
    kern = np.einsum("niw,njw->nij", b, b)
    kern[:, 0, 0] += 1e-12
    kern[:, 1, 1] += 1e-12
    g = Networks(np.einsum("niw,ni->nw", b, np.einsum("nij,nj->ni", _inv2(kern), dth)))
    return g, np.einsum("nri,ni->nr", r_mat, dth)


def _tangent(net: Networks, d: Networks, z: np.ndarray, slopes: tuple[np.ndarray, np.ndarray], p: _Pass, fa: _Rows) -> np.ndarray:
    """(N, 4): change of the residual per unit step along weight direction d (forward mode)."""
    h1p, h2p = p.h1, p.h2
    h1 = h1p[:, 1:]
    dh1 = h1 * (1.0 - h1) * slopes[0] * np.einsum("nji,ni->nj", d.w1, z)
    h2 = h2p[:, 1:]
    da2 = np.einsum("nkj,nj->nk", d.w2, h1p) + np.einsum("nkj,nj->nk", net.w2[:, :, 1:], dh1)
    dh2 = h2 * (1.0 - h2) * slopes[1] * da2
    du = np.einsum("nlk,nk->nl", d.w3, h2p) + np.einsum("nlk,nk->nl", net.w3[:, :, 1:], dh2)
    dth = np.stack([du[:, 0], 2.0 * p.u[:, 1] * du[:, 1]], axis=1)
    return np.einsum("nri,ni->nr", _dr_dtheta(p, fa), dth)


@dataclass
class _Rows:
    """Per-row constants of the working set."""

    lengths: np.ndarray  # (N, 3) [m]
    coupling: np.ndarray  # (N,)
    lo: np.ndarray  # (N, 2) lower limits of (θ1, θ2) [rad]
    hi: np.ndarray  # (N, 2)
    sqrt_k: np.ndarray  # (N,) sqrt of the limit-penalty weight [m/rad]
    target: np.ndarray  # (N, 2) [m]
    inv_reach: np.ndarray  # (N,) 1 / (l1 + l2 + l3), the input scaling [1/m]

    def take(self, idx: np.ndarray) -> _Rows:
        return _Rows(*(getattr(self, f)[idx] for f in _Rows.__dataclass_fields__))


def _rows(fa: FingerArrays, targets: np.ndarray) -> _Rows:
    reach = fa.lengths.sum(axis=1)
    return _Rows(
        np.ascontiguousarray(fa.lengths, dtype=float),
        np.asarray(fa.coupling, dtype=float),
        np.ascontiguousarray(fa.limits[:, :, 0]),
        np.ascontiguousarray(fa.limits[:, :, 1]),
        reach.copy(),
        targets,
        1.0 / reach,
    )


def _inputs(rows: _Rows) -> np.ndarray:
    """(N, 3) network inputs (1, x_d/L, y_d/L)."""
    z = np.empty((rows.target.shape[0], 3))
    z[:, 0] = 1.0
    np.multiply(rows.target, rows.inv_reach[:, None], out=z[:, 1:])
    return z


def objective(net: Networks, targets: np.ndarray, finger: Finger, slopes: float = 1.0) -> np.ndarray:
    """(N,) J of N networks for N targets of one finger (exposed for gradient checks)."""
    from ik.finger import finger_arrays

    rows = _rows(finger_arrays(finger, len(targets)), np.asarray(targets, dtype=float))
    s = (np.full(H1, slopes), np.full(H2, slopes))
    return _forward(net, _inputs(rows), s, rows).J


def gradient(net: Networks, targets: np.ndarray, finger: Finger, slopes: float = 1.0) -> Networks:
    """∇_w J of N networks by back-propagation (exposed for gradient checks)."""
    from ik.finger import finger_arrays

    rows = _rows(finger_arrays(finger, len(targets)), np.asarray(targets, dtype=float))
    s = (np.full(H1, slopes), np.full(H2, slopes))
    z = _inputs(rows)
    return _backward(net, z, s, _forward(net, z, s, rows), rows)


class NeuralIK:
    """The paper's online-learning neural IK, batched.

    Args:
        finger: one finger, or one per target (several fingers solved at once).
        tolerance: fingertip error at which learning stops [m] (paper: 0.5 mm).
        seed: seed of the weight initialisation and of restarts.
        max_iterations: cap of learning iterations per target.
        learning_rate: "dynamic" for the rule in the module docstring, or a fixed η (raw step
            along -∇J, J in m²) for comparison.
        beta, sigma, P, Q: parameters of the dynamic rule (paper: 0.0015, 0.5, 3, 5); β and the
            initial radius ``rho0`` in metres.
        slope: the sigmoid slope s_j of every hidden neuron.
        error: "plain" back-propagates the fingertip error itself (the gradient of J, the
            paper's scheme as written); "modified" back-propagates e' = (A Aᵀ + μI)⁻¹ e, our
            reading of the paper's "modified error back propagation" (its ref. [10]): the same
            network, learning rule and stopping test, with the minimum-norm Gauss-Newton step
            as the direction. It needs two extra back-propagations per iteration and far fewer
            iterations where plain gradient descent zig-zags (tracking, ill-conditioned poses).
    """

    name = "neural"

    def __init__(
        self,
        finger: Finger | Sequence[Finger],
        tolerance: float = 5e-4,
        seed: int = 0,
        max_iterations: int = 2000,
        learning_rate: str | float = "dynamic",
        beta: float = 0.0015,
        sigma: float = 0.5,
        P: int = 3,
        Q: int = 5,
        rho0: float = 0.02,
        slope: float = 1.0,
        error: str = "plain",
    ) -> None:
        if not (np.isfinite(tolerance) and tolerance > 0):
            raise ValueError(f"tolerance must be a positive number of metres, got {tolerance}")
        if learning_rate != "dynamic" and not (isinstance(learning_rate, int | float) and learning_rate > 0):
            raise ValueError(f"learning_rate must be 'dynamic' or a positive number, got {learning_rate!r}")
        if error not in ("plain", "modified"):
            raise ValueError(f"error must be 'plain' or 'modified', got {error!r}")
        self.modified = error == "modified"
        if not (0 < sigma < 1 and beta > 0 and P >= 1 and Q >= 1 and rho0 > 0):
            raise ValueError("need 0 < sigma < 1, beta > 0, P >= 1, Q >= 1, rho0 > 0")
        self.finger = finger
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.learning_rate = learning_rate
        self.beta, self.sigma, self.P, self.Q, self.rho0 = float(beta), float(sigma), int(P), int(Q), float(rho0)
        self.slope = float(slope)
        self._slopes = (np.full(H1, self.slope), np.full(H2, self.slope))  # s_j of each hidden layer
        self._rng = np.random.default_rng(seed)
        self._nets: Networks | None = None  # weights left by the last solve (warm start)
        self._rho: np.ndarray | None = None
        self._track_rows: _Rows | None = None
        self._track_last: IKResult | None = None

    # -- initialisation -------------------------------------------------------------------------
    def _init(self, rows: _Rows) -> Networks:
        """Cold start: small random weights; output biases put θ at the middle of the limits."""
        n = rows.target.shape[0]
        rng = self._rng
        w1 = rng.normal(0.0, 1.0, (n, H1, 3))
        w2 = rng.normal(0.0, 1.0 / np.sqrt(H1 + 1), (n, H2, H1 + 1))
        w3 = rng.normal(0.0, 0.1, (n, 2, H2 + 1))
        mid = 0.5 * (rows.lo + rows.hi)
        w3[:, 0, 0] += mid[:, 0]
        w3[:, 1, 0] += np.sqrt(np.maximum(mid[:, 1], 1e-3))
        return Networks.from_layers(w1, w2, w3)

    # -- solving --------------------------------------------------------------------------------
    def solve(self, targets: npt.ArrayLike, best_effort: bool = False, warm_start: bool = False) -> IKResult:
        """Learn N independent networks for N targets in parallel.

        Args:
            targets: (N, 2) fingertip targets in each finger's plane [m].
            best_effort: return unreachable targets as not converged instead of raising.
            warm_start: start from the networks left by the previous ``solve`` (same N), as a
                hand's fingers do from one control tick to the next; otherwise a cold start.
        """
        t, fa, _, reachable = check_targets(self.finger, targets, best_effort)
        rows = _rows(fa, t)
        n = t.shape[0]
        if warm_start and self._nets is not None and self._rho is not None and len(self._nets) == n:
            nets, rho = self._nets.copy(), self._rho.copy()
        else:
            nets, rho = self._init(rows), np.full(n, self.rho0)
        res, nets, rho = self._learn(nets, rho, rows)
        self._nets, self._rho = nets, rho
        return replace(res, converged=res.converged & reachable)

    def solve_path(self, targets: npt.ArrayLike, best_effort: bool = False) -> IKResult:
        """Targets assigned successively: each learns from the weights the previous one left.

        Only for a single finger; the first target starts cold (or from the previous
        ``solve_path``/one-target ``solve``).
        """
        if not isinstance(self.finger, Finger):
            raise TypeError("solve_path follows one finger's trajectory; give NeuralIK a single Finger")
        t, fa, _, reachable = check_targets(self.finger, targets, best_effort)
        rows = _rows(fa, t)
        n = t.shape[0]
        theta = np.empty((n, 3))
        error = np.empty(n)
        iters = np.empty(n, dtype=int)
        conv = np.empty(n, dtype=bool)
        if self._nets is not None and self._rho is not None and len(self._nets) == 1:
            nets, rho = self._nets, self._rho
        else:
            nets, rho = self._init(rows.take(np.array([0]))), np.full(1, self.rho0)
        for i in range(n):
            r, nets, rho = self._learn(nets, rho, rows.take(np.array([i])))
            theta[i], error[i], iters[i], conv[i] = r.theta[0], r.error[0], r.iterations[0], r.converged[0]
        self._nets, self._rho = nets, rho
        return IKResult(theta, error, iters, conv & reachable, self.name)

    def track(self, targets: npt.ArrayLike, max_iterations: int = 200) -> IKResult:
        """Control-loop IK: one target per network, each continuing from its last weights.

        Unlike ``solve``, it does not check the targets against the workspace on every call (that
        check costs more than a tick's learning): the caller guarantees they are finite and come
        from a validated plan (``check_targets``/``solve_exact``). An unreachable target is then
        simply not converged; learning per call stops at ``max_iterations`` and the next call goes
        on from there. Targets equal to the last call's return its result without learning.

        Args:
            targets: (N, 2) fingertip targets [m], N fixed across calls.
        """
        t = np.asarray(targets, dtype=float)
        if self._track_last is not None and self._track_rows is not None and np.array_equal(t, self._track_rows.target):
            return self._track_last  # same targets as the last tick: the same solution, no learning
        if self._track_rows is None or self._track_rows.target.shape != t.shape:
            from ik.finger import finger_arrays

            self._track_rows = _rows(finger_arrays(self.finger, t.shape[0]), t.copy())
        rows = self._track_rows
        rows.target = t.copy()
        if self._nets is None or self._rho is None or len(self._nets) != t.shape[0]:
            self._nets, self._rho = self._init(rows), np.full(t.shape[0], self.rho0)
        cap, self.max_iterations = self.max_iterations, max_iterations
        try:
            res, self._nets, self._rho = self._learn(self._nets, self._rho, rows)
        finally:
            self.max_iterations = cap
        self._track_last = res
        return res

    def _learn(self, nets: Networks, rho: np.ndarray, rows: _Rows) -> tuple[IKResult, Networks, np.ndarray]:
        n = rows.target.shape[0]
        out_theta = np.empty((n, 2))
        out_err = np.empty(n)
        out_iter = np.zeros(n, dtype=int)
        out_conv = np.zeros(n, dtype=bool)
        final_nets = nets.copy()
        final_rho = rho.copy()
        slopes = self._slopes
        tol2 = self.tolerance**2
        dynamic = self.learning_rate == "dynamic"

        # Working set: rows still learning plus rows finished since the last compaction (frozen).
        idx = np.arange(n)
        z = _inputs(rows)
        wr = rows
        p = _forward(nets, z, slopes, wr)
        ups = np.zeros(n, dtype=int)  # consecutive decreases of J
        downs = np.zeros(n, dtype=int)  # consecutive rises of J
        frozen = np.zeros(n, dtype=bool)
        diverged = np.zeros(n, dtype=bool)  # fixed learning rate only
        it = 0
        while True:
            res = p.residual
            err2 = res[:, 0] ** 2 + res[:, 1] ** 2
            ok = (err2 <= tol2) & ~p.active.any(axis=1)
            done = ~frozen & (ok | diverged | (it >= self.max_iterations))
            if done.any():
                d = np.flatnonzero(done)
                rows_out = idx[d]
                out_theta[rows_out] = p.theta[d]
                out_err[rows_out] = np.sqrt(err2[d])
                out_iter[rows_out] = it
                out_conv[rows_out] = ok[d]
                final_nets.put(rows_out, nets.take(d))
                final_rho[rows_out] = rho[d]
                frozen |= done
                n_frozen = int(frozen.sum())
                if n_frozen == len(idx):
                    break
                if n_frozen >= 0.05 * len(idx):  # compact the working set
                    keep = np.flatnonzero(~frozen)
                    idx, nets, rho, z, wr, p = idx[keep], nets.take(keep), rho[keep], z[keep], wr.take(keep), _Pass(p.s[keep])
                    ups, downs, diverged, frozen = ups[keep], downs[keep], diverged[keep], frozen[keep]
            it += 1
            if self.modified:
                g, v = _modified_error_step(nets, z, slopes, p, wr)
            else:
                g, v = _backward(nets, z, slopes, p, wr), None
            if not dynamic:  # the fixed-rate comparison: no safeguard, only divergence detection
                eta = np.where(frozen, 0.0, float(self.learning_rate))
                with np.errstate(all="ignore"):
                    trial = Networks(nets.w - eta[:, None] * g.w)
                    q = _forward(trial, z, slopes, wr)
                fine = np.isfinite(q.J) & (np.abs(q.theta) < 1e6).all(axis=1)
                diverged |= ~fine
                nets = Networks(np.where(fine[:, None], trial.w, nets.w))
                p = _Pass(np.where(fine[:, None], q.s, p.s))
                continue
            if v is None:
                v = _tangent(nets, g, z, slopes, p, wr)  # residual change per unit step along +g
            vv = np.einsum("nr,nr->n", v, v)
            rv = np.einsum("nr,nr->n", p.residual, v)  # = |g|² for the plain gradient
            vnorm = np.sqrt(vv)
            with np.errstate(divide="ignore", invalid="ignore"):
                eta = np.where((vv > 0) & (rv > 0) & ~frozen, np.minimum(rv / vv, rho / vnorm), 0.0)
            trial = Networks(nets.w - eta[:, None] * g.w)
            q = _forward(trial, z, slopes, wr)
            better = (q.J < p.J) & ~frozen
            worse = ~better & ~frozen
            # additive increase after P consecutive decreases; multiplicative decrease on a rise
            ups = np.where(better, ups + 1, np.where(worse, 0, ups))
            downs = np.where(better, 0, np.where(worse, downs + 1, downs))
            grow = better & (ups >= self.P)
            rho = np.where(grow, rho + self.beta, rho)
            ups = np.where(grow, 0, ups)
            rho = np.where(worse, self.sigma * np.maximum(eta * vnorm, 1e-12), rho)
            nets = Networks(np.where(better[:, None], trial.w, nets.w))
            p = _Pass(np.where(better[:, None], q.s, p.s))
            stuck = downs >= self.Q
            if stuck.any():  # Q rises in a row: re-initialise those networks
                s_idx = np.flatnonzero(stuck)
                nets.put(s_idx, self._init(wr.take(s_idx)))
                rho[s_idx] = self.rho0
                downs[s_idx] = 0
                ups[s_idx] = 0
                p = _Pass(np.where(stuck[:, None], _forward(nets, z, slopes, wr).s, p.s))

        theta3 = np.concatenate([out_theta, (rows.coupling * out_theta[:, 1])[:, None]], axis=1)
        return IKResult(theta3, out_err, out_iter, out_conv, self.name), final_nets, final_rho
