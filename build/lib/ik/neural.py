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
learning in parallel in numpy; finished rows drop out of the working set when it is large (above 32
rows; in a smaller one, where numpy costs per call and not per row, they ride along with η = 0).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from ik import kinematics
from ik.errors import InputError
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
        return _w1(self.w)

    @property
    def w2(self) -> np.ndarray:
        return _w2(self.w)

    @property
    def w3(self) -> np.ndarray:
        return _w3(self.w)

    def take(self, idx: np.ndarray) -> Networks:
        return Networks(self.w[idx])

    def put(self, idx: np.ndarray, other: Networks) -> None:
        self.w[idx] = other.w

    def copy(self) -> Networks:
        return Networks(self.w.copy())

    def __len__(self) -> int:
        return int(self.w.shape[0])


class _Pass:
    """Forward pass of N networks: activations with the bias neuron first, h1 (N, 6) and h2
    (N, 4), and the tanh behind them, t1 (N, 5) and t2 (N, 3); output sums u (N, 2); (θ1, θ2)
    [rad]; the FK Jacobian (N, 2, 2) [m/rad]; the residual r (N, 4) [m]: the tip error e and
    sqrt(k)·limit violations lim (views of r); which joints are past a limit (N, 2) bool; and
    J (N,) [m²]. The sigmoids' derivatives sp1, sp2 are computed when first asked for (a trial
    pass that is accepted and converges never needs them). Arrays are contiguous: numpy's
    per-call cost, what a hand's five fingers per control tick pay, is lowest on those."""

    __slots__ = ("h1", "h2", "t1", "t2", "u", "theta", "jac", "r", "active", "J", "slopes", "_sp")
    _ARRAYS = ("h1", "h2", "t1", "t2", "u", "theta", "jac", "r", "active", "J")

    def __init__(self, slopes: _Slopes, h1: np.ndarray, h2: np.ndarray, t1: np.ndarray, t2: np.ndarray,
                 u: np.ndarray, theta: np.ndarray, jac: np.ndarray, r: np.ndarray, active: np.ndarray,
                 J: np.ndarray) -> None:
        self.h1, self.h2, self.t1, self.t2, self.u, self.theta = h1, h2, t1, t2, u, theta
        self.jac, self.r, self.active, self.J, self.slopes = jac, r, active, J, slopes
        self._sp: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def e(self) -> np.ndarray:
        return self.r[:, :2]

    @property
    def lim(self) -> np.ndarray:
        return self.r[:, 2:]

    @property
    def residual(self) -> np.ndarray:
        return self.r

    def _derivatives(self) -> tuple[np.ndarray, np.ndarray]:
        if self._sp is None:  # h' = s h (1 - h) = ¼ s (1 - tanh²)
            sl = self.slopes
            self._sp = sl.quarter1 * (1.0 - self.t1 * self.t1), sl.quarter2 * (1.0 - self.t2 * self.t2)
        return self._sp

    @property
    def sp1(self) -> np.ndarray:
        return self._derivatives()[0]

    @property
    def sp2(self) -> np.ndarray:
        return self._derivatives()[1]

    def take(self, idx: np.ndarray) -> _Pass:
        return _Pass(self.slopes, *(getattr(self, a)[idx] for a in self._ARRAYS))

    def select(self, mask: np.ndarray, other: _Pass) -> _Pass:
        """Rows of ``other`` where mask, of self elsewhere."""
        k = np.count_nonzero(mask)
        if k == mask.shape[0]:
            return other
        if k == 0:
            return self
        out = []
        for name in self._ARRAYS:
            a, b = getattr(self, name), getattr(other, name)
            out.append(np.where(mask.reshape((-1,) + (1,) * (a.ndim - 1)), b, a))
        return _Pass(self.slopes, *out)


