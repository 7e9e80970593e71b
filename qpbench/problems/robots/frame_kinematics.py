"""World positions and Jacobians of several frames of a Pinocchio model, for a closed loop's tick.

Pinocchio computes the joint Jacobians of the whole chain in one pass (``computeJointJacobians``,
``data.J``: each joint's ``[linear; angular]`` axis in world coordinates at the world origin) and a
frame's Jacobian from them (``getFrameJacobian``): the columns of the joints that support the frame,
the linear rows moved from the origin to the frame, ``v - p x w``. Called from Python, frame after
frame, that second step was half the kinematics of a tick (12 of 25 us for Panda's 14 frames, of
which Pinocchio's arithmetic is a few dozen multiplications): :func:`transport_jacobians` does it for
every frame in one compiled pass, with Pinocchio's operations in Pinocchio's order, so the Jacobians
are ``getFrameJacobian``'s (``LOCAL_WORLD_ALIGNED``) bit for bit (tested on every robot). Positions
are Pinocchio's frame placements, one call a frame.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from qpbench.kernel_cache import njit


def support_columns(model: pin.Model, frames: tuple[int, ...]) -> np.ndarray:
    """``(f, nv)`` booleans: whether velocity ``k`` moves frame ``frames[i]`` (the joints from the
    root to the frame's parent joint, Pinocchio's ``model.supports``)."""
    columns = np.zeros((len(frames), model.nv), dtype=bool)
    for i, frame in enumerate(frames):
        for joint in model.supports[model.frames[frame].parentJoint]:
            if joint > 0:  # 0 is the universe
                start = model.joints[joint].idx_v
                columns[i, start : start + model.joints[joint].nv] = True
    return columns


@njit(cache=True)
def transport_jacobians(J: np.ndarray, positions: np.ndarray, supports: np.ndarray) -> np.ndarray:
    """The ``[linear; angular]`` Jacobians ``(f, 6, nv)`` of points at world ``positions`` ``(f, 3)``
    (m), in world axes, from the joint Jacobians ``J`` ``(6, nv)`` of ``data.J`` and the columns
    ``supports`` ``(f, nv)`` that move each point (:func:`support_columns`): Pinocchio's
    ``getFrameJacobian(..., LOCAL_WORLD_ALIGNED)``, ``v - p x w`` in its order of operations."""
    frames, nv = supports.shape
    out = np.zeros((frames, 6, nv))
    for i in range(frames):
        p0, p1, p2 = positions[i, 0], positions[i, 1], positions[i, 2]
        for k in range(nv):
            if supports[i, k]:
                w0, w1, w2 = J[3, k], J[4, k], J[5, k]
                out[i, 0, k] = J[0, k] - (p1 * w2 - p2 * w1)
                out[i, 1, k] = J[1, k] - (p2 * w0 - p0 * w2)
                out[i, 2, k] = J[2, k] - (p0 * w1 - p1 * w0)
                out[i, 3, k], out[i, 4, k], out[i, 5, k] = w0, w1, w2
    return out


def compute_frame_kinematics(
    model: pin.Model, data: pin.Data, frames: tuple[int, ...], supports: np.ndarray, theta: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World positions ``(f, 3)`` (m) and ``[linear; angular]`` Jacobians ``(f, 6, nv)`` in world axes of
    ``frames`` at ``theta`` (rad), ``supports`` their :func:`support_columns`: one joint-Jacobian pass,
    one placement a frame, the Jacobians in one compiled pass (module docstring).

    The positions are stacked from a list, not written row by row into an array kept for them: a
    row's assignment costs about what its Pinocchio call does.
    """
    pin.computeJointJacobians(model, data, theta)
    positions = np.array([pin.updateFramePlacement(model, data, frame).translation for frame in frames])
    return positions, transport_jacobians(data.J, positions, supports)
