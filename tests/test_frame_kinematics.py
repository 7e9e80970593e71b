"""The closed loop's frame kinematics: every frame's position and Jacobian, computed in one compiled
pass from Pinocchio's joint placements and Jacobians, are Pinocchio's own (``updateFramePlacement``,
``getFrameJacobian``), bit for bit."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from qpbench.problems.robots import iiwa, jaco2, planar4
from qpbench.problems.robots.chain import chain
from qpbench.problems.robots.frame_kinematics import FrameKinematics, support_columns
from qpbench.problems.robots.urdf import ARMS, urdf_arm

MODELS = {
    "planar4": lambda: planar4().model,
    "jaco2": lambda: jaco2().model,
    "iiwa": lambda: iiwa().model,
    "chain-9": lambda: chain(9).model,
    "spatial-chain-7": lambda: chain(7, spatial=True).model,
    **{name: (lambda name=name: urdf_arm(name).model) for name in ARMS},
    # a tree with a free-flyer root (nq 29, nv 28): supports are not a prefix of the columns
    "humanoid": lambda: pin.buildSampleModelHumanoidRandom(),
}


@pytest.mark.parametrize("name", MODELS)
def test_every_frame_s_jacobian_and_position_are_pinocchio_s_bit_for_bit(name):
    """One object over twenty configurations: the placements it reads are each pass's, not the first's."""
    model = MODELS[name]()
    reference = model.createData()
    kinematics = FrameKinematics(model, tuple(range(model.nframes)))
    np.random.seed(3)  # pin.randomConfiguration draws from NumPy's global generator
    for trial in range(20):
        q = pin.neutral(model) if trial == 0 else pin.randomConfiguration(model)
        positions, jacobians = kinematics.compute(q)
        pin.framesForwardKinematics(model, reference, q)
        pin.computeJointJacobians(model, reference, q)
        for i, frame in enumerate(kinematics.frames):
            assert positions[i].tobytes() == reference.oMf[frame].translation.tobytes(), (name, frame)
            expected = pin.getFrameJacobian(model, reference, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            assert jacobians[i].tobytes() == expected.tobytes(), (name, model.frames[frame].name, trial)


def test_support_columns_are_the_joints_between_the_root_and_the_frame():
    model = pin.buildSampleModelHumanoidRandom()
    frames = tuple(range(model.nframes))
    supports = support_columns(model, frames)
    for i, frame in enumerate(frames):
        joints = {j for j in model.supports[model.frames[frame].parentJoint] if j > 0}
        expected = [any(model.joints[j].idx_v <= k < model.joints[j].idx_v + model.joints[j].nv for j in joints)
                    for k in range(model.nv)]  # fmt: skip
        assert supports[i].tolist() == expected
    skipping = [row for row in supports if row.any() and not row[: np.flatnonzero(row)[-1] + 1].all()]
    assert skipping  # a tree: a branch's columns skip the other branches'
