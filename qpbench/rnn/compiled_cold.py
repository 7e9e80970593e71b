"""A cold solve in one compiled call: the network built, stepped, tightened, polished and certified.

:class:`~qpbench.rnn.static.RNNSolver` runs a network with an array form this way
(:class:`CompiledNetwork`): :func:`cold_solve` does, in compiled code, the tightening rounds of
the solver's own loop (:meth:`~qpbench.rnn.static.RNNSolver.solve`) over
:func:`~qpbench.rnn.compiled.advance_built`, on the QP's arrays or their equilibrated copy
(:mod:`~qpbench.rnn.compiled_equilibration`). On chapter 6's QPs of four variables a solve spent
some 40 us of 90 in Python and in numba's dispatch of five calls (building, equilibrating,
stepping, certifying), about what DAQP needs for the whole solve through qpsolvers; here the
arrays cross once each way.

The call returns to Python after each chunk of :data:`~qpbench.rnn.static.CHUNK_WORK`
multiply-adds that ends without converging, so that the solver looks at its time limit (the
rounds go on where they stopped); on the book's QPs the budget is smaller than a chunk and a solve
is one call. The steps, state and answer are the solver's loop's over the compiled pieces, bit for
bit (the compiled-solve tests compare them with the Python builders' networks).
"""

from __future__ import annotations

import time

import numpy as np

from qpbench.certificate import compute_certificate, kernel_arrays
from qpbench.kernel_cache import njit
from qpbench.qp import QP
from qpbench.tolerances import Profile

from . import kernels
from .array_forms import ArrayForm
from .compiled import METHODS, _linear_rate, _network, _norm_step, advance_built, limits_of, prepare
from .compiled import certify as certify_state
from .compiled_equilibration import equilibrate_arrays
from .integrators import OUTCOMES, ColdRun
from .network import MAX_STEP, stable_step_of_rate

#: What :func:`cold_solve` ended with: the solve is over, a chunk ended (Python looks at the clock
#: and calls again), or the network does not apply to the QP.
DONE, MORE, NOT_APPLICABLE = range(3)


@njit(cache=True)
def _joined(x, y, z, z_box):  # pragma: no cover - compiled
    """``[x; y; z; z_box]`` in one array: one array crosses into Python, not four."""
    return np.concatenate((x, y, z, z_box))


@njit(cache=True)
def _rounds(
    form, has_W, form_sign, network, y_sign, z_sign, T, t, arrays, convex, tau, max_steps, max_time_eps,
    chunk_work, fractions, primal, method, polish_from, xi, first, steps, time_eps, rejected,
):  # fmt: skip  # pragma: no cover - compiled
    """:func:`cold_solve` on the network ``form`` of the arrays ``network`` (the QP's or their
    equilibrated copy's), its state mapped back by ``y_sign, z_sign, T, t``."""
    Pn, qn, An, bn, Gn, hn = network
    lb, ub = arrays[6], arrays[7]
    applies, K, W, c, lower, upper = _network(form, has_W, Pn, qn, An, bn, Gn, hn, lb, ub)
    if not applies:
        return NOT_APPLICABLE, first, steps, time_eps, rejected, 0, 0.0, 0.0, False, False, np.empty(0)
    if tau <= 0.0:
        tau = _norm_step(_linear_rate(K, W, has_W), MAX_STEP)
    budget = int(min(max_steps, max_time_eps / tau))
    (Kp, Ki, Kx), (Wp, Wi, Wx) = kernels.to_csr(K), kernels.to_csr(W)
    per_chunk = max(100, int(chunk_work / (K.shape[0] + Kx.shape[0] + Wx.shape[0])))  # step_work's multiply-adds
    built = ((Kp, Ki, Kx), (Wp, Wi, Wx), c, lower, upper)
    outcome, residual, passed, polished, answer = kernels.BUDGET, np.inf, False, False, np.empty(0)
    for r in range(first, fractions.shape[0]):
        while True:
            outcome, done, residual, undone, passed, polished, x, y, z, z_box = advance_built(
                built, has_W, form_sign, network, y_sign, z_sign, T, t, arrays, xi, tau, min(budget - steps, per_chunk),
                fractions[r] * primal, method, polish_from,
            )  # fmt: skip
            steps, time_eps, rejected = steps + done, time_eps + done * tau, rejected + undone
            if outcome != kernels.BUDGET or steps >= budget:
                break
            return MORE, r, steps, time_eps, rejected, outcome, tau, residual, False, polished, answer
        answer = _joined(x, y, z, z_box)
        if outcome != kernels.CONVERGED or (passed and convex):
            break
    return DONE, 0, steps, time_eps, rejected, outcome, tau, residual, passed and convex, polished, answer


