"""How ``bench rnn`` times a cold solve against DAQP: alternating blocks, each after an untimed solve."""

from __future__ import annotations

import dataclasses

import pytest

from qpbench.bench import networks
from qpbench.bench.networks import BLOCK, _paired_times
from qpbench.qp import QP
from qpbench.result import SolveResult
from qpbench.solvers import get_solver
from qpbench.solvers.base import Solver
from qpbench.tolerances import Profile


class Clock(Solver):
    """A solver whose solves take ``seconds`` on the books: DAQP's answer, its calls logged."""

    def __init__(self, name: str, seconds: float, log: list[str]) -> None:
        self.name, self.version, self.seconds, self.log = name, "0", seconds, log

    def solve(self, qp: QP, profile: Profile) -> SolveResult:
        self.log.append(self.name)
        return dataclasses.replace(get_solver("daqp").solve(qp, profile), solver=self.name, wall_time=self.seconds)


@pytest.fixture
def qp(default_suite) -> QP:
    return next(qp for qp in default_suite if qp.metadata.chapter == 4)


def test_solves_alternate_in_blocks_after_an_untimed_one(qp):
    log: list[str] = []
    mine, theirs, certified = _paired_times(Clock("net", 2e-3, log), Clock("daqp", 1e-3, log), qp, repeats=7)
    assert (mine, theirs, certified) == (2e-3, 1e-3, True)
    block = 1 + BLOCK
    assert log[:block] == ["net"] * block and log[block : 2 * block] == ["daqp"] * block
    rounds = len(log) // (2 * block)
    assert log == (["net"] * block + ["daqp"] * block) * rounds
    assert rounds * BLOCK >= 7  # the repeats asked for, in whole blocks


def test_fast_solves_are_timed_until_the_window_is_full(qp, monkeypatch):
    monkeypatch.setattr(networks, "TIMING_WINDOW", 0.1)
    log: list[str] = []
    _paired_times(Clock("net", 1e-3, log), Clock("daqp", 1e-3, log), qp, repeats=1)
    timed = log.count("net") - log.count("net") // (1 + BLOCK)  # less each block's untimed solve
    assert timed == 50  # 50 pairs of 2 ms fill 0.1 s


def test_a_failing_answer_is_not_certified(qp):
    class Wrong(Clock):
        def solve(self, qp: QP, profile: Profile) -> SolveResult:
            result = super().solve(qp, profile)
            return dataclasses.replace(result, x=result.x + 1.0)

    log: list[str] = []
    assert _paired_times(Wrong("net", 1e-3, log), Clock("daqp", 1e-3, log), qp, repeats=1)[2] is False
