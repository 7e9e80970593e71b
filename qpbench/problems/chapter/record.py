"""The record that makes a book chapter one thing: its QP, scenarios, random states, claims, figures.

Every chapter module (``qpbench/problems/chN/chapter.py``) ends with one :class:`Chapter`;
:data:`qpbench.problems.book.CHAPTERS` lists them, and everything that goes over the
chapters (the default suite, the claims table, ``qpbench simulate``, the report's sections,
the benchmarks) reads them from there. Adding a chapter is one module plus its line in that
list (and its tests).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from qpbench.problems.chapter.claim import Claim
from qpbench.problems.loop.scenario import Scenario
from qpbench.qp import QP

#: ``sample(count, rng)``: ``count`` seeded random instances of the chapter's QP.
Sampler = Callable[[int, np.random.Generator], list[QP]]


@dataclass(frozen=True)
class Chapter:
    """One chapter of the book as qpbench runs it.

    Attributes
    ----------
    number, title :
        Chapter number (1-6) and what it is about.
    builder :
        The function that builds the chapter's QP (its module's docstring is the formulation,
        with the book's equation numbers, that the report shows).
    scenarios :
        Scenario factories by name (``qpbench simulate NAME``); each builds a :class:`Scenario`.
    sample :
        Seeded random instances for the default suite (:data:`Sampler`).
    random_count :
        How many random instances the default suite keeps.
    harvest :
        Closed loops the default suite takes instances from: ``(scenario, every)`` with
        ``every`` in ticks, or ``None`` for three instances (the start, T/3 and 2T/3).
    loop_network :
        The chapter's own network, the one that runs in its closed loops (``qpbench bench rnn``).
    report_loop :
        The closed loop the report draws for the chapter.
    curves :
        Networks whose convergence curves the report draws on the chapter's problems.
    claims :
        The chapter's numeric claims (``qpbench claims``).
    """

    number: int
    title: str
    builder: Callable[..., QP]
    scenarios: Mapping[str, Callable[..., Scenario]]
    sample: Sampler
    random_count: int
    harvest: tuple[tuple[str, int | None], ...]
    loop_network: str
    report_loop: str
    curves: tuple[str, ...]
    claims: tuple[Claim, ...]
