"""URDF arms of `example-robot-data <https://github.com/Gepetto/example-robot-data>`_ as qpbench robots.

Each arm is its URDF's Pinocchio model with the gripper joints locked (``pin.buildReducedModel``
at zero), an ``ee`` frame on the end-effector frame the table names, and key points on every
link: each joint origin after the first and each link's midpoint, ``K1 ... K(2n-1)`` from the
base out (the obstacle rows of chapter 4 use them). Joint limits are the URDF's. The task is the
end effector's 3-D position (m = 3).

Left out: the SO-100 (its gripper joint and a frame share the name ``gripper``, and Pinocchio's
``buildReducedModel`` refuses the model), the Kinova arm (continuous joints: ``nq != nv``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

from qpbench.exceptions import ModelError
from qpbench.problems.blocks.limits import JointLimits
from qpbench.problems.robots.dh import KeyPoint
from qpbench.problems.robots.robot import Robot


@dataclass(frozen=True)
class UrdfArm:
    """Where an arm's URDF is (under example-robot-data's ``robots/``), its end-effector frame,
    and the joints held at zero (fingers, grippers)."""

    urdf: str
    ee: str
    locked: tuple[str, ...] = ()


#: The arms, by qpbench name.
ARMS: dict[str, UrdfArm] = {
    "panda": UrdfArm(
        "panda_description/urdf/panda.urdf", "panda_hand_tcp", ("panda_finger_joint1", "panda_finger_joint2")
    ),
    "ur5": UrdfArm("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": UrdfArm("ur_description/urdf/ur10_robot.urdf", "tool0"),
    "xarm7": UrdfArm("xarm_description/urdf/xarm7.urdf", "link_eef"),
    "z1": UrdfArm("z1_description/urdf/z1.urdf", "gripperStator", ("jointGripper",)),
}


def robots_dir() -> Path:
    """example-robot-data's ``robots/`` directory (installed with the package, meshes included)."""
    try:
        distribution = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise ModelError("the URDF arms need example-robot-data (pip install example-robot-data)") from None
    return Path(str(distribution.locate_file("cmeel.prefix/share/example-robot-data/robots")))


@cache
def _arm_model(name: str) -> tuple[pin.Model, tuple[KeyPoint, ...]]:
    if name not in ARMS:
        raise ModelError(f"unknown URDF arm '{name}', expected one of {sorted(ARMS)}")
    arm = ARMS[name]
    full = pin.buildModelFromUrdf(str(robots_dir() / arm.urdf))
    locked = [full.getJointId(joint) for joint in arm.locked]
    model = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
    if not model.existFrame(arm.ee, pin.FrameType.BODY):
        raise ModelError(f"{name}: no body frame '{arm.ee}' in {arm.urdf}")
    ee = model.frames[model.getFrameId(arm.ee, pin.FrameType.BODY)]
    model.addFrame(pin.Frame("ee", ee.parentJoint, ee.placement, pin.FrameType.OP_FRAME))
    return model, add_key_points(model, ee.parentJoint, ee.placement)


def add_key_points(model: pin.Model, ee_joint: int, ee_placement: pin.SE3) -> tuple[KeyPoint, ...]:
    """Add key-point frames to a serial ``model``: every joint origin after the first and every
    link's midpoint (the segment to the next joint, the last one to the end effector)."""
    points: list[KeyPoint] = []
    for joint in range(1, model.njoints):
        child = next((j for j in range(joint + 1, model.njoints) if model.parents[j] == joint), None)
        end = model.jointPlacements[child].translation if child is not None else ee_placement.translation
        if child is None and ee_joint != joint:
            continue  # a branch without the end effector: no link to put points on
        for fraction in (0.0, 0.5) if joint > 1 else (0.5,):
            name = f"K{len(points) + 1}"
            model.addFrame(pin.Frame(name, joint, pin.SE3(np.eye(3), fraction * end), pin.FrameType.OP_FRAME))
            points.append(KeyPoint(name, joint, fraction))
    return tuple(points)


def urdf_arm(name: str) -> Robot:
    """The arm ``name`` of :data:`ARMS` (module docstring)."""
    model, key_points = _arm_model(name)
    return Robot(name, None, task_axes=(0, 1, 2), key_points=key_points, model=model.copy())


def urdf_limits(robot: Robot) -> JointLimits:
    """The URDF's joint angle (rad) and velocity (rad/s) limits of ``robot``."""
    model = robot.model
    return JointLimits(
        np.array(model.lowerPositionLimit),
        np.array(model.upperPositionLimit),
        -np.array(model.velocityLimit),
        np.array(model.velocityLimit),
    )
