"""Networks compiled end to end: a cold solve built, iterated, split and certified, and a tracking tick.

For a variant with an :class:`~qpbench.rnn.array_forms.ArrayForm` (the generic and LVI networks,
chapter 2's and chapter 4's networks as printed), :class:`CompiledNetwork` does what the variant's builder,
:func:`~qpbench.rnn.network.norm_step`, :func:`~qpbench.rnn.integrators.integrate`,
:meth:`~qpbench.rnn.network.AffineNetwork.split` and the certificate do, with the same
floating-point operations on the same arrays: the same state, answer and verdict, bit for bit
(tests check it). On the book's QPs the Python path spends some 60 us of a 70 us Anderson solve
in about a hundred NumPy calls of a microsecond each; here a solve is two compiled calls. The
equilibrated networks run the same way on the equilibrated arrays
(:mod:`~qpbench.rnn.compiled_equilibration`), their state mapped back to the QP's answer: the
same to rounding, not bit for bit (numba's LAPACK is not NumPy's). A polishing solver stops the
iteration now and then to polish the state (:mod:`~qpbench.rnn.polish`, :func:`advance`).

The certificate is the one of :mod:`qpbench.certificate`: its compiled sums
(:func:`~qpbench.kkt.compute_kkt_terms`) judged by :func:`~qpbench.kkt.passes`. Where it fails,
:func:`~qpbench.certificate.compute_certificate` names the failing fields from the same answer.

:func:`tracking_tick` is one control period of a tracking network (a closed loop's fast path) in
one compiled call, where the rate is a saddle: the same step count and trajectory as
:meth:`~qpbench.rnn.tracking.TrackingRNN.solve`, bit for bit (the fast-loop tests compare them).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import prange

from qpbench import kkt
from qpbench.certificate import compute_certificate, kernel_arrays
from qpbench.kernel_cache import njit
from qpbench.qp import QP
from qpbench.tolerances import Profile

from . import kernels
from .array_forms import ArrayForm, fill_network
from .compiled_equilibration import equilibrate_arrays
from .integrators import ANDERSON_MEMORY, OUTCOMES, Integration
from .network import MAX_STEP, stable_step_of_rate
from .polish import polish_state
from .saddle import saddle_bound, saddle_squares

#: How much longer each stretch of Anderson steps between two polishes is than the last (:func:`advance`).
ANDERSON_POLISH_GROWTH = 8
#: The compiled iterations (:func:`advance`'s ``method``).
EULER, RK4, ANDERSON = range(3)
METHODS = {"euler": EULER, "rk4": RK4, "anderson": ANDERSON}

Answer = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]


@njit(cache=True)
def _network(form, has_W, P, q, A, b, G, h, lb, ub):  # pragma: no cover - compiled
    """``(applies, K, W, c, lower, upper)`` of the network ``form`` on these arrays (``lb, ub``
    empty: no box; ``W`` empty when it is the identity)."""
    n, m, k = q.shape[0], A.shape[0], G.shape[0]
    N = n + m + k
    if lb.shape[0] == 0:  # the network's box is open where the QP has none
        lb, ub = np.full(n, -np.inf), np.full(n, np.inf)
    K, c, lower, upper = np.empty((N, N)), np.empty(N), np.empty(N), np.empty(N)
    W = np.empty((N, N)) if has_W else np.empty((0, 0))
    applies = fill_network(form, P, q, A, b, G, h, lb, ub, K, c, lower, upper, W)
    return applies, K, W, c, lower, upper


@njit(cache=True)
def _linear_rate(K, W, has_W):  # pragma: no cover - compiled
    """The network's linear rate ``W (K - I)`` (``K - I`` without ``W``)."""
    rate = K - np.eye(K.shape[0])
    return np.dot(W, rate) if has_W else rate


@njit(cache=True)
def _norm_step(rate, cap):  # pragma: no cover - compiled
    """:func:`~qpbench.rnn.network.norm_step` of a network of linear rate ``rate``, ``min(cap, 1 / ||rate||_F)``."""
    flat = rate.ravel()
    norm = np.sqrt(np.dot(flat, flat))  # NumPy's Frobenius norm, summed as it sums
    return min(cap, 1.0 / max(norm, 1e-300))


