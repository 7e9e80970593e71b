"""What the report expects of each artefact it reads: the columns its sections use, and their kinds.

An artefact that lacks one, holds a value of the wrong kind there, or has no row is damaged:
:func:`check_frame` says what is wrong in one line, and the report leaves the artefact out
(``qpbench report`` names it and renders the rest).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import pandas as pd

from qpbench.result import SolveStatus

_STATUSES = {status.value for status in SolveStatus}


def _number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and not math.isinf(value)


#: Each kind of column and whether a cell is of it (NaN and None stand for "not measured" where allowed).
KINDS: dict[str, Callable[[object], bool]] = {
    "text": lambda v: isinstance(v, str),
    "key": lambda v: isinstance(v, str | int | float) and not isinstance(v, bool),  # CSV reads "6.16" as a number
    "number": lambda v: v is None or _number(v),
    "seconds": lambda v: v is None or (_number(v) and not v < 0),  # type: ignore[operator]
    "chapter": lambda v: v is None or (_number(v) and float(v).is_integer() and 1 <= v <= 99),  # type: ignore[arg-type, operator]
    "flag": lambda v: isinstance(v, bool),
    "status": lambda v: v in _STATUSES,
}

#: Artefact (its file's stem) to the columns the report reads and their kinds.
SCHEMAS: dict[str, dict[str, str]] = {
    "results": {
        "problem": "text",
        "solver": "text",
        "profile": "text",
        "status": "status",
        "chapter": "chapter",
        "wall_time": "seconds",
        "certified": "flag",
        "convex": "flag",
        "reference_certified": "flag",
    },
    "claims": {"claim": "text", "verdict": "text"},
    "rnn-verdicts": {"chapter": "chapter", "variant": "text", "verdict": "text", "steps": "number"},
    "rnn-curves": {"chapter": "chapter", "problem": "text", "variant": "text", "time_eps": "number"},
    "errata-demos": {"key": "key"},
    "bench-cold": {"chapter": "chapter", "solver": "text"},
    "bench-scaling-times": {"solver": "text"},
    "sweep": {"episode": "text", "solver": "text", "scenario": "text", "status": "text"},
}


def check_frame(frame: pd.DataFrame, artefact: str) -> str:
    """What is wrong with ``frame`` as the artefact ``artefact`` (``""``: nothing)."""
    if not isinstance(frame, pd.DataFrame) or frame.empty:
        return "no rows"
    schema = SCHEMAS.get(artefact, {})
    missing = [column for column in schema if column not in frame.columns]
    if missing:
        return f"no column {missing}"
    for column, kind in schema.items():
        cells = frame[column].astype(object).where(frame[column].notna(), None).tolist()
        wrong = next((value for value in cells if not KINDS[kind](_plain(value))), _ALL_RIGHT)
        if wrong is not _ALL_RIGHT:
            return f"column '{column}' holds {wrong!r}, expected {kind} values"
    return ""


_ALL_RIGHT = object()


def _plain(value: object) -> object:
    """A NumPy scalar as the Python value it holds (``numpy.int64(4)`` is 4)."""
    item = getattr(value, "item", None)
    return item() if callable(item) and not isinstance(value, str) else value
