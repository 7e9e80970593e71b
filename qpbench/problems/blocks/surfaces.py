"""Contact surfaces of chapter 6 (planar task): tool frame ``S_t`` and the spring contact of the plant.

The tool frame's rows are the surface tangent and the outward normal at the contact point, so
``S_t x`` gives (tangential, normal) coordinates (book (6.3)-(6.5), ``Sigma_t = diag(0, 1)``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class PlaneSurface:
    """The line through ``point`` with outward unit ``normal`` (Sect. 6.5: y = 0, normal +y)."""

    point: np.ndarray = field(default_factory=lambda: np.zeros(2))
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0]))

    def frame(self, x: np.ndarray) -> np.ndarray:
        """``S_t``: rows tangent and normal (2 x 2 rotation)."""
        n = self.normal / np.linalg.norm(self.normal)
        return np.array([[n[1], -n[0]], [n[0], n[1]]])

    def depth(self, x: np.ndarray) -> float:
        """Penetration depth (m), positive inside the surface."""
        return float(-(x - self.point) @ (self.normal / np.linalg.norm(self.normal)))


@dataclass(frozen=True)
class ArcSurface:
    """A circular surface of ``centre`` and ``radius``, the free side outside (Sect. 6.5.3 (3))."""

    centre: np.ndarray
    radius: float

    def frame(self, x: np.ndarray) -> np.ndarray:
        """``S_t`` at the point of the arc closest to ``x``."""
        offset = x - self.centre
        n = offset / np.linalg.norm(offset)
        return np.array([[n[1], -n[0]], [n[0], n[1]]])

    def depth(self, x: np.ndarray) -> float:
        """Penetration depth (m), positive inside the circle."""
        return float(self.radius - np.linalg.norm(x - self.centre))


def compute_contact_force(surface, x: np.ndarray, x_dot: np.ndarray, k_f: float, damping: float = 0.0) -> np.ndarray:
    """Force on the surface from the end effector (N), zero unless penetrated.

    Spring-damper along the normal: ``F = -(k_f depth + damping depth_rate) n`` while
    ``depth > 0``, with the sign convention of (6.3): the force is along ``-n`` when the effector
    presses into the surface (Sect. 6.5: ``F_d = [0, -10]`` N on y = 0).
    """
    depth = surface.depth(x)
    if depth <= 0.0:
        return np.zeros_like(x)
    normal = surface.frame(x)[1]
    depth_rate = -x_dot @ normal
    magnitude = max(k_f * depth + damping * depth_rate, 0.0)
    return -magnitude * normal
