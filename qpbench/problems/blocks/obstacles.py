"""Point obstacles and the obstacle inequality rows ``J_o x <= B`` of (4.8)-(4.9)."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from qpbench.exceptions import ModelError
from qpbench.problems.blocks.class_k import ClassK
from qpbench.qp import Constraint


@dataclass(frozen=True)
class PointObstacle:
    """Obstacle point ``O_j`` (m) and its velocity ``dO_j`` (m/s) at the state's time."""

    position: np.ndarray
    velocity: np.ndarray | None = None

    def velocity_or_zero(self) -> np.ndarray:
        """``dO_j``, zero for a static obstacle."""
        return np.zeros_like(self.position) if self.velocity is None else np.asarray(self.velocity)

    def distances(self, points: np.ndarray) -> np.ndarray:
        """Distances ``|A_i O_j|`` (m) of the key points ``points`` (a, m), shape ``(a,)``."""
        offsets = points - self.position
        return np.sqrt((offsets * offsets).sum(axis=1))  # what np.linalg.norm(axis=1) computes

    def separations(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distances ``|A_i O_j|`` (m), shape ``(a,)``, and unit vectors ``u_i = (A_i - O_j) / |A_i O_j|``
        (4.7), shape ``(a, m)``, of the key points ``points`` (a, m)."""
        offsets = points - self.position
        distances = np.sqrt((offsets * offsets).sum(axis=1))
        if not distances.all():
            raise ModelError("a key point coincides with an obstacle point: direction undefined")
        return distances, offsets / distances[:, None]


@dataclass(frozen=True)
class HalfPlaneObstacle:
    """The half-plane behind the line through ``point`` with unit ``normal`` towards the free side.

    Chapter 5's wall ``x = -0.05`` (normal +x) and corridor ``|y| <= 0.15`` (two of them): the
    distance of a key point is ``normal^T (A - point)``, its direction ``normal`` (Remark 5.5).
    """

    point: np.ndarray
    normal: np.ndarray
    velocity: np.ndarray | None = None

    def velocity_or_zero(self) -> np.ndarray:
        """Velocity of the line (m/s), zero for a static wall."""
        return np.zeros_like(self.point) if self.velocity is None else np.asarray(self.velocity)

    def distances(self, points: np.ndarray) -> np.ndarray:
        """Signed distances (m, negative behind the wall) of the key points ``points`` (a, m), shape ``(a,)``."""
        return (points - self.point) @ (self.normal / np.linalg.norm(self.normal))

    def separations(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distances (m, negative behind the wall), shape ``(a,)``, and the unit normal per point."""
        n = self.normal / np.linalg.norm(self.normal)
        return (points - self.point) @ n, np.tile(n, (len(points), 1))


Obstacle = PointObstacle | HalfPlaneObstacle


def compute_distances(key_points: np.ndarray, obstacles: tuple[Obstacle, ...]) -> np.ndarray:
    """Distance of every key point to every obstacle, shape ``(a, b)`` (m)."""
    return np.array([o.distances(key_points) for o in obstacles]).T.reshape(len(key_points), -1)


def measure_distances(robot, theta: np.ndarray, obstacles: tuple[Obstacle, ...]) -> dict[str, float]:
    """Closed-loop measures: ``min_distance`` and ``distance_<key point>`` to the nearest obstacle (m);
    none without obstacles."""
    if not obstacles:
        return {}
    key_points, _ = robot.compute_key_points(theta)
    nearest = compute_distances(key_points, obstacles).min(axis=1)
    return {"min_distance": float(nearest.min()), **dict(zip(distance_keys(robot.key_point_names), nearest.tolist()))}


@functools.lru_cache(maxsize=64)
def distance_keys(names: tuple[str, ...]) -> tuple[str, ...]:
    """``distance_<key point>`` of each key point (a closed loop asks every tick)."""
    return tuple(f"distance_{name}" for name in names)


def compute_obstacle_rows(
    key_points: np.ndarray,
    key_jacobians: np.ndarray,
    obstacles: tuple[Obstacle, ...],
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
        Obstacle points ``O_j`` (or half-planes, chapter 5) with velocities.
    d :
        Safety distance (m).
    g :
        Class-K function.

    Raises
    ------
    ModelError
        If a key point coincides with an obstacle point (the unit vector is undefined).
    """
    a, _, n = key_jacobians.shape
    rows, bounds = np.empty((a, len(obstacles), n)), np.empty((a, len(obstacles)))
    for j, obstacle in enumerate(obstacles):
        distances, u = obstacle.separations(key_points)
        rows[:, j] = -np.einsum("am,amn->an", u, key_jacobians)
        bounds[:, j] = g.signed(distances - d)
        if obstacle.velocity is not None:
            bounds[:, j] -= u @ obstacle.velocity
    return rows.reshape(-1, n), bounds.reshape(-1)


def obstacle_constraint(
    robot,
    theta: np.ndarray,
    obstacles: tuple[Obstacle, ...],
    d: float,
    g: ClassK,
    equation: str,
    rows: int | None = None,
) -> Constraint:
    """The ``obstacle`` block ``J_o x <= B`` of ``robot``'s key points at ``theta`` ((4.11d), (5.11d)).

    With ``rows``, only the ``rows`` (key point, obstacle) pairs nearest to each other are kept,
    in their order (the size-scaling suite's fixed row counts); the book keeps every pair.
    """
    key_points, key_jacobians = robot.compute_key_points(theta)
    J_o, B = compute_obstacle_rows(key_points, key_jacobians, obstacles, d, g)
    if rows is not None and rows < len(B):
        nearest = np.sort(np.argsort(compute_distances(key_points, obstacles).reshape(-1), kind="stable")[:rows])
        J_o, B = J_o[nearest], B[nearest]
    return Constraint("obstacle", J_o, B, equation)
