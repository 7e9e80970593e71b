"""Misbehaving solvers, one per failure mode, for the fault-injection tests (``tests/test_solver_faults.py``).

Each wraps DAQP and misbehaves in one way; a module of its own so that worker processes can
import the classes.
"""

from __future__ import annotations

import ctypes
import os
import sys
import time

import numpy as np

from qpbench.qp import QP
from qpbench.solvers import QpsolversSolver


class Faulty(QpsolversSolver):
    """DAQP, then :meth:`misbehave` (which may return the result to send)."""

    def __init__(self) -> None:
        super().__init__("daqp")
        self.name = type(self).__name__.lower()

    def solve(self, qp, profile):
        return self.misbehave(qp, super().solve(qp, profile))

    def misbehave(self, qp, result):  # pragma: no cover - overridden
        return result


class Raises(Faulty):
    def misbehave(self, qp, result):
        raise RuntimeError("solver bug")


class RaisesOnThird(Faulty):
    """Raises on the third problem of the fault suite only."""

    def misbehave(self, qp, result):
        if qp.problem_id.endswith("-2"):
            raise RuntimeError("solver bug on the third problem")
        return result


class ReturnsNaN(Faulty):
    def misbehave(self, qp, result):
        result.x = np.full(qp.n, np.nan)
        return result


class WrongShape(Faulty):
    def misbehave(self, qp, result):
        result.x = np.zeros(qp.n + 1)
        return result


class ReturnsNone(Faulty):
    def misbehave(self, qp, result):
        return None


class ReturnsDict(Faulty):
    def misbehave(self, qp, result):
        return {"x": result.x}


class StringStatus(Faulty):
    def misbehave(self, qp, result):
        result.status = "solved"
        return result


class Mutates(Faulty):
    def misbehave(self, qp, result):
        qp.b[:] = 0.0
        return result


class SleepsForever(Faulty):
    def misbehave(self, qp, result):
        time.sleep(3600)


class Spins(Faulty):
    def misbehave(self, qp, result):
        while True:
            pass


class Aborts(Faulty):
    def misbehave(self, qp, result):
        os.abort()


class Segfaults(Faulty):
    def misbehave(self, qp, result):
        ctypes.string_at(0)


class CallsSysExit(Faulty):
    def misbehave(self, qp, result):
        sys.exit(0)


class CallsOsExit(Faulty):
    def misbehave(self, qp, result):
        os._exit(0)


class Chatty(Faulty):
    """Prints a banner through Python and straight to descriptors 1 and 2, as compiled solvers do."""

    def misbehave(self, qp, result):
        print("chatty banner via print")
        os.write(1, b"chatty banner on fd 1\n")
        os.write(2, b"chatty banner on fd 2\n")
        return result


def fault_problems(problems: list[QP], count: int = 3) -> list[QP]:
    """The first ``count`` of ``problems`` renamed ``fault-0``, ``fault-1``, ...: apart from the suite's rows."""
    return [qp.with_metadata(problem_id=f"fault-{i}") for i, qp in enumerate(problems[:count])]


class SlowToStart(Faulty):
    """Well behaved, but its worker takes 4 s to start (unpickling it sleeps): a busy machine's start."""

    def __setstate__(self, state):
        time.sleep(4.0)
        self.__dict__.update(state)


class SlowToPrepare(Faulty):
    """Well behaved, but its set-up takes 4 s once per process (a cold cache of compiled kernels)."""

    prepared = False

    def prepare(self):
        time.sleep(4.0)
        type(self).prepared = True

    def misbehave(self, qp, result):
        if not type(self).prepared:  # a solve before the set-up: a bug of the executor
            raise RuntimeError("solved before prepare()")
        return result
