"""Convergence curves of each chapter's networks, as ``qpbench verify-rnn --out`` writes them for the report.

On one feasible problem per chapter (the middle one of its certified problems), every network
of the chapter record's ``curves`` is integrated cold (explicit Euler, stable step) at the high
profile; a curve is its natural residual and its distance to the reference optimum against RNN
time in units of eps.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from qpbench.problems.book import CHAPTERS
from qpbench.qp import QP
from qpbench.reference import compute_reference
from qpbench.rnn import RNNSolver
from qpbench.tolerances import PROFILES

#: Columns of the curves table.
COLUMNS = ("chapter", "problem", "variant", "time_eps", "natural_residual", "distance")


def compute_curves(problems: Sequence[QP], every: int = 25) -> pd.DataFrame:
    """One row per recorded step (every ``every`` Euler steps) of each chapter's curve networks."""
    frames = []
    for chapter in CHAPTERS:
        feasible = [qp for qp in problems if qp.metadata.chapter == chapter.number and compute_reference(qp).certified]
        if not feasible:
            continue
        qp = feasible[len(feasible) // 2]
        x_ref = compute_reference(qp).x
        for variant in chapter.curves:
            result = RNNSolver(variant, history_every=every).solve(qp, PROFILES["high"])
            history = result.extras.get("history")
            if history is None or not len(history):
                continue
            frames.append(
                pd.DataFrame(
                    {
                        "chapter": chapter.number,
                        "problem": qp.problem_id,
                        "variant": variant,
                        "time_eps": history[:, 0],
                        "natural_residual": history[:, 1],
                        "distance": np.max(np.abs(result.extras["history_x"] - x_ref), axis=1),
                    }
                )
            )
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(COLUMNS))
