"""Chapter 4's tick for a batch of episodes: the QPs (4.11) of B closed loops into arrays with a leading episode axis.

A :class:`Ch4BatchTick` is B :class:`~qpbench.problems.ch4.tick.Ch4TickEngine` ticks at once,
for the batched loops of a sweep (:mod:`~qpbench.problems.loop.batch`). Per episode, the
kinematics come from Pinocchio on the episode's own model and data
(:class:`~qpbench.problems.robots.frame_kinematics.FrameKinematics`); then one compiled pass writes every
episode's arrays (:func:`~qpbench.problems.ch4.tick.fill_ch4_arrays` on each), a path shared by
several episodes is evaluated once, and the bounds go through :meth:`ClassK.signed` once per
class-K function. The operations on each episode's numbers are its engine's, so each episode's
arrays are the ones its own loop writes, bit for bit (the tests compare whole episodes).
"""

from __future__ import annotations

import pickle
from collections.abc import Sequence
from typing import Any

import numpy as np
import qpsolvers

from qpbench.kernel_cache import njit
from qpbench.problems.ch4.tick import Ch4TickEngine, ch4_measures, fill_ch4_arrays
from qpbench.problems.loop.scenario import Scenario
from qpbench.problems.loop.tick_engine import arrays_match
from qpbench.qp import QP
from qpbench.validation import MAX_MAGNITUDE


@njit(cache=True)
def fill_ch4_batch(theta, x_d, xd_dot, gains, limits, H, J, parents, offsets, supports, axes, obstacles,
                   P, q, A, b, lb, ub, G, h, D, U, x, nearest, tick, active, plain):  # fmt: skip  # pragma: no cover
    """:func:`~qpbench.problems.ch4.tick.fill_ch4_arrays` of each ``active`` episode (every argument but
    ``parents``, ``supports``, ``axes`` and ``tick`` with a leading episode axis), its answer into
    ``plain``; the bounds ``h`` are left to the caller (its class-K functions, once per group)."""
    for e in range(theta.shape[0]):
        if active[e]:
            plain[e] = fill_ch4_arrays(theta[e], x_d[e], xd_dot[e], gains[e], limits[e], H[e], J[e], parents,
                                       offsets[e], supports, axes, obstacles[e], P[e], q[e], A[e], b[e], lb[e],
                                       ub[e], G[e], h[e], D[e], U[e], x[e], nearest[e], tick, 0.0)  # fmt: skip


