"""The default static suite: closed-loop instances of the book's scenarios plus seeded random states.

Each chapter's record says which closed loops to harvest (every few ticks, or at the start, T/3
and 2T/3; all driven by a reference solver) and how many seeded random instances to draw
(:mod:`qpbench.problems.chapter.sampling`). The suite is deterministic; importing this module registers
it as ``default`` (:func:`qpbench.suites.load_suite` builds and caches it).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np

from qpbench.problems.book import CHAPTERS, get_chapter, get_scenario
from qpbench.problems.chapter.sampling import harvest
from qpbench.progress import progress_bar
from qpbench.qp import QP
from qpbench.suites import register_suite

SEED = 20261212
#: The order in which the chapters draw their random instances from the one seeded stream (and
#: the order of the suite): the order the suite was published in. Changing it changes every
#: random instance.
DRAW_ORDER = (4, 2, 6, 1, 3, 5)


def _harvest(name: str, every: int | None) -> list[QP]:
    return harvest(get_scenario(name), every)


def build_default_suite() -> list[QP]:
    """Build the default suite from scratch (about 35 s, with a progress bar on a terminal)."""
    rng = np.random.default_rng(SEED)
    parts: list[Callable[[], list[QP]]] = []
    for number in DRAW_ORDER:
        chapter = get_chapter(number)
        parts += [partial(_harvest, name, every) for name, every in chapter.harvest if every is not None]
        parts.append(partial(chapter.sample, chapter.random_count, rng))
    parts += [partial(_harvest, name, None) for chapter in CHAPTERS for name, every in chapter.harvest if every is None]
    problems: list[QP] = []
    for part in progress_bar(parts, desc="building suite 'default'", unit="part"):
        problems += part()
    return problems


register_suite("default", build_default_suite)
