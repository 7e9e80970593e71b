"""Robot kinematics from Pinocchio: task-space positions, Jacobians, key points, regressor."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin

from qpbench.exceptions import ModelError
from qpbench.problems.robots.dh import DHTable, KeyPoint, build_model
from qpbench.problems.robots.frame_kinematics import support_columns, transport_jacobians


@dataclass(frozen=True)
class LengthParameter:
    """One uncertain length of the DH table: ``("d", 0)`` is ``d_1``, ``("a", 1)`` is ``a_2``."""

    column: str
    index: int

    @property
    def label(self) -> str:
        """Book name, e.g. ``d1``."""
        return f"{self.column}{self.index + 1}"


class Robot:
    """A serial arm as a Pinocchio model: built from its DH table (the book's arms), or any model
    (a URDF arm, :mod:`~qpbench.problems.robots.urdf`) with an ``ee`` frame and key-point frames.

    Parameters
    ----------
    name :
        Model name.
    dh :
        Standard DH table (true lengths); None when ``model`` is given.
    task_axes :
        World axes of the task space: ``(0, 1)`` for the planar arm (m = 2), ``(0, 1, 2)``
        for a 3-D position task.
    key_points :
        Points on the links used by the obstacle rows (book A_1 ... A_a).
    parameters :
        Uncertain lengths ``a_k`` (book Sect. 2.2.1); positions are linear in them.
    model :
        A Pinocchio model of revolute joints (``nq = nv``) with a frame ``ee`` and a frame per key
        point, instead of ``dh``.
    """

    def __init__(
        self,
        name: str,
        dh: DHTable | None,
        task_axes: tuple[int, ...],
        key_points: tuple[KeyPoint, ...] = (),
        parameters: tuple[LengthParameter, ...] = (),
        *,
        model: pin.Model | None = None,
    ) -> None:
        if (dh is None) == (model is None):
            raise ModelError(f"{name}: give a DH table or a Pinocchio model, not {'both' if dh else 'neither'}")
        if model is not None and (model.nq != model.nv or not model.existFrame("ee")):
            raise ModelError(f"{name}: expected a model of revolute joints (nq = nv) with an 'ee' frame")
        if parameters and dh is None:
            raise ModelError(f"{name}: uncertain lengths need a DH table")
        self.name = name
        self.dh = dh
        self.task_axes = task_axes
        self.key_points = key_points
        self.parameters = parameters
        if dh is not None:
            model = build_model(dh, name, key_points)
        assert model is not None  # one of the two, checked above
        self.model = model
        self.data = self.model.createData()
        # Time variations have a data of their own: computing one leaves self.data's placements and
        # Jacobians (and the record of where they were computed) as they were.
        self._data_dot = self.model.createData()
        self._axes = np.array(task_axes)
        self._key_ids = [self.model.getFrameId(p.name) for p in key_points]
        self._key_supports = support_columns(self.model, tuple(self._key_ids))
        self._key_names = tuple(p.name for p in key_points)
        self._frame_ids = {frame.name: i for i, frame in enumerate(self.model.frames)}
        # The joint angles at which self.data holds frame placements (and, if _jacobians_at
        # is them too, joint Jacobians): a closed-loop tick asks for several quantities at one
        # theta, and Pinocchio runs once.
        # Keys are the angles' bytes: comparing them costs a tenth of np.array_equal.
        self._placed_at: bytes | None = None
        self._jacobians_at: bytes | None = None
        self._key_points: tuple[np.ndarray, np.ndarray] | None = None
        # The last estimated Jacobian and the bytes of its (theta, a_hat): a chapter-1 tick asks for
        # it three to four times at one state.
        self._estimated: tuple[bytes, np.ndarray] | None = None

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.model.nv

    @property
    def m(self) -> int:
        """Task-space dimension."""
        return len(self.task_axes)

    @property
    def key_point_names(self) -> tuple[str, ...]:
        """Names of the key points, in order."""
        return self._key_names

    @property
    def frame_ids(self) -> tuple[int, ...]:
        """Pinocchio frame ids of the key points, in order, then of the end effector ``ee``."""
        return (*self._key_ids, self._frame_id("ee"))

    @property
    def true_parameters(self) -> np.ndarray:
        """Values of the uncertain lengths in the true DH table (m)."""
        return np.array([getattr(self.dh, p.column)[p.index] for p in self.parameters]) if self.dh else np.zeros(0)

    def _check_theta(self, theta: np.ndarray) -> np.ndarray:
        if type(theta) is not np.ndarray or theta.dtype != np.float64:
            theta = np.asarray(theta, dtype=float)
        if theta.shape != (self.n,):
            raise ModelError(f"{self.name}: theta must have shape ({self.n},), got {theta.shape}")
        return theta

    def _place(self, theta: np.ndarray) -> None:
        """Frame placements at ``theta`` (forward kinematics), unless ``self.data`` holds them."""
        key = theta.tobytes()
        if key != self._placed_at:
            pin.forwardKinematics(self.model, self.data, theta)
            pin.updateFramePlacements(self.model, self.data)
            self._placed_at, self._jacobians_at, self._key_points = key, None, None

    def _update(self, theta: np.ndarray) -> None:
        """Frame placements and joint Jacobians at ``theta``, unless ``self.data`` holds them."""
        self._place(theta)
        if self._jacobians_at is None:
            pin.computeJointJacobians(self.model, self.data, theta)
            self._jacobians_at = self._placed_at

    def _frame_id(self, frame: str) -> int:
        if frame not in self._frame_ids:
            raise ModelError(f"{self.name}: no frame '{frame}' (have ee, {', '.join(self.key_point_names)})")
        return self._frame_ids[frame]

    def _translation(self, frame_id: int) -> np.ndarray:
        """World position of a frame (m), placed by :meth:`_place`. ``updateFramePlacement`` gives the
        placement ``updateFramePlacements`` stored, at half the cost of reading ``data.oMf[i]``."""
        return pin.updateFramePlacement(self.model, self.data, frame_id).translation

    def _task_position(self, frame_id: int) -> np.ndarray:
        return self._translation(frame_id)[self._axes]

    def _task_jacobian(self, frame_id: int) -> np.ndarray:
        J = pin.getFrameJacobian(self.model, self.data, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return J[self._axes, :]

    def compute_position(self, theta: np.ndarray, frame: str = "ee") -> np.ndarray:
        """Task-space position ``f(theta)`` of ``frame`` (m), book (2.1)/(4.1)."""
        theta = self._check_theta(theta)
        self._place(theta)
        return self._task_position(self._frame_id(frame))

    def compute_joint_positions(self, theta: np.ndarray) -> np.ndarray:
        """Task-space positions of every joint origin, then the end effector, shape ``(n + 1, m)`` (m).

        The polyline through them draws the arm (report snapshots).
        """
        theta = self._check_theta(theta)
        self._place(theta)
        joints = [self.data.oMi[j].translation[self._axes] for j in range(1, self.model.njoints)]
        return np.array([*joints, self._task_position(self._frame_id("ee"))])

    def compute_placement(self, theta: np.ndarray, frame: str = "ee") -> pin.SE3:
        """World placement (rotation and translation) of ``frame``."""
        theta = self._check_theta(theta)
        self._place(theta)
        return pin.SE3(self.data.oMf[self._frame_id(frame)])

    def compute_jacobian(self, theta: np.ndarray, frame: str = "ee") -> np.ndarray:
        """Task-space Jacobian ``J(theta)`` of ``frame``, shape ``(m, n)``, book (2.2)/(4.2)."""
        theta = self._check_theta(theta)
        self._update(theta)
        return self._task_jacobian(self._frame_id(frame))

    def compute_key_points(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Key-point positions ``(a, m)`` and Jacobians ``J_Ai`` ``(a, m, n)``, book (4.6)."""
        theta = self._check_theta(theta)
        self._update(theta)
        if self._key_points is None:
            translations = np.array([self._translation(i) for i in self._key_ids]).reshape(-1, 3)
            spatial = transport_jacobians(self.data.J, translations, self._key_supports)  # getFrameJacobian's
            positions = translations[:, self._axes]
            jacobians = spatial[:, self._axes, :]
            positions.flags.writeable = jacobians.flags.writeable = False  # shared by the calls at this theta
            self._key_points = positions, jacobians
        return self._key_points

    def compute_spatial_jacobian(self, theta: np.ndarray, a_hat: np.ndarray | None = None) -> np.ndarray:
        """End-effector Jacobian of ``[linear; angular]`` velocity in world axes, shape ``(6, n)``.

        With ``a_hat`` the linear rows use the estimated lengths (2.7); the angular rows do not
        depend on lengths.
        """
        theta = self._check_theta(theta)
        self._update(theta)
        J = pin.getFrameJacobian(self.model, self.data, self._frame_id("ee"), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        if a_hat is not None:
            zero, units = self._parameter_basis
            J0 = zero.compute_spatial_jacobian(theta)
            J = J0 + sum(a_i * (unit.compute_spatial_jacobian(theta) - J0) for a_i, unit in zip(a_hat, units))
            J[3:] = pin.getFrameJacobian(
                self.model, self.data, self._frame_id("ee"), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )[3:]
        return np.array(J)

    def compute_jacobian_derivatives(self, theta: np.ndarray, frame: str = "ee") -> np.ndarray:
        """``dJ/dtheta_i`` of ``frame`` for every joint, shape ``(n, m, n)`` (Pinocchio time variation).

        Entry ``i`` is the Jacobian time variation along the unit joint velocity ``e_i``; with it,
        chapter 6's ``H`` has column ``i`` equal to ``(dJ/dtheta_i)^T F_d`` (SPEC Sect. 4).
        """
        theta = self._check_theta(theta)
        frame_id = self._frame_id(frame)
        derivatives = np.empty((self.n, self.m, self.n))
        for i in range(self.n):
            velocity = np.zeros(self.n)
            velocity[i] = 1.0
            pin.computeJointJacobiansTimeVariation(self.model, self._data_dot, theta, velocity)
            pin.updateFramePlacements(self.model, self._data_dot)
            dJ = pin.getFrameJacobianTimeVariation(
                self.model, self._data_dot, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
            derivatives[i] = dJ[self._axes, :]
        return derivatives

    # Uncertain kinematic parameters (book Sect. 2.2.1, (2.3) and (2.8)).

    @cached_property
    def _parameter_basis(self) -> tuple[Robot, tuple[Robot, ...]]:
        """The arm with every uncertain length zero, and one with each set to 1 m."""
        if not self.parameters or self.dh is None:
            raise ModelError(f"{self.name}: no uncertain parameters are defined")
        dh = self.dh

        def robot_with(values: np.ndarray) -> Robot:
            a, d = list(dh.a), list(dh.d)
            for p, value in zip(self.parameters, values):
                (a if p.column == "a" else d)[p.index] = value
            return Robot(self.name, dh.with_lengths(a, d), self.task_axes)

        zero = np.zeros(len(self.parameters))
        units = tuple(robot_with(np.eye(len(self.parameters))[i]) for i in range(len(self.parameters)))
        return robot_with(zero), units

    def compute_estimated_jacobian(self, theta: np.ndarray, a_hat: np.ndarray) -> np.ndarray:
        """``J(theta, a_hat)`` of the end effector with estimated lengths ``a_hat`` (m), book (2.7).

        Uses linearity in the lengths: ``J(theta, a) = J(theta, 0) + sum_i a_i (J(theta, e_i) - J(theta, 0))``.
        The answer is read only: the last one is kept and given again at the same ``theta`` and ``a_hat``.
        """
        a_hat = np.asarray(a_hat, dtype=float)
        if a_hat.shape != (len(self.parameters),):
            raise ModelError(f"{self.name}: a_hat must have shape ({len(self.parameters)},), got {a_hat.shape}")
        theta = self._check_theta(theta)
        key = theta.tobytes() + a_hat.tobytes()
        if self._estimated is not None and self._estimated[0] == key:
            return self._estimated[1]
        zero, units = self._parameter_basis
        J0 = zero.compute_jacobian(theta)
        J = J0 + sum(a_i * (unit.compute_jacobian(theta) - J0) for a_i, unit in zip(a_hat, units))
        J.flags.writeable = False
        self._estimated = key, J
        return J

    def compute_jacobian_time_variation(
        self, theta: np.ndarray, v: np.ndarray, a_hat: np.ndarray | None = None
    ) -> np.ndarray:
        """``dJ/dt`` of the end effector along joint velocity ``v`` (task rows), with lengths ``a_hat`` if given.

        The time variation is linear in the lengths as ``J`` is (book (1.13) uses ``J_hat_dot``).
        """
        theta, v = self._check_theta(theta), np.asarray(v, dtype=float)
        if a_hat is not None:
            zero, units = self._parameter_basis
            dJ0 = zero.compute_jacobian_time_variation(theta, v)
            return dJ0 + sum(
                a_i * (unit.compute_jacobian_time_variation(theta, v) - dJ0) for a_i, unit in zip(a_hat, units)
            )
        pin.computeJointJacobiansTimeVariation(self.model, self._data_dot, theta, v)
        pin.updateFramePlacements(self.model, self._data_dot)
        dJ = pin.getFrameJacobianTimeVariation(
            self.model, self._data_dot, self._frame_id("ee"), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return dJ[self._axes, :]

    def compute_regressor(self, theta: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Kinematic regressor ``Y(theta, v)``, shape ``(m, l)``: ``J(theta, a) v = Y a``, book (2.3).

        Column ``i`` is ``J(theta, e_i) v`` (SPEC Sect. 3); valid when ``J(theta, 0) = 0``, i.e.
        every nonzero length is uncertain, as for the book's robots.
        """
        v = np.asarray(v, dtype=float)
        if v.shape != (self.n,):
            raise ModelError(f"{self.name}: v must have shape ({self.n},), got {v.shape}")
        zero, units = self._parameter_basis
        J0 = zero.compute_jacobian(theta)
        return np.column_stack([(unit.compute_jacobian(theta) - J0) @ v for unit in units])