@njit(cache=True)
def prepare(form, has_W, P, q, A, b, G, h, lb, ub, cap):  # pragma: no cover - compiled
    """What a cold solve needs before it iterates: ``(applies, rate, norm_step, step_work)``.

    ``rate`` is the linear rate ``W (K - I)`` (for :func:`~qpbench.rnn.network.stable_step_of_rate`),
    ``norm_step`` the step of :func:`~qpbench.rnn.network.norm_step`, ``min(cap, 1 / ||W (K - I)||_F)``,
    and ``step_work`` :attr:`~qpbench.rnn.network.AffineNetwork.step_work`.
    """
    applies, K, W, _, _, _ = _network(form, has_W, P, q, A, b, G, h, lb, ub)
    rate = _linear_rate(K, W, has_W)
    step_work = K.shape[0] + np.count_nonzero(K) + np.count_nonzero(W)
    return applies, rate, _norm_step(rate, cap), step_work


@njit(cache=True)
def _clip(v, low, high):  # pragma: no cover - compiled
    """``np.clip`` of one entry, zero signs and NaN as NumPy gives them."""
    if v != v:
        return v
    v = v if v > low else low
    return v if v < high else high


@njit(cache=True)
def split(xi, y_sign, z_sign, T, t, P, q, A, G, lb, ub, P_norm):  # pragma: no cover - compiled
    """:meth:`~qpbench.rnn.network.AffineNetwork.split`: qpsolvers' ``(x, y, z, z_box)`` of the
    state (``z_box`` empty without a box), with the same products. ``y = y_sign * l + T x - t``
    and ``z = z_sign * mu`` (``T`` without rows: no shift; an equilibrated network's map back)."""
    n, m = q.shape[0], A.shape[0]
    x = xi[:n].copy()
    y, z = y_sign * xi[n : n + m], z_sign * xi[n + m :]
    if T.shape[0]:
        y = y + (np.dot(T, x) - t)
    z_box = np.empty(0)
    if lb.shape[0]:
        gradient = np.dot(P, x) + q + np.dot(A.T, y) + np.dot(G.T, z)
        step = x - gradient / P_norm
        z_box = np.empty(n)
        for j in range(n):
            z_box[j] = P_norm * (step[j] - _clip(step[j], lb[j], ub[j]))
    return x, y, z, z_box


@njit(cache=True)
def certify(
    xi, y_sign, z_sign, T, t, P, q, A, b, G, h, lb, ub, eq_stops, ineq_stops, P_norm, limits, eps_rel
):  # pragma: no cover - compiled
    """``(passed, x, y, z, z_box)``: the answer of the state ``xi`` (:func:`split`) and whether it
    passes the certificate (convexity apart)."""
    x, y, z, z_box = split(xi, y_sign, z_sign, T, t, P, q, A, G, lb, ub, P_norm)
    has_box = lb.shape[0] > 0
    terms = kkt.compute_kkt_terms(
        P, q, A, b, G, h, lb, ub, x, y, z, z_box, has_box, True, True, True, eq_stops, ineq_stops
    )
    return kkt.passes(*terms, has_box, limits, eps_rel), x, y, z, z_box


@njit(cache=True)
def _iterate(Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi, tau, max_steps, tol, method):  # pragma: no cover
    """``(outcome, steps, residual, rejected)`` of the kernel of ``method`` on ``xi``, in place."""
    if method == ANDERSON:
        return kernels.run_anderson(
            Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi, tau, max_steps, tol, ANDERSON_MEMORY
        )
    outcome, steps, residual = kernels.run_loop(
        Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi, tau, max_steps, tol, method == RK4
    )
    return outcome, steps, residual, 0


