"""The record of a closed-loop run: its time series, and where it stopped if it diverged."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from qpbench.qp import QP
from qpbench.result import SolveStatus


@dataclass(frozen=True)
class Divergence:
    """Where and why a closed loop stopped before its end: the loop's state left what a QP can be
    built from (an entry past :data:`~qpbench.validation.MAX_MAGNITUDE`, a NaN joint angle).

    Attributes
    ----------
    tick, t :
        The first tick that could not run, and its time (s).
    reason :
        What went wrong on it.
    """

    tick: int
    t: float
    reason: str

    def as_dict(self) -> dict[str, object]:
        """The divergence as JSON-ready fields."""
        return {"tick": self.tick, "t": self.t, "reason": self.reason}

    def __str__(self) -> str:
        return f"diverged at tick {self.tick} (t = {self.t:g} s): {self.reason}"


@dataclass
class Trajectory:
    """Time series of a closed-loop run.

    Attributes
    ----------
    t : (N,)
        Tick times (s).
    theta : (N, n)
        Joint angles at each tick (rad).
    u : (N, n)
        Joint velocity commanded at each tick (rad/s).
    status : list of SolveStatus
        Solver status at each tick.
    measures :
        Scenario measures per tick (tracking error, distances, ...); with a reference solver
        alongside also ``gap`` (``|u - x*|_inf`` to the exact per-tick optimum, rad/s) and
        ``primal_residual`` (certificate of the command actually sent).
    harvested :
        QPs kept every ``harvest_every`` ticks.
    divergence :
        Where the loop stopped before its end (the series then hold the ticks before), or None.
    """

    t: np.ndarray
    theta: np.ndarray
    u: np.ndarray
    status: list[SolveStatus]
    measures: dict[str, np.ndarray]
    harvested: list[QP] = field(default_factory=list)
    divergence: Divergence | None = None

    @property
    def failures(self) -> int:
        """Ticks on which the solver returned no solution."""
        return sum(s is not SolveStatus.SOLVED for s in self.status)

    def to_frame(self) -> pd.DataFrame:
        """One row per tick: ``t``, ``theta_i``, ``u_i``, ``status`` and every measure."""
        columns: dict[str, object] = {"t": self.t}
        columns.update({f"theta_{i + 1}": self.theta[:, i] for i in range(self.theta.shape[1])})
        columns.update({f"u_{i + 1}": self.u[:, i] for i in range(self.u.shape[1])})
        columns["status"] = [s.value for s in self.status]
        columns.update(self.measures)
        return pd.DataFrame(columns)

    @classmethod
    def from_frame(cls, frame: pd.DataFrame) -> Trajectory:
        """The trajectory :meth:`to_frame` wrote (harvested QPs are not kept)."""
        n = sum(1 for column in frame.columns if column.startswith("theta_"))
        theta = frame[[f"theta_{i + 1}" for i in range(n)]].to_numpy(dtype=float)
        u = frame[[f"u_{i + 1}" for i in range(n)]].to_numpy(dtype=float)
        fixed = {"t", "status", *(f"theta_{i + 1}" for i in range(n)), *(f"u_{i + 1}" for i in range(n))}
        measures = {c: frame[c].to_numpy(dtype=float) for c in frame.columns if c not in fixed}
        status = [SolveStatus(value) for value in frame["status"]]
        return cls(frame["t"].to_numpy(dtype=float), theta, u, status, measures)
