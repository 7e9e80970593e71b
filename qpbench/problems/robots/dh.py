"""Pinocchio models from standard Denavit-Hartenberg tables (SPEC Sect. 3).

Standard DH: ``T_i = Rz(theta_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``. Joint ``i`` is a
revolute joint about the z axis of frame ``i - 1``; the fixed part
``Rz(offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` places the next joint (or the end effector).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from qpbench.exceptions import ModelError


@dataclass(frozen=True)
class DHTable:
    """Standard DH parameters of a serial arm of revolute joints (lengths in m, angles in rad)."""

    a: tuple[float, ...]
    d: tuple[float, ...]
    alpha: tuple[float, ...]
    offset: tuple[float, ...]

    def __post_init__(self) -> None:
        n = len(self.a)
        for name in ("d", "alpha", "offset"):
            if len(getattr(self, name)) != n:
                raise ModelError(f"DH table: '{name}' has {len(getattr(self, name))} entries, expected {n}")

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.a)

    def with_lengths(self, a: Sequence[float] | np.ndarray, d: Sequence[float] | np.ndarray) -> DHTable:
        """Same table with other link lengths ``a`` and offsets ``d``."""
        return replace(self, a=tuple(float(v) for v in a), d=tuple(float(v) for v in d))


@dataclass(frozen=True)
class KeyPoint:
    """A point fixed on a link: ``fraction`` of the way from joint ``joint`` to the next one.

    ``joint`` counts from 1; the point is ``Rz(offset) Tz(fraction d) Tx(fraction a)`` from
    the joint frame, so ``fraction = 0`` is the joint centre and ``0.5`` the link centre.
    """

    name: str
    joint: int
    fraction: float


def link_placement(dh: DHTable, i: int, fraction: float = 1.0) -> pin.SE3:
    """``Rz(offset_i) Tz(f d_i) Tx(f a_i)`` (and ``Rx(alpha_i)`` when ``f = 1``), ``i`` from 0."""
    placement = pin.SE3(pin.utils.rotate("z", dh.offset[i]), np.zeros(3))
    placement = placement * pin.SE3(np.eye(3), np.array([fraction * dh.a[i], 0.0, fraction * dh.d[i]]))
    if fraction == 1.0:
        placement = placement * pin.SE3(pin.utils.rotate("x", dh.alpha[i]), np.zeros(3))
    return placement


def build_model(dh: DHTable, name: str, key_points: tuple[KeyPoint, ...] = ()) -> pin.Model:
    """Pinocchio model of the DH arm, with an ``ee`` frame and one frame per key point.

    Joints are named ``joint1 ... jointn``; each has unit mass at its origin (the chapters'
    kinematic QPs do not use inertia, chapter 6's torque terms come from ``J^T F``).
    """
    model = pin.Model()
    model.name = name
    parent = 0
    placement = pin.SE3.Identity()
    inertia = pin.Inertia(1.0, np.zeros(3), 1e-3 * np.eye(3))
    for i in range(dh.n):
        joint = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
        parent = joint
        placement = link_placement(dh, i)
    model.addFrame(pin.Frame("ee", parent, placement, pin.FrameType.OP_FRAME))
    for point in key_points:
        if not 1 <= point.joint <= dh.n:
            raise ModelError(f"key point '{point.name}': joint {point.joint} not in 1..{dh.n}")
        frame_placement = link_placement(dh, point.joint - 1, point.fraction)
        model.addFrame(pin.Frame(point.name, point.joint, frame_placement, pin.FrameType.OP_FRAME))
    return model
