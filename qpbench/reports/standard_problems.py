"""The report's section on the book's networks on standard problems (a test set outside the book).

The book judges its networks on its own QPs only: a handful of variables and rows, well scaled.
A run on a field's test set (``make mm``: the Maros-Meszaros dense subset, or any ``--suite``)
says which of those problems each network certifies beside the reference solvers, and how its
time grows with size (:func:`~qpbench.timing.network_standing`).
"""

from __future__ import annotations

import pandas as pd

from qpbench.summary import classify_answers
from qpbench.timing import NETWORK_PREFIX, network_standing, outside_the_book, size_exponents

from .document import Figure, Section, Table, Text
from .figures import plot_time_against_size

TITLE = "Networks on standard problems"

EXPLAINED = (
    "The book's networks on the problems of this run that belong to no chapter (a test set: "
    "`make mm` runs the Maros-Meszaros dense subset that QPBENCH_MM_DIR points to). Per network and "
    "profile: the problems it applies to; correct, wrong, unresolved, no_answer as in the summary; the "
    "largest problem (variables + rows) it answered correctly; the exponent of its wall time against "
    "size over its correct answers; and the problems it answered correctly, smallest first."
)


def standard_problems_section(frame: pd.DataFrame | None) -> Section:
    """The networks' standing on the run's problems outside the book, with the reference solvers'
    time against size beside theirs; no blocks (left out) where the run has no such rows."""
    if frame is None:
        return Section(TITLE, [])
    table = network_standing(frame)
    if table.empty:
        return Section(TITLE, [])
    rows = outside_the_book(frame)
    problems = rows["problem"].nunique()
    reached = set(", ".join(table["correct_problems"]).split(", ")) - {""}
    blocks: list = [
        Text(
            f"{EXPLAINED} Of {problems} problems, {len(reached)} are answered correctly by at least one "
            "network at some profile."
        ),
        Table(table, "the networks on the problems outside the book (sort by a column's head)", sortable=True),
    ]
    for profile in table["profile"].unique():
        at = rows[rows["profile"] == profile]
        answered = at[classify_answers(at) == "correct"]
        if answered["solver"].astype(str).str.startswith(NETWORK_PREFIX).any():
            exponents = size_exponents(at, str(profile))
            blocks.append(
                Figure(
                    f"standard-time-size-{profile}.png",
                    plot_time_against_size(answered, exponents, f"outside the book, {profile} profile"),
                    f"wall time against size of the correct answers to the problems outside the book, {profile} "
                    "profile: the networks and the reference solvers, each with its exponent",
                )
            )
    return Section(TITLE, blocks)
