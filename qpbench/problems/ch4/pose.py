"""Full-pose tasks (6 task rows) in the chapter-4 formulation: ours, for the URDF arms (issue 13).

.. math::

    \\min \\tfrac12 \\dot\\theta^T \\dot\\theta \\quad \\text{s.t.}\\quad
    J_6 \\dot\\theta = v_d + k\\, e,\\;
    \\max(\\alpha(\\theta^- - \\theta), \\dot\\theta^-) \\le \\dot\\theta \\le
    \\min(\\dot\\theta^+, \\alpha(\\theta^+ - \\theta)),\\;
    J_o \\dot\\theta \\le B

``J_6`` is the end effector's Jacobian of ``[linear; angular]`` velocity in world axes and
``e = [p_d - p; log3(R_d R^T)]`` the pose error (m; rad, world axes), so the task rows impose
``e' = -k e`` to first order, as (4.11b) does for a position; the box and the obstacle rows are
the book's (4.11c)-(4.11d).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pinocchio as pin

from qpbench.problems.blocks.limits import escape_velocity_block
from qpbench.problems.blocks.obstacles import obstacle_constraint
from qpbench.problems.ch4.chapter import Ch4SingleObstacle
from qpbench.problems.ch4.obstacle import Ch4Inputs
from qpbench.problems.loop.scenario import State
from qpbench.problems.robots import Robot
from qpbench.qp import QP, Constraint, Metadata

EQUATIONS = ("(4.11a)", "pose task (ours)", "(4.11c)", "(4.11d)")


@dataclass(frozen=True)
class PoseInputs:
    """State and parameters of one full-pose QP: chapter 4's, and the orientation to hold.

    Attributes
    ----------
    ch4 :
        Chapter 4's inputs (:class:`~qpbench.problems.ch4.obstacle.Ch4Inputs`): arm, joint angles
        (rad), the position target ``x_d`` (m) and velocity ``xd_dot`` (m/s), gains, limits,
        obstacles, time. Its ``rows`` is not used: every (key point, obstacle) pair is kept.
    R_d :
        Desired end-effector orientation (rotation matrix, world axes).
    omega_d : (3,)
        Desired angular velocity (rad/s, world axes); zero by default.
    """

    ch4: Ch4Inputs
    R_d: np.ndarray
    omega_d: np.ndarray = field(default_factory=lambda: np.zeros(3))


def compute_pose_error(robot: Robot, theta: np.ndarray, p_d: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """``[p_d - p; log3(R_d R^T)]`` of the end effector at ``theta`` (m; rad, world axes)."""
    placement = robot.compute_placement(theta)
    return np.concatenate([p_d - placement.translation, pin.log3(R_d @ placement.rotation.T)])


def build_pose_qp(inputs: PoseInputs, problem_id: str = "pose", scenario: str = "") -> QP:
    """The full-pose QP (module docstring): 6 task rows, the escape box, the obstacle rows."""
    c = inputs.ch4
    robot, theta = c.robot, c.theta
    v_d = np.concatenate([c.xd_dot, inputs.omega_d])
    task = v_d + c.k * compute_pose_error(robot, theta, c.x_d, inputs.R_d)
    description = (
        f"full-pose MVN on {robot.name} with {len(c.obstacles)} obstacle point(s) x "
        f"{len(robot.key_points)} key points, g = {c.g.kind} (K = {c.g.gain})"
    )
    return QP.from_blocks(
        np.eye(robot.n),
        np.zeros(robot.n),
        equalities=[Constraint("pose", robot.compute_spatial_jacobian(theta), task, "pose task (ours)")],
        inequalities=[obstacle_constraint(robot, theta, c.obstacles, c.d, c.g, "(4.11d)")],
        **escape_velocity_block(theta, c.limits, c.alpha, "(4.11c)"),
        metadata=Metadata(problem_id, 4, scenario, theta, c.t, EQUATIONS, description),
    )


class PoseTracking(Ch4SingleObstacle):
    """Chapter 4's scenario with a full-pose task: the position follows the path, the orientation
    stays the start's. Measures the position error (m), the orientation error (rad) and the
    key-point distances (m)."""

    @cached_property
    def R_d(self) -> np.ndarray:
        """The orientation held: the end effector's at ``theta0`` (computed once, not every tick)."""
        return np.array(self.robot.compute_placement(self.theta0).rotation)

    def build_qp(self, state: State, t: float, problem_id: str) -> QP:
        """The full-pose QP at ``state``: chapter 4's inputs, and the start's orientation held."""
        return build_pose_qp(PoseInputs(self.inputs(state, t), self.R_d), problem_id=problem_id, scenario=self.name)

    def measure(self, state: State, t: float) -> dict[str, float]:
        """Position error (m), orientation error (rad) and the key points' distances (m)."""
        measures = super().measure(state, t)
        rotation = self.robot.compute_placement(state["theta"]).rotation
        measures["orientation_error"] = float(np.linalg.norm(pin.log3(self.R_d @ rotation.T)))
        return measures