class Ch4BatchTick:
    """The ticks of B chapter-4 episodes, from their engines (:meth:`for_scenarios`).

    Attributes
    ----------
    problem :
        ``(P, q, A, b, G, h, lb, ub)``, each with a leading axis of one row per episode, as
        :meth:`fill` writes them.
    plain : (B,)
        Whether each episode's arrays, as :meth:`fill` last wrote them, need none of the QP's value
        checks (:meth:`~qpbench.problems.loop.tick_engine.TickEngine.is_plain`).
    """

    def __init__(self, engines: Sequence[Ch4TickEngine], ticks: int) -> None:
        first = engines[0]
        B, n, m, kinematics = len(engines), first.robot.n, first.robot.m, first.kinematics
        a, count = len(first.robot.key_points), first.obstacles.shape[0]
        rows = a * count  # every (key point, obstacle) pair
        self.engines, self.axes = list(engines), first.axes
        self.gains = np.stack([e.gains for e in engines])
        self.limits = np.stack([e.limits for e in engines])
        self.obstacles = np.stack([e.obstacles for e in engines])
        self.problem: tuple[np.ndarray, ...] = (np.tile(np.eye(n), (B, 1, 1)), np.zeros((B, n)), np.empty((B, m, n)),
                        np.empty((B, m)), np.empty((B, rows, n)), np.empty((B, rows)), np.empty((B, n)),
                        np.empty((B, n)))  # fmt: skip
        self.plain = np.zeros(B, dtype=bool)
        self._H, self._J = np.empty((B, len(kinematics.joints), 4, 4)), np.empty((B, 6, n))
        self._offsets = np.stack([e.kinematics.offsets for e in engines])
        self._parents, self._supports = kinematics.parents, kinematics.supports  # the same in every episode
        self._D, self._U = np.zeros((B, rows)), np.zeros((B, count, a, m))
        self._target, self._x_d, self._xd_dot = np.empty((B, ticks, m)), np.empty((B, m)), np.empty((B, m))
        self._x, self._nearest = np.empty((B, ticks, m)), np.empty((B, ticks, a))
        self._paths = _groups([e.scenario.path for e in engines], [pickle.dumps(e.scenario.path) for e in engines])
        self._class_k = _groups([e.scenario.g for e in engines], [e.scenario.g for e in engines])
        self._filled = 0

    @classmethod
    def for_scenarios(cls, scenarios: Sequence[Scenario], ticks: int) -> Ch4BatchTick | None:
        """The batch of ``scenarios``' ticks, or None where one has no
        :class:`~qpbench.problems.ch4.tick.Ch4TickEngine` or their QPs differ in shape (joints, task
        axes, the frames' joints and supports, key points, obstacles)."""
        engines = [s.tick_engine(ticks) for s in scenarios]
        ch4 = [e for e in engines if isinstance(e, Ch4TickEngine)]
        if not engines or len(ch4) < len(engines):
            return None
        shapes = {
            (e.robot.n, tuple(e.axes), e.kinematics.joints, e.kinematics.parents.tobytes(),
             e.kinematics.supports.tobytes(), len(e.robot.key_points), e.obstacles.shape)
            for e in ch4
        }  # fmt: skip
        return cls(ch4, ticks) if len(shapes) == 1 else None

    def fill(self, tick: int, theta: np.ndarray, t: float, active: np.ndarray) -> None:
        """Write each ``active`` episode's (4.11) at its joint angles ``theta[e]`` (rad) and time ``t`` (s)
        into :attr:`problem`, its measures into row ``tick``, and :attr:`plain`."""
        for e in np.flatnonzero(active):
            self._H[e], self._J[e] = self.engines[e].kinematics.compute_joints(theta[e])
        for path, episodes in self._paths:
            self._x_d[episodes], self._xd_dot[episodes] = path(t)
        self._target[:, tick] = self._x_d
        P, q, A, b, G, h, lb, ub = self.problem
        fill_ch4_batch(theta, self._x_d, self._xd_dot, self.gains, self.limits, self._H, self._J, self._parents,
                       self._offsets, self._supports, self.axes, self.obstacles, P, q, A, b, lb, ub, G, h, self._D,
                       self._U, self._x, self._nearest, tick, active, self.plain)  # fmt: skip
        for g, episodes in self._class_k:
            h[episodes] = g.signed(self._D[episodes])
        for e in np.flatnonzero(active):
            for j, velocity in self.engines[e].moving:  # (a, b) rows, as the engine subtracts them
                h[e].reshape(self._U.shape[2], -1)[:, j] -= self._U[e, j] @ velocity
        self.plain &= np.abs(h).max(axis=1) <= MAX_MAGNITUDE
        self._filled = tick + 1

    def matches(self, e: int, qp: QP) -> bool:
        """Whether episode ``e``'s arrays, as last written, are ``qp``'s, bit for bit (the first tick's check)."""
        P, q, A, b, G, h, lb, ub = (array[e] for array in self.problem)
        return arrays_match(qpsolvers.Problem(P, q, G, h, A, b, lb, ub), qp)

    def measures(self, e: int) -> dict[str, np.ndarray]:
        """Episode ``e``'s measures over the ticks filled, as its engine's
        :meth:`~qpbench.problems.ch4.tick.Ch4TickEngine.measures` gives them."""
        ticks = self._filled
        names = self.engines[e].robot.key_point_names
        return ch4_measures(self._target[e, :ticks], self._x[e, :ticks], self._nearest[e, :ticks], names)


def _groups(values: list, keys: list) -> list[tuple[Any, np.ndarray | slice]]:
    """``(value, episodes)`` for each distinct key, ``value`` the first episode's: every episode (a
    slice, no copy) where all keys are equal."""
    if all(key == keys[0] for key in keys):
        return [(values[0], slice(None))]
    found: dict = {}
    for e, key in enumerate(keys):
        found.setdefault(key, []).append(e)
    return [(values[episodes[0]], np.array(episodes)) for episodes in found.values()]
