"""Time ratios that survive a noisy machine: paired, interleaved solves and a bootstrap interval.

A solver's time divided by the anchor's (DAQP's), each measured minutes apart, moves with
whatever else the machine does meanwhile: one slow minute is a "regression". Here each problem's
ratio is measured *paired*: the solver and the anchor solve it in turn, ``rounds`` times, the one
that goes first alternating, in this process and with the clock around each :meth:`solve` call
(a solver's own report of its time is not used). A problem's ratio is the median of the solver's
times over the median of the anchor's; the suite's is the geometric mean over problems, with a
percentile bootstrap interval over problems (:func:`estimate_ratio`). Load that slows both
solvers of a pair cancels in the ratio, a preempted solve is outvoted by the median, and the
interval says how far the problems disagree.

:func:`qpbench.baseline.compare_to_baseline` fails a solver on speed only when the interval's
*lower* end is above the allowed slowdown of the baseline's ratio.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .capture import captured_output
from .defaults import SPEED_ROUNDS
from .execution import solve_safely
from .qp import QP
from .solvers import Solver
from .tolerances import Profile

#: Bootstrap resamples of the problems, and the interval's confidence.
RESAMPLES = 2000
CONFIDENCE = 0.95


@dataclass(frozen=True)
class RatioEstimate:
    """A geometric mean of per-problem ratios with its interval: a solver's time ratio to the
    anchor, or a slowdown (that ratio now over the baseline's).

    Attributes
    ----------
    ratio :
        Geometric mean over problems of the per-problem ratios (median solver time / median
        anchor time).
    low, high :
        The bootstrap interval of ``ratio`` (``CONFIDENCE``, resampling problems).
    rounds :
        Paired rounds per problem.
    per_problem :
        Each problem's ratio (the problems both solvers certified), in order.
    """

    ratio: float
    low: float
    high: float
    rounds: int
    per_problem: Mapping[str, float] = field(default_factory=dict)

    @property
    def problems(self) -> tuple[str, ...]:
        """The problems it was measured on."""
        return tuple(self.per_problem)

    def as_dict(self) -> dict:
        """JSON-ready fields (NaN as ``None``)."""
        return {
            "ratio": _or_none(self.ratio),
            "low": _or_none(self.low),
            "high": _or_none(self.high),
            "rounds": self.rounds,
            "problems": dict(self.per_problem),
        }

    def __str__(self) -> str:
        level = f"{CONFIDENCE:.0%}"
        return f"{self.ratio:.3g} ({level} interval {self.low:.3g}-{self.high:.3g}, {len(self.problems)} problems)"


def time_pair(solver: Solver, anchor: Solver, qp: QP, profile: Profile, rounds: int = SPEED_ROUNDS) -> float:
    """Median time of ``solver`` over median time of ``anchor`` on ``qp``, solving in turn.

    One untimed solve of each first (imports, first calls); then ``rounds`` rounds, the anchor
    first in even rounds, the solver first in odd ones.
    """
    times: dict[int, list[float]] = {0: [], 1: []}
    pair = (solver, anchor)
    with captured_output():
        for who in (0, 1):
            solve_safely(pair[who], qp, profile)
        for round_ in range(rounds):
            for who in (1, 0) if round_ % 2 == 0 else (0, 1):
                start = time.perf_counter()
                solve_safely(pair[who], qp, profile)
                times[who].append(time.perf_counter() - start)
    return float(np.median(times[0]) / np.median(times[1]))


def estimate_ratio(
    ratios: Mapping[str, float], rounds: int, resamples: int = RESAMPLES, seed: int = 0
) -> RatioEstimate:
    """The geometric mean of per-problem ``ratios`` with its percentile bootstrap interval.

    Problems are resampled with replacement ``resamples`` times (a fixed ``seed``: the same
    ratios give the same interval).
    """
    logs = np.log(np.array(list(ratios.values()), dtype=float))
    if not len(logs):
        return RatioEstimate(math.nan, math.nan, math.nan, rounds)
    rng = np.random.default_rng(seed)
    means = logs[rng.integers(0, len(logs), size=(resamples, len(logs)))].mean(axis=1)
    tail = (1.0 - CONFIDENCE) / 2 * 100
    low, high = np.percentile(means, [tail, 100 - tail])
    return RatioEstimate(float(np.exp(logs.mean())), float(np.exp(low)), float(np.exp(high)), rounds, dict(ratios))


def _or_none(value: float) -> float | None:
    return None if math.isnan(value) else value


def compute_paired_ratios(
    solvers: Mapping[str, Solver],
    anchor: Solver,
    problems: Mapping[str, Sequence[QP]],
    profile: Profile,
    rounds: int = SPEED_ROUNDS,
) -> dict[str, RatioEstimate]:
    """Each solver's :class:`RatioEstimate` to ``anchor`` on its ``problems[name]`` (those both certified)."""
    estimates = {}
    for name, solver in solvers.items():
        ratios = {qp.problem_id: time_pair(solver, anchor, qp, profile, rounds) for qp in problems.get(name, ())}
        estimates[name] = estimate_ratio(ratios, rounds)
    return estimates