class _Slopes:
    """The hidden layers' sigmoid slopes s_j: h = ½ + ½ tanh(½ s a), h' = s h (1 - h) = ¼ s (1 - tanh²)."""

    __slots__ = ("half1", "half2", "quarter1", "quarter2")

    def __init__(self, slope1: np.ndarray, slope2: np.ndarray) -> None:
        self.half1, self.half2 = 0.5 * np.asarray(slope1, dtype=float), 0.5 * np.asarray(slope2, dtype=float)
        self.quarter1, self.quarter2 = 0.5 * self.half1, 0.5 * self.half2


_FEW = 32  # up to this many rows, stacked matrix products cost the least (numpy's per-call overhead
# dominates); beyond, einsum and the elementwise FK stream the arithmetic faster


def _mv(m: np.ndarray, x: np.ndarray, stacked: bool) -> np.ndarray:
    """(N, i): m (N, i, j) times x (N, j), row by row. A stacked matrix product costs the least
    per call (small N); einsum streams large N faster (``stacked``: see ``_Rows.stacked``)."""
    if stacked:
        return (m @ x[:, :, None])[:, :, 0]
    return np.einsum("nij,nj->ni", m, x)


def _vm(x: np.ndarray, m: np.ndarray, stacked: bool) -> np.ndarray:
    """(N, j): x (N, i) times m (N, i, j), row by row (a back-propagation step)."""
    if stacked:
        return (x[:, None, :] @ m)[:, 0]
    return np.einsum("ni,nij->nj", x, m)


