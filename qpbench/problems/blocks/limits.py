"""Joint limits and the escape-velocity box used by every chapter (SPEC Sect. 2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpbench.exceptions import ModelError


@dataclass(frozen=True)
class JointLimits:
    """Joint angle (rad) and velocity (rad/s) limits; angle limits may be infinite."""

    theta_min: np.ndarray
    theta_max: np.ndarray
    dtheta_min: np.ndarray
    dtheta_max: np.ndarray

    @classmethod
    def symmetric(cls, n: int, theta: float, dtheta: float) -> JointLimits:
        """``|theta_i| <= theta``, ``|dtheta_i| <= dtheta`` for ``n`` joints."""
        return cls(np.full(n, -theta), np.full(n, theta), np.full(n, -dtheta), np.full(n, dtheta))


def compute_escape_velocity_box(theta: np.ndarray, limits: JointLimits, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """Escape-velocity box, book (2.10c)/(4.11c).

    ``lb = max(alpha (theta_min - theta), dtheta_min)``,
    ``ub = min(alpha (theta_max - theta), dtheta_max)`` (rad/s).

    A joint more than ``dtheta_max / alpha`` beyond a limit (a lagging network can put it
    there) makes the book's box empty; the bound that points back inside is then held at the
    speed limit, so the box is the single point "return at full speed" (``lb = ub``).

    Raises
    ------
    ModelError
        If ``alpha <= 0``.
    """
    if not alpha > 0:
        raise ModelError(f"alpha must be > 0 (1/s), got {alpha}")
    with np.errstate(invalid="ignore"):
        lb = np.minimum(np.maximum(alpha * (limits.theta_min - theta), limits.dtheta_min), limits.dtheta_max)
        ub = np.maximum(np.minimum(alpha * (limits.theta_max - theta), limits.dtheta_max), limits.dtheta_min)
    return lb, ub


def escape_velocity_block(theta: np.ndarray, limits: JointLimits, alpha: float, equation: str) -> dict:
    """The escape-velocity box as keyword arguments of :meth:`qpbench.qp.QP.from_blocks`.

    ``lb``, ``ub`` from :func:`compute_escape_velocity_box`, named ``escape_velocity`` and tagged
    with the book ``equation`` it comes from.
    """
    lb, ub = compute_escape_velocity_box(theta, limits, alpha)
    return {"lb": lb, "ub": ub, "box_name": "escape_velocity", "box_equation": equation}
