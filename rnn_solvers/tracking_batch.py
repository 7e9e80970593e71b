"""Batched tracking networks: the ticks of many closed loops of one network in one compiled call (issue 12).

A sweep runs many episodes of one scenario with one network, each a closed loop whose network
state is carried from tick to tick (:class:`~qpbench.rnn.tracking.TrackingRNN`). A
:class:`TrackingBatch` holds the states of B such episodes, ``xi`` ``(B, N)``, and advances all of
them by one control period in one call of :func:`~qpbench.rnn.compiled.tracking_ticks`: for each
episode, the :func:`~qpbench.rnn.compiled.tracking_tick` its own loop's array path runs, on the
same arrays and the same carried state, so each episode's commands are its own loop's, bit for bit.

A batch runs only what that tick runs: a network with a compiled form on a saddle rate
(:mod:`~qpbench.rnn.saddle`), on QPs laid out as the form's. An episode whose tick it does not
run (the network does not apply, the rate is no saddle, the state diverged) is marked in the
outcome; the caller takes it out of the batch and runs it the plain way.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeGuard

import numpy as np

from qpbench.solvers.base import Solver

from . import kernels
from .array_forms import ArrayForm
from .compiled import NOT_A_SADDLE, NOT_APPLICABLE, tracking_ticks
from .network import MAX_STEP, SAFETY
from .tracking import TrackingRNN

#: Outcomes of a tick the batch does not answer: the episode leaves the batch.
LEAVES = (NOT_APPLICABLE, NOT_A_SADDLE, kernels.DIVERGED)


class TrackingBatch:
    """The network states of B closed loops of one tracking network, advanced together.

    Build it with :meth:`for_solvers`. The states start at zero, as
    :meth:`TrackingRNN.start_episode` leaves them.

    Parameters
    ----------
    form :
        The network's compiled form.
    rk4 :
        RK4 rather than Euler.
    max_steps :
        :attr:`TrackingRNN.max_steps_per_tick`.
    period_eps : (B,)
        Each episode's control period over its network's time constant, ``dt / eps``.
    size :
        The state's length ``N = n + m + k``.
    """

    def __init__(self, form: ArrayForm, rk4: bool, max_steps: int, period_eps: np.ndarray, size: int) -> None:
        self.form, self.rk4, self.max_steps = form, rk4, max_steps
        self.period_eps = np.asarray(period_eps, dtype=float)
        self.xi = np.zeros((self.period_eps.shape[0], size))
        self.outcome = np.zeros(self.period_eps.shape[0], dtype=np.int64)

    @classmethod
    def for_solvers(cls, solvers: Sequence[Solver], dt: float, size: int) -> TrackingBatch | None:
        """The batch of ``solvers`` (one per episode) on ticks of ``dt`` seconds, or None where they are
        not all :class:`TrackingRNN` of one variant, method and step cap with a compiled form."""
        tracking = [s for s in solvers if cls.takes(s)]
        if not solvers or len(tracking) < len(solvers):
            return None
        first = tracking[0]
        form = first.compiled_form()
        setting = (first.variant, first.method, first.max_steps_per_tick)
        if form is None or any((s.variant, s.method, s.max_steps_per_tick) != setting for s in tracking):
            return None
        period_eps = np.array([dt / s.eps for s in tracking])
        return cls(form, first.method == "rk4", first.max_steps_per_tick, period_eps, size)

    @staticmethod
    def takes(solver: Solver) -> TypeGuard[TrackingRNN]:
        """Whether a batch can run ``solver``'s ticks: a :class:`TrackingRNN` with a compiled form."""
        return type(solver) is TrackingRNN and solver.compiled_form() is not None

    def advance(self, problem: tuple[np.ndarray, ...], active: np.ndarray) -> np.ndarray:
        """One control period of every ``active`` episode on its arrays ``problem = (P, q, A, b, G, h,
        lb, ub)`` (each with a leading axis of one row per episode); whether each episode stays in
        the batch (its tick ran; its command is then ``xi[e, :n]``)."""
        P, q, A, b, G, h, lb, ub = problem
        tracking_ticks(self.form.form, self.form.has_W, P, q, A, b, G, h, lb, ub, self.xi, self.period_eps,
                       self.max_steps, self.rk4, SAFETY, MAX_STEP, active, self.outcome)  # fmt: skip
        return active & ~np.isin(self.outcome, LEAVES)