@njit(cache=True)
def advance(
    form, has_W, form_sign, network, y_sign, z_sign, T, t, P, q, A, b, G, h, lb, ub, eq_stops, ineq_stops,
    P_norm, limits, eps_rel, xi, tau, max_steps, tol, method, polish_from,
):  # fmt: skip  # pragma: no cover - compiled
    """Advance ``xi`` in place as :func:`~qpbench.rnn.integrators.integrate` does, on the network
    ``form`` built anew on the arrays ``network`` (``(P, q, A, b, G, h)``: the QP's own, or its
    equilibrated copy's; a microsecond: no array crosses into Python); where it converges,
    :func:`certify` the state on the QP (:func:`split`'s ``y_sign, z_sign, T, t``; ``form_sign``:
    the form's own ``y = form_sign * l`` on ``network``).

    With ``polish_from > 0`` the iteration stops after ``polish_from`` steps, then after twice as
    many more (Anderson: eight times, as each stop restarts its memory: on ch6-fixed-point-t06.660
    stops at 16, 48, 112, ... steps kept it from the equilibrium it reaches in 308 steps without),
    and so on, to polish the state (:func:`~qpbench.rnn.polish.polish_state`); a polished state
    that passes the certificate ends the solve (``xi`` is set to it).

    Returns ``(outcome, steps, residual, rejected, passed, polished, x, y, z, z_box)``
    (``rejected``: the mixed steps the Anderson safeguard undid).
    """
    Pn, qn, An, bn, Gn, hn = network
    _, K, W, c, lower, upper = _network(form, has_W, Pn, qn, An, bn, Gn, hn, lb, ub)
    (Kp, Ki, Kx), (Wp, Wi, Wx) = kernels.to_csr(K), kernels.to_csr(W)
    arrays = (P, q, A, b, G, h, lb, ub, eq_stops, ineq_stops, P_norm, limits, eps_rel)
    chunk = polish_from if polish_from > 0 else max_steps
    steps, rejected = 0, 0
    while True:
        outcome, done, residual, undone = _iterate(
            Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi, tau, min(chunk, max_steps - steps), tol, method
        )
        steps, rejected = steps + done, rejected + undone
        if outcome != kernels.BUDGET or steps >= max_steps:
            break
        polished = polish_state(xi, form_sign, Pn, qn, An, bn, Gn, hn, lb, ub)
        passed, x, y, z, z_box = certify(polished, y_sign, z_sign, T, t, *arrays)
        if passed:
            xi[:] = polished
            return kernels.CONVERGED, steps, residual, rejected, True, True, x, y, z, z_box
        chunk *= ANDERSON_POLISH_GROWTH if method == ANDERSON else 2
    if outcome != kernels.CONVERGED:
        return outcome, steps, residual, rejected, False, False, np.empty(0), np.empty(0), np.empty(0), np.empty(0)
    passed, x, y, z, z_box = certify(xi, y_sign, z_sign, T, t, *arrays)
    return outcome, steps, residual, rejected, passed, False, x, y, z, z_box


#: What :func:`tracking_tick` returns (and :func:`solve_batch` writes) where it does not run the tick
#: (its other codes are the kernels').
NOT_APPLICABLE, NOT_A_SADDLE = -3, -2


@njit(cache=True, parallel=True)
def solve_batch(
    form, has_W, y_sign, P, q, A, b, G, h, lb, ub, eq_stops, ineq_stops, P_norm, limits, eps_rel,
    targets, max_steps, max_time_eps, cap, xi, outcome, steps, rejected, passed,
):  # fmt: skip  # pragma: no cover - compiled
    """Anderson cold solves of a batch of same-shape QPs (leading axis: the problem), spread over
    the machine's cores (numba ``prange``), each as :class:`~qpbench.rnn.static.RNNSolver` does one:
    the network ``form`` built, the step of :func:`prepare`, :func:`~qpbench.rnn.kernels.run_anderson`
    to each natural-residual target of ``targets`` in turn from the state it left, until the
    certificate passes (:func:`certify`). Writes each problem's final state into ``xi`` and its
    outcome (a kernel code, or :data:`NOT_APPLICABLE`), steps, safeguard rejections and verdict."""
    no_shift = np.zeros((0, 0))  # the map back of a network on the QP's own arrays (:func:`split`)
    for e in prange(xi.shape[0]):
        applies, K, W, c, lower, upper = _network(form, has_W, P[e], q[e], A[e], b[e], G[e], h[e], lb[e], ub[e])
        if not applies:
            outcome[e] = NOT_APPLICABLE
            continue
        tau = _norm_step(_linear_rate(K, W, has_W), cap)
        budget = int(min(max_steps, max_time_eps / tau))
        (Kp, Ki, Kx), (Wp, Wi, Wx) = kernels.to_csr(K), kernels.to_csr(W)
        for target in targets:
            o, s, _, r = kernels.run_anderson(
                Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi[e], tau, budget - steps[e], target, ANDERSON_MEMORY
            )
            outcome[e], steps[e], rejected[e] = o, steps[e] + s, rejected[e] + r
            if o != kernels.CONVERGED:
                break
            ok, _, _, _, _ = certify(
                xi[e], y_sign, 1.0, no_shift, no_shift[0], P[e], q[e], A[e], b[e], G[e], h[e], lb[e], ub[e],
                eq_stops, ineq_stops, P_norm[e], limits, eps_rel,
            )  # fmt: skip
            passed[e] = ok
            if ok:
                break