@njit(cache=True)
def cold_solve(
    form, has_W, y_sign, equilibrated, P, q, A, b, G, h, lb, ub, eq_stops, ineq_stops, P_norm, limits, eps_rel,
    convex, tau, max_steps, max_time_eps, chunk_work, fractions, primal, method, polish_from, xi, first, steps,
    time_eps, rejected,
):  # fmt: skip  # pragma: no cover - compiled
    """A cold solve of the network ``form`` from the state ``xi`` (in place), as
    :meth:`~qpbench.rnn.static.RNNSolver.solve` runs it: to the natural residual ``fraction *
    primal`` of each of ``fractions`` in turn until the certificate passes (where the QP is
    ``convex``), at most ``min(max_steps, max_time_eps / tau)`` steps of ``tau`` (``tau <= 0``: the
    norm step, :func:`~qpbench.rnn.compiled.prepare`), polishing from ``polish_from`` steps on
    (:func:`~qpbench.rnn.compiled.advance_built`), on the equilibrated copy where ``equilibrated``.

    ``first, steps, time_eps, rejected`` (the round to start in and the totals so far) are zeros,
    or what a call that ended with :data:`MORE` returned, to go on. Returns ``(status, first,
    steps, time_eps, rejected, outcome, tau, residual, passed, polished, answer)``: :data:`DONE`,
    :data:`MORE` (a chunk of ``chunk_work`` multiply-adds ended before the budget) or
    :data:`NOT_APPLICABLE`; the last integration's kernel outcome and natural residual; whether
    the answer ``[x; y; z; z_box]`` passed (``z_box`` empty without a box; the answer is empty where
    the last integration did not converge).
    """
    arrays = (P, q, A, b, G, h, lb, ub, eq_stops, ineq_stops, P_norm, limits, eps_rel)
    run = (convex, tau, max_steps, max_time_eps, chunk_work, fractions, primal, method, polish_from, xi)
    progress = (first, steps, time_eps, rejected)
    if equilibrated:
        network, y_scale, z_scale, T, t = equilibrate_arrays(P, q, A, b, G, h)
        return _rounds(form, has_W, y_sign, network, y_sign * y_scale, z_scale, T, t, arrays, *run, *progress)
    network = (P, q, A, b, G, h)
    no_shift = np.zeros((0, q.shape[0]))
    return _rounds(form, has_W, y_sign, network, y_sign, 1.0, no_shift, no_shift[0], arrays, *run, *progress)


