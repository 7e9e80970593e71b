"""World positions and Jacobians of several frames of a Pinocchio model, for a closed loop's tick.

Pinocchio computes the joint placements and Jacobians of the whole chain in one pass
(``computeJointJacobians``: ``data.oMi``, and ``data.J``, each joint's ``[linear; angular]`` axis in
world coordinates at the world origin); a frame's placement and Jacobian follow from them
(``updateFramePlacement``: the parent joint's placement times the frame's fixed one;
``getFrameJacobian``: the columns of the joints that support the frame, the linear rows moved from
the origin to the frame, ``v - p x w``). Called from Python, frame after frame, those two steps
were nine tenths of a tick's kinematics (22 of 25 us for Panda's 14 frames) for a few hundred
flops. Here compiled code reads each parent joint's placement, through views of Pinocchio's own
(:meth:`FrameKinematics.compute_joints`), and does the rest, with Pinocchio's operations in
Pinocchio's order (:func:`frame_position`, :func:`frame_jacobian_entry`), so positions and
Jacobians are Pinocchio's (``LOCAL_WORLD_ALIGNED``) bit for bit (tested on every robot, a tree with
a free flyer included).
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


class FrameKinematics:
    """The kinematics of ``frames`` of ``model``, on a ``pin.Data`` of its own.

    Attributes
    ----------
    joints : tuple of int
        The joints that carry the frames, whose placements :meth:`compute_joints` reads.
    parents : (f,)
        Each frame's joint, as a row of :meth:`compute_joints`' placements.
    offsets : (f, 3)
        Each frame's position in its joint's frame (m).
    supports : (f, nv)
        :func:`support_columns` of the frames.
    """

    def __init__(self, model: pin.Model, frames: tuple[int, ...]) -> None:
        self.model, self.data, self.frames = model, model.createData(), tuple(frames)
        carriers = [model.frames[frame].parentJoint for frame in self.frames]
        self.joints = tuple(sorted(set(carriers)))
        self.parents = np.array([self.joints.index(joint) for joint in carriers], dtype=np.int64)
        self.offsets = np.array([model.frames[frame].placement.translation for frame in self.frames]).reshape(-1, 3)
        self.supports = support_columns(model, self.frames)
        self._H = np.zeros((len(self.joints), 4, 4))
        self._H[:, 3, 3] = 1.0  # the row [0 0 0 1] of every placement; compute_joints writes the others
        # data.oMi.tolist() returns references to the placements Pinocchio writes into (indexing
        # data.oMi copies each); their rotations and translations are views of them, and data.J a
        # view of Pinocchio's array: taken once, they read each pass's (tested). The views do not
        # keep self.data alive: this object does.
        placements = self.data.oMi.tolist()
        self._rotations = tuple(placements[joint].rotation for joint in self.joints)
        self._translations = tuple(placements[joint].translation for joint in self.joints)
        self._J = self.data.J

    def compute_joints(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The homogeneous world placements ``(j, 4, 4)`` of :attr:`joints` and the joint Jacobians
        ``data.J`` ``(6, nv)`` at ``theta`` (rad): one Pinocchio pass, the placements copied in one
        compiled call (a joint's ``.homogeneous`` read from Python cost 0.8 us). Both arrays are this
        object's, written again at the next call (``data.J`` is Pinocchio's)."""
        pin.computeJointJacobians(self.model, self.data, theta)
        gather_placements(self._rotations, self._translations, self._H)
        return self._H, self._J

    def compute(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World positions ``(f, 3)`` (m) and ``[linear; angular]`` Jacobians ``(f, 6, nv)`` in world
        axes of the frames at ``theta`` (rad)."""
        H, J = self.compute_joints(theta)
        positions = frame_positions(H, self.parents, self.offsets)
        return positions, transport_jacobians(J, positions, self.supports)


@njit(cache=True)
def gather_placements(rotations: tuple[np.ndarray, ...], translations: tuple[np.ndarray, ...], H: np.ndarray) -> None:
    """Write the rotations ``(3, 3)`` and translations ``(3,)`` (m) of the joints' placements into
    the first three rows of ``H`` ``(j, 4, 4)``, joint by joint."""
    for row in range(len(rotations)):
        R, t = rotations[row], translations[row]
        for i in range(3):
            for k in range(3):
                H[row, i, k] = R[i, k]
            H[row, i, 3] = t[i]


@njit(inline="always")
def frame_position(H: np.ndarray, parent: int, offset: np.ndarray, axis: int) -> float:
    """Coordinate ``axis`` of the world position (m) of the point at ``offset`` (m) in joint
    ``parent``'s frame, of placements ``H`` ``(j, 4, 4)``: ``t + R offset``, in Pinocchio's order."""
    M = H[parent]  # [R t; 0 1]
    return M[axis, 3] + (M[axis, 0] * offset[0] + M[axis, 1] * offset[1] + M[axis, 2] * offset[2])


@njit(inline="always")
def frame_jacobian_entry(J: np.ndarray, positions: np.ndarray, supports: np.ndarray, i: int, row: int, k: int) -> float:
    """Entry ``(row, k)`` of the ``[linear; angular]`` Jacobian of frame ``i``, at world ``positions[i]``
    (m), from the joint Jacobians ``J`` ``(6, nv)``: 0 where column ``k`` does not move the frame
    (``supports[i, k]``, :func:`support_columns`), else ``v - p x w`` in the linear rows and ``w`` in
    the angular ones, with Pinocchio's operations in Pinocchio's order."""
    if not supports[i, k]:
        return 0.0
    p = positions[i]
    if row == 0:
        return J[0, k] - (p[1] * J[5, k] - p[2] * J[4, k])
    if row == 1:
        return J[1, k] - (p[2] * J[3, k] - p[0] * J[5, k])
    if row == 2:
        return J[2, k] - (p[0] * J[4, k] - p[1] * J[3, k])
    return J[row, k]


@njit(cache=True)
def frame_positions(H: np.ndarray, parents: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """World positions ``(f, 3)`` (m) of the frames at ``offsets`` ``(f, 3)`` in joints ``parents``
    ``(f,)`` of placements ``H`` (:func:`frame_position`)."""
    positions = np.empty((parents.shape[0], 3))
    for i in range(parents.shape[0]):
        for axis in range(3):
            positions[i, axis] = frame_position(H, parents[i], offsets[i], axis)
    return positions


@njit(cache=True)
def transport_jacobians(J: np.ndarray, positions: np.ndarray, supports: np.ndarray) -> np.ndarray:
    """The ``[linear; angular]`` Jacobians ``(f, 6, nv)`` of points at world ``positions`` ``(f, 3)``
    (m), in world axes, from the joint Jacobians ``J`` ``(6, nv)`` of ``data.J`` and the columns
    ``supports`` ``(f, nv)`` that move each point (:func:`support_columns`): Pinocchio's
    ``getFrameJacobian(..., LOCAL_WORLD_ALIGNED)``, entry by entry (:func:`frame_jacobian_entry`)."""
    frames, nv = supports.shape
    jacobians = np.empty((frames, 6, nv))
    for i in range(frames):
        for row in range(6):
            for k in range(nv):
                jacobians[i, row, k] = frame_jacobian_entry(J, positions, supports, i, row, k)
    return jacobians
