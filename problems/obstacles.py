"""Point obstacles and the obstacle inequality rows ``J_o x <= B`` of (4.8)-(4.9)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.exceptions import ModelError

from .class_k import ClassK


@dataclass(frozen=True)
class PointObstacle:
    """Obstacle point ``O_j`` (m) and its velocity ``dO_j`` (m/s) at the state's time."""

    position: np.ndarray
    velocity: np.ndarray | None = None

    def velocity_or_zero(self) -> np.ndarray:
        """``dO_j``, zero for a static obstacle."""
        return np.zeros_like(self.position) if self.velocity is None else np.asarray(self.velocity)


def compute_distances(key_points: np.ndarray, obstacles: tuple[PointObstacle, ...]) -> np.ndarray:
    """``|A_i O_j|`` for every key point and obstacle, shape ``(a, b)`` (m)."""
    if not obstacles:
        return np.zeros((key_points.shape[0], 0))
    O = np.array([o.position for o in obstacles])
    return np.linalg.norm(key_points[:, None, :] - O[None, :, :], axis=2)


def compute_obstacle_rows(
    key_points: np.ndarray,
    key_jacobians: np.ndarray,
    obstacles: tuple[PointObstacle, ...],
    d: float,
    g: ClassK,
) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``J_o`` and bounds ``B`` of (4.9), ordered ``(A_1, O_1), (A_1, O_2), ..., (A_a, O_b)``.

    Row ij: ``-u_ij^T J_Ai x <= sgn(D) g(|D|) - u_ij^T dO_j`` with ``u_ij = (A_i - O_j)/|A_i O_j|``
    and ``D = |A_i O_j| - d``, book (4.7)-(4.8).

    Parameters
    ----------
    key_points : (a, m)
        Key-point positions ``A_i`` (m).
    key_jacobians : (a, m, n)
        Key-point Jacobians ``J_Ai``.
    obstacles :
        Obstacle points ``O_j`` with velocities.
    d :
        Safety distance (m).
    g :
        Class-K function.

    Raises
    ------
    ModelError
        If a key point coincides with an obstacle (the unit vector is undefined).
    """
    rows, bounds = [], []
    for i, (A, J_A) in enumerate(zip(key_points, key_jacobians)):
        for j, obstacle in enumerate(obstacles):
            offset = A - obstacle.position
            distance = float(np.linalg.norm(offset))
            if distance == 0.0:
                raise ModelError(f"key point {i + 1} coincides with obstacle {j + 1}: direction undefined")
            u = offset / distance
            rows.append(-u @ J_A)
            bounds.append(float(g.signed(np.array(distance - d))) - u @ obstacle.velocity_or_zero())
    n = key_jacobians.shape[2]
    return np.array(rows).reshape(-1, n), np.array(bounds)
