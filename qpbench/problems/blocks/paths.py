"""Desired end-effector paths ``x_d(t)`` with their velocities ``xd_dot(t)``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class CirclePath:
    """``x_d(t) = c + E [r cos(w t), r sin(w t)]``, a circle in the plane spanned by ``E``'s columns.

    Attributes
    ----------
    centre : (m,)
        Circle centre (m).
    radius :
        Radius ``r`` (m).
    omega :
        Angular speed ``w`` (rad/s).
    basis : (m, 2)
        Orthonormal columns spanning the circle's plane (identity for a planar task).
    """

    centre: np.ndarray
    radius: float
    omega: float
    basis: np.ndarray
    _rows: tuple[tuple[float, float, float], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # Each task axis's (c_i, E_i0, E_i1) as Python floats: a closed loop asks once a tick, and
        # NumPy's matrix products on these few numbers cost 4.2 us a call against 2.3 us (issue 26).
        rows = zip(np.asarray(self.centre, dtype=float).tolist(), *np.asarray(self.basis, dtype=float).T.tolist())
        object.__setattr__(self, "_rows", tuple(rows))

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(x_d(t), xd_dot(t))`` in m and m/s."""
        w, r = self.omega, self.radius
        c, s = math.cos(w * t), math.sin(w * t)
        a, b, da, db = r * c, r * s, -r * w * s, r * w * c
        x_d = np.array([o + (e0 * a + e1 * b) for o, e0, e1 in self._rows])
        xd_dot = np.array([e0 * da + e1 * db for _, e0, e1 in self._rows])
        return x_d, xd_dot


@dataclass(frozen=True)
class PolygonPath:
    """Closed polygon through ``corners`` run at constant speed, once per ``period``.

    Attributes
    ----------
    corners : (k, m)
        Vertices in the order visited (m); the last edge returns to the first.
    period :
        Time of one lap (s).
    """

    corners: np.ndarray

    period: float

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(x_d(t), xd_dot(t))`` in m and m/s."""
        edges = np.roll(self.corners, -1, axis=0) - self.corners
        lengths = np.linalg.norm(edges, axis=1)
        speed = lengths.sum() / self.period
        s = (t % self.period) * speed
        i = min(int(np.searchsorted(np.cumsum(lengths), s, side="right")), len(lengths) - 1)
        along = s - (np.cumsum(lengths)[i] - lengths[i])
        direction = edges[i] / lengths[i]
        return self.corners[i] + along * direction, speed * direction


def tilted_basis(angle: float) -> np.ndarray:
    """Plane basis of a circle rotated by ``angle`` (rad) about the x axis (3-D task)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0], [0.0, c], [0.0, s]])


def compute_task_velocity(x: np.ndarray, x_d: np.ndarray, xd_dot: np.ndarray, k: float) -> np.ndarray:
    """Reference task velocity ``xd_dot + k (x_d - x)`` (m/s): zeroing dynamics ``e' = -k e``, (2.6)/(4.11b)."""
    return xd_dot + k * (x_d - x)