def _layer(a: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sigmoid activations with the bias neuron prepended (N, 1 + k), and the tanh behind them (N, k)."""
    t = np.tanh(a * half)
    h = np.concatenate((np.ones((a.shape[0], 1)), t), axis=1)  # the bias neuron: ½·1 + ½ = 1
    h *= 0.5
    h += 0.5  # the sigmoid 1/(1 + exp(-s a)) = ½ + ½ tanh(½ s a), without overflow
    return h, t


def _w1(w: np.ndarray) -> np.ndarray:
    """The first layer's view (N, 5, 3) of flat weights (N, 41) (``Networks.w1`` of an array)."""
    return w[:, :_W1].reshape(-1, H1, 3)


def _w2(w: np.ndarray) -> np.ndarray:
    return w[:, _W1 : _W1 + _W2].reshape(-1, H2, H1 + 1)


def _w3(w: np.ndarray) -> np.ndarray:
    return w[:, _W1 + _W2 :].reshape(-1, 2, H2 + 1)


def _forward(net: Networks, z: np.ndarray, sl: _Slopes, fa: _Rows) -> _Pass:
    """Forward pass: the network (eqs. 4-5), then the coupled FK, residual and J (eq. 6)."""
    w = net.w
    st = fa.stacked
    h1, t1 = _layer(_mv(_w1(w), z, st), sl.half1)
    h2, t2 = _layer(_mv(_w2(w), h1, st), sl.half2)
    u = _mv(_w3(w), h2, st)
    theta = u.copy()
    theta[:, 1] *= u[:, 1]  # θ2 = u2²
    if st:
        tip, jac = kinematics.coupled_forward_and_jacobian_rows(fa.lengths, fa.angle_jacobian, theta)
    else:
        tip, jac = kinematics.coupled_forward_and_jacobian(fa.lengths, fa.coupling, theta)
    r = np.empty((theta.shape[0], 4))
    np.subtract(fa.target, tip, out=r[:, :2])
    viol = theta - np.minimum(np.maximum(theta, fa.lo), fa.hi)
    np.multiply(viol, fa.sqrt_k, out=r[:, 2:])
    J = np.add.reduce(r * r, axis=1)
    J *= 0.5
    return _Pass(sl, h1, h2, t1, t2, u, theta, jac, r, viol != 0.0, J)


def _joint_gradient(p: _Pass, fa: _Rows) -> np.ndarray:
    """(N, 2) ∂J/∂(θ1, θ2) = Rᵀ r, with R = ∂r/∂θ = [-FK Jacobian; sqrt(k)·diag(active)]."""
    g = fa.sqrt_k * p.lim  # zero where a joint is inside its limits
    g -= _vm(p.e, p.jac, fa.stacked)
    return g


def _residual_change(p: _Pass, fa: _Rows, dth: np.ndarray) -> np.ndarray:
    """(N, 4) R dθ: the residual's change for a joint change dθ (N, 2)."""
    v = np.empty((dth.shape[0], 4))
    np.negative(_mv(p.jac, dth, fa.stacked), out=v[:, :2])
    np.multiply(fa.sqrt_k * dth, p.active, out=v[:, 2:])
    return v


def _output_scale(p: _Pass) -> np.ndarray:
    """(N, 2) dθ_l/du_l: 1 for θ1 = u1, 2 u2 for θ2 = u2²."""
    d = 2.0 * p.u
    d[:, 0] = 1.0
    return d


def _backprop(net: Networks, z: np.ndarray, p: _Pass, dth: np.ndarray, stacked: bool) -> Networks:
    """Back-propagate a cotangent on the outputs (θ1, θ2), (N, 2), to all weights (eqs. 7-9)."""
    w = net.w
    n = w.shape[0]
    g = np.empty((n, NW))
    du = dth * _output_scale(p)  # δ of the output layer
    d2 = _vm(du, _w3(w)[:, :, 1:], stacked) * p.sp2  # δ of hidden layer 2
    d1 = _vm(d2, _w2(w)[:, :, 1:], stacked) * p.sp1  # δ of hidden layer 1
    np.multiply(d1[:, :, None], z[:, None, :], out=_w1(g))  # each layer: δ ⊗ its input
    np.multiply(d2[:, :, None], p.h1[:, None, :], out=_w2(g))
    np.multiply(du[:, :, None], p.h2[:, None, :], out=_w3(g))
    return Networks(g)


def _backward(net: Networks, z: np.ndarray, p: _Pass, fa: _Rows) -> Networks:
    """∇_w J by back-propagation through the kinematics (eqs. 7-9)."""
    return _backprop(net, z, p, _joint_gradient(p, fa), fa.stacked)


def _solve2(m: np.ndarray, r: np.ndarray) -> np.ndarray:
    """(N, 2) solutions of N 2x2 systems m x = r, by Cramer's rule."""
    a, b, c, d = m[:, 0, 0], m[:, 0, 1], m[:, 1, 0], m[:, 1, 1]
    x = np.empty_like(r)
    x[:, 0] = d * r[:, 0] - b * r[:, 1]
    x[:, 1] = a * r[:, 1] - c * r[:, 0]
    x /= (a * d - b * c)[:, None]
    return x


def _output_jacobian(net: Networks, z: np.ndarray, p: _Pass) -> np.ndarray:
    """(N, 2, 41) B = ∂(θ1, θ2)/∂w: both outputs back-propagated at once. Row l of each layer's
    block is the outer product of output l's delta at that layer and the layer's input."""
    w = net.w
    n = w.shape[0]
    scale = _output_scale(p)
    d2 = (scale[:, :, None] * _w3(w)[:, :, 1:]) * p.sp2[:, None, :]  # (N, 2, 3) [output l, neuron k]
    d1 = (d2 @ _w2(w)[:, :, 1:]) * p.sp1[:, None, :]  # (N, 2, 5)
    b = np.zeros((n, 2, NW))
    np.multiply(d1[:, :, :, None], z[:, None, None, :], out=b[:, :, :_W1].reshape(n, 2, H1, 3))
    np.multiply(d2[:, :, :, None], p.h1[:, None, None, :], out=b[:, :, _W1 : _W1 + _W2].reshape(n, 2, H2, H1 + 1))
    o = _W1 + _W2  # the output layer: θ_l depends on row l of w3 only
    np.multiply(scale[:, 0, None], p.h2, out=b[:, 0, o : o + H2 + 1])
    np.multiply(scale[:, 1, None], p.h2, out=b[:, 1, o + H2 + 1 :])
    return b


def _modified_error_step(net: Networks, z: np.ndarray, p: _Pass, fa: _Rows) -> tuple[Networks, np.ndarray]:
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
    jac = p.jac
    rtr = jac.transpose(0, 2, 1) @ jac  # RᵀR: the FK part, plus the active limit penalties
    diag = (fa.sqrt_k * fa.sqrt_k) * p.active + (1e-9 * (rtr[:, 0, 0] + rtr[:, 1, 1]) + 1e-18)[:, None]
    rtr[:, 0, 0] += diag[:, 0]
    rtr[:, 1, 1] += diag[:, 1]
    dth = _solve2(rtr, _joint_gradient(p, fa))  # = -Δθ
    b = _output_jacobian(net, z, p)
    kern = b @ b.transpose(0, 2, 1)
    kern[:, 0, 0] += 1e-12
    kern[:, 1, 1] += 1e-12
    g = _vm(_solve2(kern, dth), b, fa.stacked)
    return Networks(g), _residual_change(p, fa, dth)


def _tangent(net: Networks, d: Networks, z: np.ndarray, p: _Pass, fa: _Rows) -> np.ndarray:
    """(N, 4): change of the residual per unit step along weight direction d (forward mode)."""
    w, dw = net.w, d.w
    st = fa.stacked
    dh1 = _mv(_w1(dw), z, st) * p.sp1
    dh2 = (_mv(_w2(dw), p.h1, st) + _mv(_w2(w)[:, :, 1:], dh1, st)) * p.sp2
    du = _mv(_w3(dw), p.h2, st) + _mv(_w3(w)[:, :, 1:], dh2, st)
    return _residual_change(p, fa, du * _output_scale(p))


@dataclass
class _Rows:
    """Per-row constants of the working set."""

    lengths: np.ndarray  # (N, 3) [m]
    coupling: np.ndarray  # (N,)
    angle_jacobian: np.ndarray  # (N, 3, 2) link angles from (θ1, θ2), see kinematics.link_angle_jacobian
    lo: np.ndarray  # (N, 2) lower limits of (θ1, θ2) [rad]
    hi: np.ndarray  # (N, 2)
    sqrt_k: np.ndarray  # (N, 1) sqrt of the limit-penalty weight [m/rad]
    target: np.ndarray  # (N, 2) [m]
    inv_reach: np.ndarray  # (N, 1) 1 / (l1 + l2 + l3), the input scaling [1/m]
    invariant: bool = False  # the same kernels whatever N: each row's result independent of the batch

    @property
    def stacked(self) -> bool:
        """Stacked matrix products (and the row FK) rather than einsum: below ``_FEW`` rows, where
        they cost the least, or always for a batch-invariant solver (the two round differently)."""
        return self.invariant or self.target.shape[0] <= _FEW

    def take(self, idx: np.ndarray) -> _Rows:
        arrays = {f: getattr(self, f)[idx] for f in _Rows.__dataclass_fields__ if f != "invariant"}
        return _Rows(**arrays, invariant=self.invariant)


def _rows(fa: FingerArrays, targets: np.ndarray, invariant: bool = False) -> _Rows:
    reach = fa.lengths.sum(axis=1)
    return _Rows(
        np.ascontiguousarray(fa.lengths, dtype=float),
        np.asarray(fa.coupling, dtype=float),
        kinematics.link_angle_jacobian(fa.coupling),
        np.ascontiguousarray(fa.limits[:, :, 0]),
        np.ascontiguousarray(fa.limits[:, :, 1]),
        reach[:, None].copy(),
        targets,
        1.0 / reach[:, None],
        invariant,
    )


def _inputs(rows: _Rows) -> np.ndarray:
    """(N, 3) network inputs (1, x_d/L, y_d/L)."""
    z = np.empty((rows.target.shape[0], 3))
    z[:, 0] = 1.0
    np.multiply(rows.target, rows.inv_reach, out=z[:, 1:])
    return z


def _slopes(slope: float) -> _Slopes:
    return _Slopes(np.full(H1, slope), np.full(H2, slope))


def objective(net: Networks, targets: np.ndarray, finger: Finger, slopes: float = 1.0) -> np.ndarray:
    """(N,) J of N networks for N targets of one finger (exposed for gradient checks)."""
    from ik.finger import finger_arrays

    rows = _rows(finger_arrays(finger, len(targets)), np.asarray(targets, dtype=float))
    return _forward(net, _inputs(rows), _slopes(slopes), rows).J


def gradient(net: Networks, targets: np.ndarray, finger: Finger, slopes: float = 1.0) -> Networks:
    """∇_w J of N networks by back-propagation (exposed for gradient checks)."""
    from ik.finger import finger_arrays

    rows = _rows(finger_arrays(finger, len(targets)), np.asarray(targets, dtype=float))
    z = _inputs(rows)
    return _backward(net, z, _forward(net, z, _slopes(slopes), rows), rows)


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
        row_seeds: one seed per row (for ``track`` and ``solve`` of that many targets): each row
            then draws its initial and restart weights from a stream of its own, and is solved
            with the same kernels whatever the batch, so that a row's result does not depend on
            the other rows solved beside it (a grasp in a sweep equals the same grasp run alone).
            None: one stream for all rows (``seed``), and the kernels fastest for the batch size.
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
        row_seeds: Sequence[int | tuple[int, ...]] | None = None,
    ) -> None:
        if not (np.isfinite(tolerance) and tolerance > 0):
            raise InputError(f"tolerance must be a positive number of metres, got {tolerance}")
        if learning_rate != "dynamic" and not (isinstance(learning_rate, int | float) and learning_rate > 0):
            raise InputError(f"learning_rate must be 'dynamic' or a positive number, got {learning_rate!r}")
        if error not in ("plain", "modified"):
            raise InputError(f"error must be 'plain' or 'modified', got {error!r}")
        self.modified = error == "modified"
        if not (0 < sigma < 1 and beta > 0 and P >= 1 and Q >= 1 and rho0 > 0):
            raise InputError("need 0 < sigma < 1, beta > 0, P >= 1, Q >= 1, rho0 > 0")
        self.finger = finger
        self.tolerance = float(tolerance)
        self.max_iterations = int(max_iterations)
        self.learning_rate = learning_rate
        self.beta, self.sigma, self.P, self.Q, self.rho0 = float(beta), float(sigma), int(P), int(Q), float(rho0)
        self.slope = float(slope)
        self._slopes = _slopes(self.slope)  # s_j of each hidden layer
        self._rng = np.random.default_rng(seed)
        self._row_rngs = None if row_seeds is None else [np.random.default_rng(s) for s in row_seeds]
        self._nets: Networks | None = None  # weights left by the last solve (warm start)
        self._rho: np.ndarray | None = None
        self._track_rows: _Rows | None = None
        self._track_last: IKResult | None = None

    # -- initialisation -------------------------------------------------------------------------
    def _init(self, rows: _Rows, which: np.ndarray | None = None) -> Networks:
        """Cold start: small random weights; output biases put θ at the middle of the limits.

        ``which``: the rows' indices in the whole batch (their streams, with ``row_seeds``)."""
        n = rows.target.shape[0]
        if self._row_rngs is None:
            rng = self._rng
            w1 = rng.normal(0.0, 1.0, (n, H1, 3))
            w2 = rng.normal(0.0, 1.0 / np.sqrt(H1 + 1), (n, H2, H1 + 1))
            w3 = rng.normal(0.0, 0.1, (n, 2, H2 + 1))
        else:
            if len(self._row_rngs) < n:
                raise InputError(f"row_seeds has {len(self._row_rngs)} seeds for {n} targets; give one per target")
            gens = [self._row_rngs[i] for i in (range(n) if which is None else which)]
            w1 = np.array([g.normal(0.0, 1.0, (H1, 3)) for g in gens])
            w2 = np.array([g.normal(0.0, 1.0 / np.sqrt(H1 + 1), (H2, H1 + 1)) for g in gens])
            w3 = np.array([g.normal(0.0, 0.1, (2, H2 + 1)) for g in gens])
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
        rows = _rows(fa, t, self._row_rngs is not None)
        n = t.shape[0]
        if warm_start and self._nets is not None and self._rho is not None and len(self._nets) == n:
            nets, rho = self._nets.copy(), self._rho.copy()
        else:
            nets, rho = self._init(rows), np.full(n, self.rho0)
        res, nets, rho = self._learn(nets, rho, rows, self.max_iterations)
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
        rows = _rows(fa, t, self._row_rngs is not None)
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
            r, nets, rho = self._learn(nets, rho, rows.take(np.array([i])), self.max_iterations)
            theta[i], error[i], iters[i], conv[i] = r.theta[0], r.error[0], r.iterations[0], r.converged[0]
        self._nets, self._rho = nets, rho
        return IKResult(theta, error, iters, conv & reachable, self.name)

    def warm_up(self, targets: npt.ArrayLike) -> IKResult:
        """A control loop's first call: ``track`` with the whole ``max_iterations`` (for the
        neural IK a cold start, ~100 iterations), so that the loop starts warm."""
        return self.track(targets)

    def track(self, targets: npt.ArrayLike, budget: int | None = None) -> IKResult:
        """Control-loop IK: one target per network, each continuing from its last weights.

        Unlike ``solve``, it does not check the targets against the workspace on every call (that
        check costs more than a tick's learning): the caller guarantees they are finite and come
        from a validated plan (``check_targets``/``solve_exact``). An unreachable target is then
        simply not converged; learning per call stops at ``budget`` iterations (None:
        ``max_iterations``) and the next call goes on from there. Targets equal to the last call's
        return its result without learning.

        Args:
            targets: (N, 2) fingertip targets [m], N fixed across calls.
        """
        try:
            t = np.asarray(targets, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"targets must be numbers [m] of shape (N, 2), got {targets!r:.60}: {exc}") from None
        if self._track_last is not None and self._track_rows is not None and np.array_equal(t, self._track_rows.target):
            return self._track_last  # same targets as the last tick: the same solution, no learning
        if self._track_rows is None or self._track_rows.target.shape != t.shape:
            from ik.finger import finger_arrays

            self._track_rows = _rows(finger_arrays(self.finger, t.shape[0]), t.copy(), self._row_rngs is not None)
        rows = self._track_rows
        rows.target = t.copy()
        if self._nets is None or self._rho is None or len(self._nets) != t.shape[0]:
            self._nets, self._rho = self._init(rows), np.full(t.shape[0], self.rho0)
        cap = self.max_iterations if budget is None else min(int(budget), self.max_iterations)
        res, self._nets, self._rho = self._learn(self._nets, self._rho, rows, cap)
        self._track_last = res
        return res

    def _learn(self, nets: Networks, rho: np.ndarray, rows: _Rows, cap: int) -> tuple[IKResult, Networks, np.ndarray]:
        """Learn every row until converged or ``cap`` iterations."""
        n = rows.target.shape[0]
        out: tuple[np.ndarray, ...] | None = None  # theta, error, iterations, converged: made when rows freeze
        final_nets, final_rho = nets, rho
        slopes = self._slopes
        half_tol2 = 0.5 * self.tolerance**2
        dynamic = self.learning_rate == "dynamic"

        # Working set: rows still learning plus rows finished since the last compaction (frozen).
        # A frozen row's results are stored when it freezes; its working values no longer matter.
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
            # within tolerance (J = ½|e|² when no joint is past a limit) and inside the limits
            ok = p.J <= half_tol2
            if np.count_nonzero(p.active):
                ok &= ~(p.active[:, 0] | p.active[:, 1])
            if it >= cap:
                done = ~frozen
            else:
                done = ok & ~frozen if dynamic else (ok | diverged) & ~frozen
            k_done = np.count_nonzero(done)
            if k_done == n:  # every row at once, none frozen before (a typical tracking tick)
                out = p.theta, np.sqrt(np.add.reduce(p.e * p.e, axis=1)), np.full(n, it), ok
                final_nets, final_rho = nets, rho
                break
            if k_done:
                if out is None:
                    out = np.empty((n, 2)), np.empty(n), np.zeros(n, dtype=int), np.zeros(n, dtype=bool)
                    final_nets, final_rho = nets.copy(), rho.copy()
                out_theta, out_err, out_iter, out_conv = out
                d = done.nonzero()[0]
                rows_out = idx[d]
                out_theta[rows_out] = p.theta[d]
                e = p.e[d]
                out_err[rows_out] = np.sqrt(e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1])
                out_iter[rows_out] = it
                out_conv[rows_out] = ok[d]
                final_nets.w[rows_out] = nets.w[d]
                final_rho[rows_out] = rho[d]
                frozen |= done
                n_frozen = np.count_nonzero(frozen)
                if n_frozen == len(idx):
                    break
                if n_frozen >= 0.05 * len(idx) and len(idx) > _FEW:  # compact the working set (a few rows
                    # cost what one does: there, frozen rows just ride along with η = 0)
                    keep = (~frozen).nonzero()[0]
                    idx, nets, rho, z, wr, p = idx[keep], nets.take(keep), rho[keep], z[keep], wr.take(keep), p.take(keep)
                    ups, downs, diverged, frozen = ups[keep], downs[keep], diverged[keep], frozen[keep]
            it += 1
            if self.modified:
                g, v = _modified_error_step(nets, z, p, wr)
            else:
                g, v = _backward(nets, z, p, wr), None
            if not dynamic:  # the fixed-rate comparison: no safeguard, only divergence detection
                eta = np.where(frozen, 0.0, float(self.learning_rate))
                with np.errstate(all="ignore"):
                    trial = Networks(nets.w - eta[:, None] * g.w)
                    q = _forward(trial, z, slopes, wr)
                fine = np.isfinite(q.J) & (np.abs(q.theta) < 1e6).all(axis=1)
                diverged |= ~fine
                nets = Networks(np.where(fine[:, None], trial.w, nets.w))
                p = p.select(fine, q)
                continue
            if v is None:
                v = _tangent(nets, g, z, p, wr)  # residual change per unit step along +g
            vv = np.add.reduce(v * v, axis=1)
            rv = np.add.reduce(p.r * v, axis=1)  # = |g|² for the plain gradient
            # η = min(η*, ρ/|v|): the linearised optimum, capped by the trust radius; 0 where there
            # is no descent along g, or the row is frozen
            step = (vv > 0.0) & (rv > 0.0) & ~frozen
            vv[~step] = 1.0
            vnorm = np.sqrt(vv)
            eta = np.minimum(rv / vv, rho / vnorm)
            eta *= step
            trial = Networks(nets.w - eta[:, None] * g.w)
            q = _forward(trial, z, slopes, wr)
            better = q.J < p.J  # a frozen row (η = 0) is never better
            worse = ~better
            # additive increase after P consecutive decreases; multiplicative decrease on a rise
            ups = (ups + 1) * better
            downs = (downs + 1) * worse
            grow = ups >= self.P
            ups[grow] = 0
            rho = np.where(worse, self.sigma * np.maximum(eta * vnorm, 1e-12), rho + self.beta * grow)
            # a frozen row's trial is its current state (η = 0), so either may be kept
            accept = better | frozen
            if np.count_nonzero(accept) == accept.shape[0]:
                nets, p = trial, q
            else:
                nets, p = Networks(np.where(accept[:, None], trial.w, nets.w)), p.select(accept, q)
            stuck = downs >= self.Q
            stuck &= ~frozen
            if np.count_nonzero(stuck):  # Q rises in a row: re-initialise those networks
                s_idx = stuck.nonzero()[0]
                nets.put(s_idx, self._init(wr.take(s_idx), idx[s_idx]))
                rho[s_idx] = self.rho0
                downs[s_idx] = 0
                ups[s_idx] = 0
                p = p.select(stuck, _forward(nets, z, slopes, wr))

        assert out is not None  # the loop ends only once every row is done
        out_theta, out_err, out_iter, out_conv = out
        theta3 = np.empty((n, 3))
        theta3[:, :2] = out_theta
        np.multiply(rows.coupling, out_theta[:, 1], out=theta3[:, 2])
        return IKResult(theta3, out_err, out_iter, out_conv, self.name), final_nets, final_rho