class CompiledNetwork:
    """A variant's network at one profile, solved cold in compiled code (:func:`cold_solve`) on any
    QP it applies to (:meth:`applies_to`).

    :class:`~qpbench.rnn.static.RNNSolver` builds one per profile and calls :meth:`solve` on each QP:
    what does not change from QP to QP (the form, the method, the profile's limits) is set here, once.
    Around a compiled solve of some 20 us (chapter 6 at mid), the Python of building these for each
    solve cost 4-5 us in a benchmark's alternating blocks (issue 26).

    Parameters
    ----------
    form :
        The variant's array form.
    method :
        A compiled iteration: ``euler``, ``rk4`` or ``anderson`` (:data:`~qpbench.rnn.compiled.METHODS`).
    profile :
        The accuracy profile the answers are certified at.
    equilibrated :
        Build the network on the QP's equilibrated copy (:mod:`~qpbench.rnn.compiled_equilibration`).
    polish_from :
        Polish the state before the first step, after that many steps and on
        (:func:`~qpbench.rnn.compiled.advance_built`); 0: never.
    """

    __slots__ = ("form", "method", "profile", "equilibrated", "polish_from", "_head", "_judge")

    def __init__(
        self, form: ArrayForm, method: str, profile: Profile, equilibrated: bool = False, polish_from: int = 0
    ) -> None:
        if method not in METHODS:
            raise ValueError(f"method: {method!r} is not compiled; expected one of {sorted(METHODS)}")
        self.form, self.method, self.profile = form, method, profile
        self.equilibrated, self.polish_from = equilibrated, polish_from
        self._head = (form.form, form.has_W, form.y_sign, equilibrated)
        self._judge = (limits_of(profile), profile.eps_rel)

    def applies_to(self, qp: QP) -> bool:
        """Whether the network's blocks are ``qp``'s (a chapter's network on another chapter's QP is
        not). Whether it applies to the QP's values, :meth:`solve` says."""
        blocks = self.form.blocks
        return blocks is None or tuple(block.name for block in qp.blocks) == blocks

    def network_arrays(self, qp: QP) -> tuple[tuple[np.ndarray, ...], tuple]:
        """``((P, q, A, b, G, h), mapping)``: the arrays the network is built on (``qp``'s, or their
        equilibrated copy) and the map of its state back to the QP's answer (``y_sign, z_sign, T,
        t`` of :func:`~qpbench.rnn.compiled.split`)."""
        P, q, A, b, G, h = kernel_arrays(qp)[:6]
        y_sign = self.form.y_sign
        if not self.equilibrated:
            return (P, q, A, b, G, h), (y_sign, 1.0, np.zeros((0, q.shape[0])), np.zeros(0))
        network, y_scale, z_scale, T, t = equilibrate_arrays(P, q, A, b, G, h)
        return network, (y_sign * y_scale, z_scale, T, t)

    def stable_step(self, qp: QP) -> float | None:
        """:func:`~qpbench.rnn.network.stable_step` of this network on ``qp`` (None where it does not apply)."""
        lb, ub = kernel_arrays(qp)[6:8]
        network, _ = self.network_arrays(qp)
        applies, rate, _, _ = prepare(self.form.form, self.form.has_W, *network, lb, ub, MAX_STEP)
        return stable_step_of_rate(rate, n=qp.n) if applies else None

    def certify(self, qp: QP, xi: np.ndarray) -> tuple[bool, tuple]:
        """Whether the state ``xi`` passes the certificate on ``qp`` in compiled code (convexity
        apart), and its answer ``(x, y, z, z_box)`` (``z_box`` None without a box)."""
        _, mapping = self.network_arrays(qp)
        passed, x, y, z, z_box = certify_state(xi, *mapping, *kernel_arrays(qp), qp.P_norm, *self._judge)
        return bool(passed), (x, y, z, z_box if qp.lb is not None else None)

    def solve(
        self,
        qp: QP,
        tau: float | None,
        max_steps: int,
        max_time_eps: float,
        fractions: np.ndarray,
        chunk_work: float,
        start: float,
        xi: np.ndarray | None = None,
    ) -> ColdRun | None:
        """:func:`cold_solve` of ``qp`` from ``xi`` (in place; the zero state if None) to the natural
        residuals ``fractions`` of the profile's primal tolerance, each chunk of ``chunk_work``
        multiply-adds followed by a look at the profile's time limit, counted from ``start``
        (``time.perf_counter``); ``tau`` None: the norm step (Anderson) or the stable step. None where
        the network does not apply to the QP (its Python builder says why)."""
        if tau is None and self.method != "anderson":
            tau = self.stable_step(qp)
            if tau is None:
                return None
        profile = self.profile
        arrays = kernel_arrays(qp)
        n, m, k = qp.n, arrays[2].shape[0], arrays[4].shape[0]
        xi = np.zeros(n + m + k) if xi is None else xi  # [x; l; mu]
        arguments = (
            *self._head, *arrays, qp.P_norm, *self._judge, qp.is_convex, tau or 0.0, max_steps, max_time_eps,
            chunk_work, fractions, profile.primal, METHODS[self.method], self.polish_from, xi,
        )  # fmt: skip
        progress: tuple | list = (0, 0, 0.0, 0)  # (first round, steps, time in eps, rejected) so far
        while True:
            status, *progress, outcome, tau, residual, passed, polished, answer = cold_solve(*arguments, *progress)
            timed_out = time.perf_counter() - start > profile.time_limit
            if status != MORE or timed_out:
                break
        if status == NOT_APPLICABLE:
            return None
        _, steps, time_eps, rejected = progress
        if outcome != kernels.CONVERGED:
            return ColdRun(OUTCOMES[outcome], steps, time_eps, tau, residual, rejected, polished, timed_out)
        z_box = answer[n + m + k :] if qp.lb is not None else None
        split = (answer[:n], answer[n : n + m], answer[n + m : n + m + k], z_box)
        violations = [] if passed else compute_certificate(qp, *split).violations(profile)
        return ColdRun("converged", steps, time_eps, tau, residual, rejected, polished, timed_out, split, violations)
