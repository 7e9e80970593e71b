"""Batched tracking networks: the ticks of many closed loops of one network in one compiled call (issue 12).

A sweep runs many episodes of one scenario with one network, each a closed loop whose network
state is carried from tick to tick (:class:`~qpbench.rnn.tracking.TrackingRNN`). A
:class:`TrackingBatch` holds the states of B such episodes, ``xi`` ``(B, N)``, and advances all of
them by one control period in one call of :func:`~qpbench.rnn.compiled.tracking_ticks`: for each
episode, the :func:`~qpbench.rnn.compiled.tracking_tick` its own loop's array path runs, on the
same arrays and the same carried state, so each episode's commands are its own loop's, bit for bit.

Where an episode's rate is no saddle (the LVI network), the step rule needs LAPACK's
eigenvalues: that episode's tick runs as its array path runs it then,
:meth:`~qpbench.rnn.tracking.TrackingRNN.tick_with_eigenvalues` from Python. An episode whose
tick neither runs (the network does not apply to its QP, or its state diverged) leaves the
batch: the caller runs it the plain way.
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
LEAVES = (NOT_APPLICABLE, kernels.DIVERGED)


class TrackingBatch:
    """The network states of B closed loops of one tracking network, advanced together.

    Build it with :meth:`for_solvers`. The states start at zero, as
    :meth:`TrackingRNN.start_episode` leaves them.

    Parameters
    ----------
    solvers :
        One network per episode, their episodes started, all of one variant, method and step cap.
    form :
        Their compiled form.
    size :
        The state's length ``N = n + m + k``.
    dt :
        The control period (s).
    """

    def __init__(self, solvers: Sequence[TrackingRNN], form: ArrayForm, size: int, dt: float) -> None:
        first = solvers[0]
        self.solvers, self.form = list(solvers), form
        self.rk4, self.max_steps = first.method == "rk4", first.max_steps_per_tick
        self.period_eps = np.array([dt / s.eps for s in solvers])  # each episode's dt / eps
        self.xi = np.zeros((len(solvers), size))
        self.outcome = np.zeros(len(solvers), dtype=np.int64)
        self._buffers = (np.empty((size, size)), np.empty((size, size)), *(np.empty(size) for _ in range(3)))

    @classmethod
    def for_solvers(cls, solvers: Sequence[Solver], dt: float, size: int) -> TrackingBatch | None:
        """The batch of ``solvers`` (one per episode, each started here on ticks of ``dt`` seconds), or
        None where they are not all :class:`TrackingRNN` of one variant, method and step cap with a
        compiled form."""
        tracking = [s for s in solvers if cls.takes(s)]
        if not solvers or len(tracking) < len(solvers):
            return None
        first = tracking[0]
        form = first.compiled_form()
        setting = (first.variant, first.method, first.max_steps_per_tick)
        if form is None or any((s.variant, s.method, s.max_steps_per_tick) != setting for s in tracking):
            return None
        for solver in tracking:
            solver.start_episode(dt)
        return cls(tracking, form, size, dt)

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
        for e in np.flatnonzero(active & (self.outcome == NOT_A_SADDLE)):  # the step rule from LAPACK
            arrays = tuple(array[e] for array in problem)
            self.outcome[e] = self.solvers[e].tick_with_eigenvalues(
                self.form, self._buffers, arrays, self.xi[e], self.rk4
            )
        return active & ~np.isin(self.outcome, LEAVES)