@njit(cache=True)
def tracking_tick(
    form, has_W, P, q, A, b, G, h, lb, ub, xi, period_eps, max_steps, rk4, safety, cap
):  # pragma: no cover
    """One control period of a tracking network in one compiled call: the network ``form`` on these
    arrays, the fewest equal steps of at most the stable step (capped at ``max_steps``), and the
    Euler/RK4 loop on ``xi`` in place, as :meth:`~qpbench.rnn.tracking.TrackingRNN.solve` does.

    Returns the loop's outcome, :data:`NOT_APPLICABLE` where the network does not apply, or
    :data:`NOT_A_SADDLE` (``xi`` untouched) where the step rule needs the eigendecomposition of a
    rate that is not a saddle (:mod:`~qpbench.rnn.saddle`).
    """
    applies, K, W, c, lower, upper = _network(form, has_W, P, q, A, b, G, h, lb, ub)
    if not applies:
        return NOT_APPLICABLE
    squares = saddle_squares(_linear_rate(K, W, has_W), q.shape[0])
    if squares.shape[0] == 0:
        return NOT_A_SADDLE
    steps = min(max(1, math.ceil(period_eps / min(cap, safety * saddle_bound(squares)))), max_steps)
    (Kp, Ki, Kx), (Wp, Wi, Wx) = kernels.to_csr(K), kernels.to_csr(W)
    outcome, _, _ = kernels.run_loop(
        Kp, Ki, Kx, c, lower, upper, Wp, Wi, Wx, has_W, xi, period_eps / steps, steps, 0.0, rk4
    )
    return outcome


@njit(cache=True)
def tracking_ticks(
    form, has_W, P, q, A, b, G, h, lb, ub, xi, period_eps, max_steps, rk4, safety, cap, active, outcome
):  # pragma: no cover
    """:func:`tracking_tick` of each ``active`` episode of a batch, its outcome into ``outcome``.

    The arrays are those of :func:`tracking_tick` with a leading axis of one row per episode
    (``xi``: ``(B, N)``, in place); ``period_eps`` ``(B,)`` is each episode's ``dt / eps``.
    """
    for e in range(xi.shape[0]):
        if active[e]:
            outcome[e] = tracking_tick(form, has_W, P[e], q[e], A[e], b[e], G[e], h[e], lb[e], ub[e], xi[e],
                                       period_eps[e], max_steps, rk4, safety, cap)  # fmt: skip


@functools.lru_cache(maxsize=32)
def limits_of(profile: Profile) -> np.ndarray:
    """The absolute tolerances of :data:`~qpbench.kkt.CHECKED` at ``profile``."""
    limits = profile.limits()
    return np.array([limits[name] for name in kkt.CHECKED])


#: The map back of a network on the QP's own arrays (:func:`split`): ``T`` without rows, ``t`` empty.
NO_SHIFT = (np.zeros((0, 0)), np.zeros(0))


