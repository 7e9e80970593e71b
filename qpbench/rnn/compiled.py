"""Networks compiled end to end: built, iterated, split and certified, and a tracking tick.

For a variant with an :class:`~qpbench.rnn.array_forms.ArrayForm` (the generic and LVI networks,
chapter 2's and chapter 4's networks as printed), these kernels do what the variant's builder,
:func:`~qpbench.rnn.network.norm_step`, :func:`~qpbench.rnn.integrators.integrate`,
:meth:`~qpbench.rnn.network.AffineNetwork.split` and the certificate do, with the same
floating-point operations on the same arrays: the same state, answer and verdict, bit for bit
(tests check it). :mod:`~qpbench.rnn.compiled_cold` runs a whole cold solve on them in one call
(on the book's QPs the Python path spends some 60 us of a 70 us Anderson solve in about a hundred
NumPy calls of a microsecond each). The equilibrated networks run the same way on the
equilibrated arrays (:mod:`~qpbench.rnn.compiled_equilibration`), their state mapped back to the
QP's answer: the same to rounding, not bit for bit (numba's LAPACK is not NumPy's). A polishing
solver stops the iteration now and then to polish the state (:mod:`~qpbench.rnn.polish`,
:func:`advance_built`).

The certificate is the one of :mod:`qpbench.certificate`: its compiled sums
(:func:`~qpbench.kkt.compute_kkt_terms`) judged by :func:`~qpbench.kkt.passes`. Where it fails,
:func:`~qpbench.certificate.compute_certificate` names the failing fields from the same answer.

:func:`solve_batch` cold-solves a batch of same-shape QPs over the cores. :func:`tracking_tick` is
one control period of a tracking network (a closed loop's fast path) in one compiled call, where
the rate is a saddle: the same step count and trajectory as
:meth:`~qpbench.rnn.tracking.TrackingRNN.solve`, bit for bit (the fast-loop tests compare them).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import prange

from qpbench import kkt
from qpbench.kernel_cache import njit
from qpbench.tolerances import Profile

from . import kernels
from .array_forms import fill_network
from .csr_forms import csr_network
from .integrators import ANDERSON_MEMORY
from .polish import polish_state
from .saddle import saddle_bound, saddle_squares

#: How much longer each stretch of Anderson steps between two polishes is than the last (:func:`advance_built`).
ANDERSON_POLISH_GROWTH = 8
#: The compiled iterations (:func:`advance_built`'s ``method``).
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
def advance_built(
    built, has_W, form_sign, network, y_sign, z_sign, T, t, arrays, xi, tau, max_steps, tol, method, polish_from
):  # pragma: no cover - compiled
    """Advance ``xi`` in place as :func:`~qpbench.rnn.integrators.integrate` does, on the network
    ``built`` (``((Kp, Ki, Kx), (Wp, Wi, Wx), c, lower, upper)`` of :func:`_network` on the arrays
    ``network``, the QP's ``(P, q, A, b, G, h)`` or their equilibrated copy); where it converges,
    :func:`certify` the state on the QP (``arrays``: :func:`certify`'s from ``P`` to ``eps_rel``;
    :func:`split`'s ``y_sign, z_sign, T, t``; ``form_sign``: the form's own ``y = form_sign * l``
    on ``network``).

    With ``polish_from > 0`` the state is polished (:func:`~qpbench.rnn.polish.polish_state`)
    before the first step, after ``polish_from`` steps, then after twice as many more (Anderson:
    eight times, as each stop restarts its memory: on ch6-fixed-point-t06.660 stops at 16, 48, 112,
    ... steps kept it from the equilibrium it reaches in 308 steps without), and so on; a polished
    state that passes the certificate ends the solve (``xi`` is set to it). Polished before any step,
    the zero state gives the KKT point of the equality rows alone (and of the bounds its gradient
    presses against): the answer wherever no inequality is active at an optimum, as on chapter 6's
    QPs whose every feasible point is optimal.

    Returns ``(outcome, steps, residual, rejected, passed, polished, x, y, z, z_box)``
    (``rejected``: the mixed steps the Anderson safeguard undid).
    """
    (Kp, Ki, Kx), (Wp, Wi, Wx), c, lower, upper = built
    Pn, qn, An, bn, Gn, hn = network
    lb, ub = arrays[6], arrays[7]
    chunk = 0 if polish_from > 0 else max_steps  # a zero chunk: the starting state is polished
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
        chunk = polish_from if chunk == 0 else chunk * (ANDERSON_POLISH_GROWTH if method == ANDERSON else 2)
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
    arrays (without ``W``, built straight into sparse rows: :func:`~qpbench.rnn.csr_forms.csr_network`),
    the fewest equal steps of at most the stable step (capped at ``max_steps``), and the Euler/RK4
    loop on ``xi`` in place, as :meth:`~qpbench.rnn.tracking.TrackingRNN.solve` does.

    Returns the loop's outcome, :data:`NOT_APPLICABLE` where the network does not apply, or
    :data:`NOT_A_SADDLE` (``xi`` untouched) where the step rule needs the eigendecomposition of a
    rate that is not a saddle (:mod:`~qpbench.rnn.saddle`).
    """
    if has_W:
        applies, K, W, c, lower, upper = _network(form, has_W, P, q, A, b, G, h, lb, ub)
        squares = saddle_squares(_linear_rate(K, W, has_W), q.shape[0]) if applies else np.empty(0)
        (Kp, Ki, Kx), (Wp, Wi, Wx) = kernels.to_csr(K), kernels.to_csr(W)
    else:  # the same network and saddle test without N^2 entries (on UR5's loop, 88 of a 102 us tick)
        applies, (Kp, Ki, Kx), c, lower, upper, squares = csr_network(form, P, q, A, b, G, h, lb, ub)
        Wp, Wi, Wx = np.zeros(1, dtype=np.int64), np.empty(0, dtype=np.int64), np.empty(0)
    if not applies:
        return NOT_APPLICABLE
    if squares.shape[0] == 0:
        return NOT_A_SADDLE
    steps = min(max(1, math.ceil(period_eps / min(cap, safety * saddle_bound(squares)))), max_steps)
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
    """The absolute tolerances of :data:`~qpbench.kkt.CHECKED` at ``profile`` (one array per profile:
    the kernels only read it)."""
    limits = profile.limits()
    return np.array([limits[name] for name in kkt.CHECKED])
