"""Tracking (closed-loop) mode: the RNN state is carried from tick to tick while the robot moves.

Each tick the network of that tick's QP is integrated for one control period ``dt``, from the
state the last tick left: ``x`` (the joint-velocity command) is carried, and so are the
multipliers of every block that is still there with the same number of rows; rows that
appear (an obstacle or contact row) start at zero. This is how the book runs its networks.
"""

from __future__ import annotations

import math
import time
from importlib import metadata

import numpy as np

from qpbench.exceptions import QPBenchError
from qpbench.qp import QP
from qpbench.result import SolveResult, SolveStatus
from qpbench.solvers.base import Solver
from qpbench.tolerances import Profile

from .integrators import integrate
from .network import stable_step
from .variants import VARIANTS


class TrackingRNN(Solver):
    """A book network run online, one control period per :meth:`solve` call.

    Parameters
    ----------
    variant :
        Key of :data:`~qpbench.rnn.variants.VARIANTS`.
    eps :
        The network's time constant (s), e.g. 0.001 in Sect. 4.4.
    method :
        ``euler`` or ``rk4``; each tick takes the fewest equal steps of at most the stable step.
    max_steps_per_tick :
        Cap on those steps (stiff networks, e.g. chapter 6's, would need millions): past it the
        tick runs with a larger step than the stable one, and a divergence is reported as such.
    """

    def __init__(
        self, variant: str = "rnn-generic", eps: float = 1e-3, method: str = "euler", max_steps_per_tick: int = 10_000
    ) -> None:
        if not eps > 0:
            raise QPBenchError(f"eps must be > 0 (s), got {eps}")
        self.variant = VARIANTS[variant]
        self.eps, self.method, self.max_steps_per_tick = eps, method, max_steps_per_tick
        self.name = f"{variant}-tracking"
        self.version = metadata.version("qpbench")
        self.checked_against_reference = True
        self.dt: float | None = None
        self._state: dict[str | tuple[str, str], np.ndarray] = {}

    def start_episode(self, dt: float) -> None:
        """Reset the network state (zero) for a run with control period ``dt`` (s)."""
        self.dt = dt
        self._state = {}

    def _initial_state(self, qp: QP, size: int) -> np.ndarray:
        """The last tick's state, carried block by block (a block that changed size starts at zero)."""
        xi = np.zeros(size)
        if "x" in self._state and self._state["x"].shape == (qp.n,):
            xi[: qp.n] = self._state["x"]
        offset = qp.n
        for block in qp.eq_blocks + qp.ineq_blocks:
            carried = self._state.get((block.kind, block.name))
            if carried is not None and carried.shape == (block.size,):
                xi[offset : offset + block.size] = carried
            offset += block.size
        return xi

    def _store(self, qp: QP, xi: np.ndarray) -> None:
        xi = xi.copy()  # one copy; the blocks below are views of it
        self._state = {"x": xi[: qp.n]}
        offset = qp.n
        for block in qp.eq_blocks + qp.ineq_blocks:
            self._state[(block.kind, block.name)] = xi[offset : offset + block.size]
            offset += block.size

    def solve(self, qp: QP, profile: Profile) -> SolveResult:
        """Advance the network by one control period on ``qp``; the command is the state's ``x``."""
        if self.dt is None:
            raise QPBenchError(f"{self.name}: call start_episode(dt) before the first tick")
        start = time.perf_counter()
        result = SolveResult(qp, self.name, self.version, profile.name, SolveStatus.NOT_SOLVED)
        network, why = self.variant.try_build(qp)
        if network is None:
            result.status, result.reason = SolveStatus.UNSUPPORTED, why
            return result
        xi = self._initial_state(qp, network.size)
        period_eps = self.dt / self.eps
        steps = min(max(1, math.ceil(period_eps / stable_step(network))), self.max_steps_per_tick)
        integration = integrate(network, xi, period_eps / steps, steps, 0.0, self.method)
        result.wall_time = time.perf_counter() - start
        result.iterations = integration.steps
        result.extras = {"natural_residual": integration.residual, "time_eps": integration.time_eps}
        if integration.outcome == "diverged":
            result.status = SolveStatus.DIVERGED
            result.reason = "network state not finite or beyond 1e12"
            self._state = {}
            return result
        self._store(qp, xi)
        result.status = SolveStatus.SOLVED
        result.x, result.y, result.z, result.z_box = network.split(xi.copy())
        return result
