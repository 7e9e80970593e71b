"""Chapter 4's compiled tick: the QP (4.11) and the measures of a closed loop, into preallocated arrays.

:class:`Ch4TickEngine` computes, at each tick, what
:meth:`~qpbench.problems.ch4.chapter.Ch4SingleObstacle.build_qp` and
:meth:`~qpbench.problems.ch4.chapter.Ch4SingleObstacle.measure` compute, with the same
operations in the same order, so the arrays are the plain builder's bit for bit (the loop checks
the first tick; the tests check whole episodes):

- kinematics from Pinocchio, one joint-Jacobian pass and one placement read per frame-carrying
  joint, on a ``pin.Data`` of its own (:class:`~qpbench.problems.robots.frame_kinematics.FrameKinematics`);
- in one compiled pass (:func:`fill_ch4_arrays`): the frames' positions and Jacobian rows (key
  points, then the end effector; Pinocchio's ``updateFramePlacement`` and ``getFrameJacobian``
  bit for bit), the task row (4.11b), the escape-velocity box (4.11c), and for every (key point,
  obstacle) pair the row ``-u^T J_A`` of (4.9) with its distance;
- the bounds ``sgn(D) g(|D|) - u^T dO``: in the same pass where ``g`` is linear and no obstacle
  moves (``K D``, :meth:`ClassK.signed`'s product), else through :meth:`ClassK.signed` itself and
  the moving obstacles' ``u^T dO`` as the plain builder computes it (one matrix-vector product per
  obstacle: BLAS may fuse its multiply-adds).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
import qpsolvers

from qpbench.kernel_cache import njit
from qpbench.problems.blocks.class_k import ClassK
from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.blocks.obstacles import PointObstacle, distance_keys
from qpbench.problems.loop.checks import all_within
from qpbench.problems.loop.tick_engine import TickEngine
from qpbench.problems.robots import Robot
from qpbench.problems.robots.frame_kinematics import FrameKinematics, frame_jacobian_entry, frame_positions
from qpbench.validation import MAX_MAGNITUDE


@njit(cache=True)
def fill_ch4_arrays(theta, x_d, xd_dot, gains, limits, H, J, parents, offsets, supports, axes, obstacles,
                    P, q, A, b, lb, ub, G, h, D, U, x, nearest, tick, linear):  # fmt: skip
    """The arrays of (4.11), the obstacle bounds ``h`` where ``linear`` is given; returns whether they
    need none of the QP's value checks (every entry finite and within
    :data:`~qpbench.validation.MAX_MAGNITUDE`, the box not crossed).

    Parameters
    ----------
    theta : (n,)
        Joint angles (rad).
    x_d, xd_dot : (m,)
        Desired position (m) and velocity (m/s).
    gains : (3,)
        ``k`` (1/s), ``alpha`` (1/s) and the safety distance ``d`` (m).
    limits : (4, n)
        ``theta_min``, ``theta_max`` (rad), ``dtheta_min``, ``dtheta_max`` (rad/s).
    H, J, parents, offsets, supports :
        The frames' kinematics (:class:`~qpbench.problems.robots.frame_kinematics.FrameKinematics`:
        the joints' placements and Jacobians, then each frame's joint, offset and supporting
        columns) of the key points, then the end effector: their positions and their Jacobians'
        task rows follow entry by entry, Pinocchio's bit for bit.
    axes : (m,)
        World axes of the task space.
    obstacles : (b, m)
        Obstacle points ``O_j`` (m).
    P, q, A, b, lb, ub, G :
        Written: ``P = I``, ``q = 0`` (a solver may have written into them), ``A = J``,
        ``b = xd_dot + k (x_d - x)``, the box of
        :func:`~qpbench.problems.blocks.limits.compute_escape_velocity_box` (its lagging-joint rule too),
        ``G`` the rows ``-u_ij^T J_Ai`` in the order ``(A_1, O_1), (A_1, O_2), ..., (A_a, O_b)``.
    h : (a b,)
        Written where ``linear > 0``: ``K D``, the bounds of a linear class-K function of gain
        ``K = linear`` (1/s) and fixed obstacles; else left to the caller (and to its checks).
    D : (a b,), U : (b, a, m)
        Written: ``|A_i O_j| - d`` (m) and the unit vectors ``u_ij``, for the bounds.
    x, nearest :
        Written at row ``tick``: the end-effector position (m) and each key point's distance to the
        nearest obstacle (m).
    """
    k, alpha, d = gains[0], gains[1], gains[2]
    n, a, m, count = theta.shape[0], parents.shape[0] - 1, axes.shape[0], obstacles.shape[0]
    positions = frame_positions(H, parents, offsets)
    plain = True
    for i in range(n):
        q[i] = 0.0
        for j in range(n):
            P[i, j] = 1.0 if i == j else 0.0
    for i in range(m):
        x[tick, i] = positions[a, axes[i]]
        for j in range(n):
            A[i, j] = frame_jacobian_entry(J, positions, supports, a, axes[i], j)
            plain &= abs(A[i, j]) <= MAX_MAGNITUDE  # False for a NaN
        b[i] = xd_dot[i] + k * (x_d[i] - x[tick, i])
        plain &= abs(b[i]) <= MAX_MAGNITUDE
    for j in range(n):
        lb[j] = min(max(alpha * (limits[0, j] - theta[j]), limits[2, j]), limits[3, j])
        ub[j] = max(min(alpha * (limits[1, j] - theta[j]), limits[3, j]), limits[2, j])
        plain &= ub[j] - lb[j] >= 0.0  # False for a NaN and for lb = +inf, ub = -inf
    u, point, J_A = np.empty(m), np.empty(m), np.empty((m, n))  # J_A: the key point's task rows
    for p in range(a):
        for i in range(m):
            point[i] = positions[p, axes[i]]
            for j in range(n):
                J_A[i, j] = frame_jacobian_entry(J, positions, supports, p, axes[i], j)
        closest = np.inf
        for o in range(count):
            row = p * count + o
            squares = 0.0
            for i in range(m):
                u[i] = point[i] - obstacles[o, i]
                squares += u[i] * u[i]
            distance = np.sqrt(squares)
            closest = min(closest, distance)
            D[row] = distance - d
            if linear > 0.0:
                h[row] = linear * D[row]
                plain &= abs(h[row]) <= MAX_MAGNITUDE
            for i in range(m):
                u[i] = u[i] / distance
                U[o, p, i] = u[i]
            for j in range(n):
                rate = 0.0
                for i in range(m):
                    rate += u[i] * J_A[i, j]
                G[row, j] = -rate
                plain &= abs(rate) <= MAX_MAGNITUDE
        nearest[tick, p] = closest
    return plain


def sample_path(
    path: Callable[[float], tuple[np.ndarray, np.ndarray]], dt: float, x_d: np.ndarray, xd_dot: np.ndarray
) -> list[float]:
    """The times (s) of a closed loop's ticks of ``dt`` s, one per row of ``x_d`` and ``xd_dot``
    ``(ticks, m)``, into whose rows ``path`` is written at each (m, m/s). From a tick where ``path``
    raises on, the times are NaN (the loop then asks it there, and it raises in its tick).

    Called tick after tick, in one loop: inside a loop that also runs Pinocchio and a solver, the
    same call costs two to three times as much (5-8 us less a tick of chapter 4's loop with DAQP, on
    the planar arm and UR5).
    """
    ticks = x_d.shape[0]
    times = (np.arange(ticks) * dt).tolist()
    for tick, t in enumerate(times):
        try:
            x_d[tick], xd_dot[tick] = path(t)
        except Exception:  # noqa: BLE001 - the tick that asks for it reports it
            times[tick:] = [np.nan] * (ticks - tick)
            break
    return times


def ch4_measures(x_d: np.ndarray, x: np.ndarray, nearest: np.ndarray, names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """``tracking_error``, ``min_distance`` and ``distance_<key point>`` (m) of the ticks of ``x_d`` and
    ``x`` ``(ticks, m)`` (desired and actual end-effector positions) and ``nearest`` ``(ticks, a)`` (each
    key point's distance to the nearest obstacle), as
    :meth:`~qpbench.problems.ch4.chapter.Ch4SingleObstacle.measure` names them."""
    return {
        "tracking_error": np.linalg.norm(x_d - x, axis=1),
        "min_distance": nearest.min(axis=1),
        **dict(zip(distance_keys(names), nearest.T.copy())),
    }


class Ch4Fields(Protocol):
    """What the engine reads of a chapter-4 scenario (:class:`~qpbench.problems.ch4.chapter.Ch4SingleObstacle`)."""

    robot: Robot
    obstacles: tuple
    limits: JointLimits
    k: float
    alpha: float
    d: float
    g: ClassK
    rows: int | None
    dt: float

    @property
    def path(self) -> Callable[[float], tuple[np.ndarray, np.ndarray]]:
        """``x_d`` (m) and its velocity (m/s) at ``t`` (s); read only (a path object or a function)."""
        ...


class Ch4TickEngine(TickEngine):
    """The compiled tick of a :class:`~qpbench.problems.ch4.chapter.Ch4SingleObstacle` scenario.

    Parameters
    ----------
    scenario :
        The scenario; only one whose QP and measures are chapter 4's own, with point obstacles and
        every (key point, obstacle) pair: see :meth:`for_scenario`.
    ticks :
        Ticks of the episode (rows of the measures).
    """

    def __init__(self, scenario: Ch4Fields, ticks: int) -> None:
        robot = scenario.robot
        self.scenario, self.robot = scenario, robot
        self.kinematics = FrameKinematics(robot.model, robot.frame_ids)
        self.axes = np.array(robot.task_axes)
        limits = scenario.limits
        self.gains = np.array([scenario.k, scenario.alpha, scenario.d], dtype=float)
        self.limits = np.array([limits.theta_min, limits.theta_max, limits.dtheta_min, limits.dtheta_max], dtype=float)
        self.obstacles = np.array([o.position for o in scenario.obstacles], dtype=float)
        self.moving = tuple(
            (j, np.asarray(o.velocity)) for j, o in enumerate(scenario.obstacles) if o.velocity is not None
        )
        n, m, a = robot.n, robot.m, len(robot.key_points)
        rows = a * len(scenario.obstacles)
        self._h = np.empty(rows)
        self.problem = qpsolvers.Problem(
            np.eye(n),
            np.zeros(n),
            np.empty((rows, n)),
            self._h,
            np.empty((m, n)),
            np.empty(m),
            np.empty(n),
            np.empty(n),
        )
        self._D, self._U = np.empty(rows), np.empty((len(scenario.obstacles), a, m))
        self._linear = 0.0 if self.moving else scenario.g.linear_gain  # the kernel writes h = K D then
        self._x, self._nearest = np.empty((ticks, m)), np.empty((ticks, a))
        self._x_d, self._xd_dot = np.empty((ticks, m)), np.empty((ticks, m))
        # The kernel's arguments that are the same objects every tick (the problem's arrays are read
        # each tick: a solver's array path may put others in their place).
        self._fixed = (self.gains, self.limits)
        kinematics = self.kinematics
        self._frames = (kinematics.parents, kinematics.offsets, kinematics.supports, self.axes, self.obstacles)
        self._written = (self._h, self._D, self._U, self._x, self._nearest)
        self._times: list[float] = []  # the path sampled at each tick (sample_path), at the first fill
        self._plain = False
        self._filled = 0

    @classmethod
    def for_scenario(cls, scenario: Ch4Fields, ticks: int) -> Ch4TickEngine | None:
        """The engine of ``scenario`` (whose QP, measures and plant are chapter 4's own: see
        :meth:`~qpbench.problems.ch4.chapter.Ch4SingleObstacle.tick_engine`), or None where it would
        not reproduce the plain loop: half-plane obstacles, none, or only the nearest pairs kept
        (the scaling suite)."""
        points = bool(scenario.obstacles) and all(type(o) is PointObstacle for o in scenario.obstacles)
        return cls(scenario, ticks) if points and scenario.rows is None else None

    def fill(self, tick: int, theta: np.ndarray, t: float) -> None:
        """Write (4.11) at ``theta`` (rad) and ``t`` (s) into :attr:`problem`, the measures into row ``tick``."""
        p = self.problem
        H, J = self.kinematics.compute_joints(theta)
        if not self._times:
            self._times = sample_path(self.scenario.path, self.scenario.dt, self._x_d, self._xd_dot)
        if t != self._times[tick]:  # not the time the path was sampled at (or it raised there: here too)
            self._x_d[tick], self._xd_dot[tick] = self.scenario.path(t)
            self._times[tick] = t
        x_d, xd_dot = self._x_d[tick], self._xd_dot[tick]
        self._plain = fill_ch4_arrays(
            theta, x_d, xd_dot, *self._fixed, H, J, *self._frames, p.P, p.q, p.A, p.b, p.lb, p.ub, p.G,
            *self._written, tick, self._linear,
        )  # fmt: skip
        if not self._linear:
            self._h[:] = self.scenario.g.signed(self._D)
            for j, velocity in self.moving:  # (a, b) rows, as compute_obstacle_rows writes them
                self._h.reshape(self._U.shape[1], -1)[:, j] -= self._U[j] @ velocity
        self._filled = tick + 1

    def is_plain(self) -> bool:
        """:meth:`TickEngine.is_plain` from the kernel's answer and, where the kernel did not write
        ``h``, its largest magnitude (``P = I`` and ``q = 0`` are)."""
        return self._plain and (self._linear > 0.0 or all_within(self._h, MAX_MAGNITUDE))

    def measures(self) -> dict[str, np.ndarray]:
        """``tracking_error``, ``min_distance`` and ``distance_<key point>`` (m), as the scenario's
        :meth:`~qpbench.problems.ch4.chapter.Ch4SingleObstacle.measure` names them."""
        ticks = self._filled
        return ch4_measures(self._x_d[:ticks], self._x[:ticks], self._nearest[:ticks], self.robot.key_point_names)
