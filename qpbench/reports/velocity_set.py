"""The feasible velocity set of a QP whose equalities leave two degrees of freedom, drawn in their plane.

Chapter 4's planar arm has ``n = 4`` joints and a 2-D task: the joint velocities that meet the
task rows ``A theta_dot = b`` are ``theta_dot = x_p + N w``, ``x_p`` the least-norm one and ``N``
an orthonormal basis of the null space of ``A``, and every other constraint is a half-plane in
``w``. The figure shades where all of them hold, draws each block's boundary lines (the box's
bounds, the obstacle rows), marks the optimum and, if given, a network's path to it, all in
``w`` (rad/s). With the objective ``||theta_dot||^2 = ||x_p||^2 + ||w||^2`` (chapter 4's), the optimum
is the feasible point nearest to ``w = 0``. The teaching notebook of chapter 4 redraws it from sliders.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import null_space

from qpbench.exceptions import ProblemError
from qpbench.qp import QP

from .figures import new_figure, to_png, with_fonts

#: Half-width of the drawn plane around the optimum (rad/s), and the grid's points per side.
SPAN, GRID = 1.5, 301


def task_plane(qp: QP) -> tuple[np.ndarray, np.ndarray]:
    """``(x_p, N)``: the least-norm solution of the equality rows and an orthonormal basis ``(n, 2)``
    of their null space.

    Raises
    ------
    ProblemError
        If the equality rows do not leave exactly two degrees of freedom.
    """
    if qp.A is None or qp.b is None:
        raise ProblemError("A", "the velocity-set figure needs equality rows leaving two degrees of freedom")
    N = null_space(qp.A)
    if N.shape[1] != 2:
        raise ProblemError("A", f"the equality rows leave {N.shape[1]} degrees of freedom, the figure needs 2")
    return np.linalg.lstsq(qp.A, qp.b, rcond=None)[0], N


def half_planes(qp: QP, x_p: np.ndarray, N: np.ndarray) -> list[tuple[str, np.ndarray, float]]:
    """Every constraint but the equalities as ``(block, a, beta)`` with ``a^T w <= beta``."""
    planes = []
    if qp.G is not None and qp.h is not None:
        for block in qp.ineq_blocks:
            for row in range(block.start, block.stop):
                planes.append((block.name, qp.G[row] @ N, float(qp.h[row] - qp.G[row] @ x_p)))
    if qp.lb is not None and qp.ub is not None:
        for j in range(qp.n):
            planes.append((qp.box_name, N[j], float(qp.ub[j] - x_p[j])))
            planes.append((qp.box_name, -N[j], float(x_p[j] - qp.lb[j])))
    return planes


@with_fonts
def plot_velocity_set(qp: QP, x_star: np.ndarray | None = None, path: np.ndarray | None = None) -> bytes:
    """The feasible set of ``qp`` in the task plane (module docstring), its optimum ``x_star`` and a
    network's states ``path`` ``(k, n)`` (joint velocities, rad/s), as PNG."""
    x_p, N = task_plane(qp)
    planes = half_planes(qp, x_p, N)
    centre = N.T @ (x_star - x_p) if x_star is not None else np.zeros(2)
    axis = np.linspace(-SPAN, SPAN, GRID)
    w1, w2 = np.meshgrid(centre[0] + axis, centre[1] + axis)
    inside = np.ones_like(w1, dtype=bool)
    for _, a, beta in planes:
        inside &= a[0] * w1 + a[1] * w2 <= beta
    figure = new_figure(5.0, 4.6)
    ax = figure.add_subplot()
    ax.contourf(w1, w2, inside.astype(float), levels=[0.5, 1.5], colors=["#cfe8cf"])
    colours = {qp.box_name: "#888888", **{block.name: "#c0392b" for block in qp.ineq_blocks}}
    labelled: set[str] = set()
    for name, a, beta in planes:
        if np.allclose(a, 0.0):
            continue  # a bound the task plane never reaches
        level = a[0] * w1 + a[1] * w2 - beta
        ax.contour(w1, w2, level, levels=[0.0], colors=[colours[name]], linewidths=1.0)
        if name not in labelled:
            kind = "box" if name == qp.box_name else "block"
            ax.plot([], [], color=colours[name], label=f"{kind} {name}")
            labelled.add(name)
    if path is not None and len(path):
        projected = (np.asarray(path) - x_p) @ N
        ax.plot(projected[:, 0], projected[:, 1], ".-", color="#1f77b4", markersize=3, label="network's state")
    if x_star is not None:
        ax.plot(*centre, "k*", markersize=12, label="optimum")
    ax.plot(0.0, 0.0, "o", mfc="none", color="k", label="w = 0: the least-norm task velocity")
    ax.set_xlim(centre[0] - SPAN, centre[0] + SPAN)
    ax.set_ylim(centre[1] - SPAN, centre[1] + SPAN)
    ax.set_xlabel("w_1 (rad/s)")
    ax.set_ylabel("w_2 (rad/s)")
    ax.set_title(f"{qp.problem_id}: theta_dot = x_p + N w (task rows met); shaded: feasible")
    ax.legend(loc="best")
    return to_png(figure)