class CompiledNetwork:
    """A variant's network on one QP, built, iterated and certified in compiled code.

    Build it with :meth:`for_qp`; :class:`~qpbench.rnn.static.RNNSolver` drives it as it drives a
    network of the Python builders (:class:`~qpbench.rnn.static.IntegratedNetwork`).
    """

    def __init__(
        self,
        qp: QP,
        form: ArrayForm,
        method: str,
        profile: Profile,
        prepared: tuple,
        network: tuple,
        mapping: tuple,
        polish_from: int = 0,
    ) -> None:
        P, q, A, b, G, h, lb, ub, eq_stops, ineq_stops = kernel_arrays(qp)
        _, self._rate, self._norm_step, self.step_work = prepared
        self.qp, self.profile, self._method = qp, profile, METHODS[method]
        self.size = self._rate.shape[0]
        arrays = (P, q, A, b, G, h, lb, ub, eq_stops, ineq_stops, qp.P_norm)
        self._problem = (form.form, form.has_W, form.y_sign, network, *mapping, *arrays)
        self._judge = (limits_of(profile), profile.eps_rel)
        self._verdict: tuple[Answer, bool] | None = None  # of the state the last advance() left, if it converged
        self.polish_from = polish_from  # 0: no polishing (see :meth:`for_qp`)

    @classmethod
    def for_qp(
        cls,
        qp: QP,
        form: ArrayForm | None,
        method: str,
        profile: Profile,
        equilibrated: bool = False,
        polish_from: int = 0,
    ) -> CompiledNetwork | None:
        """The network of ``form`` on ``qp`` (``equilibrated``: on its equilibrated copy,
        :mod:`~qpbench.rnn.compiled_equilibration`; ``polish_from > 0``: its state polished from
        that many steps on, see :func:`advance`), or None where it does not apply (the Python
        builder then says why) or ``method`` is not compiled."""
        if form is None or method not in METHODS:
            return None
        if form.blocks is not None and tuple(block.name for block in qp.blocks) != form.blocks:
            return None
        P, q, A, b, G, h, lb, ub, _, _ = kernel_arrays(qp)
        if equilibrated:
            network, y_scale, z_scale, T, t = equilibrate_arrays(P, q, A, b, G, h)
            mapping: tuple = (form.y_sign * y_scale, z_scale, T, t)
        else:
            network, mapping = (P, q, A, b, G, h), (form.y_sign, 1.0, *NO_SHIFT)
        prepared = prepare(form.form, form.has_W, *network, lb, ub, MAX_STEP)
        if not prepared[0]:
            return None
        return cls(qp, form, method, profile, prepared, network, mapping, polish_from)

    def initial_state(self) -> np.ndarray:
        """The zero state."""
        return np.zeros(self.size)

    def stable_step(self) -> float:
        """:func:`~qpbench.rnn.network.stable_step` of this network."""
        return stable_step_of_rate(self._rate, n=self.qp.n)

    def norm_step(self) -> float:
        """:func:`~qpbench.rnn.network.norm_step` of this network."""
        return float(self._norm_step)

    def advance(self, xi: np.ndarray, tau: float, max_steps: int, tol: float) -> Integration:
        """:func:`~qpbench.rnn.integrators.integrate` of this network, in place."""
        problem, (limits, eps_rel) = self._problem, self._judge
        outcome, steps, residual, rejected, passed, polished, *answer = advance(
            *problem, limits, eps_rel, xi, tau, max_steps, tol, self._method, self.polish_from
        )
        self._verdict = (self._answer(answer), passed) if outcome == kernels.CONVERGED else None
        return Integration(
            OUTCOMES[int(outcome)], int(steps), steps * tau, float(residual), int(rejected), bool(polished)
        )

    def certify(self, xi: np.ndarray) -> tuple[Answer, list[tuple[str, float, float]]]:
        """The answer of the state ``xi`` and the certificate's violations at the profile (none if it passes)."""
        if self._verdict is not None:  # advance() certified this state
            answer, passed = self._verdict
        else:
            passed, *parts = certify(xi, *self._problem[4:], *self._judge)
            answer = self._answer(parts)
        if passed and self.qp.is_convex:
            return answer, []
        return answer, compute_certificate(self.qp, *answer).violations(self.profile)

    def _answer(self, parts) -> Answer:
        x, y, z, z_box = parts
        return x, y, z, z_box if self.qp.lb is not None else None
