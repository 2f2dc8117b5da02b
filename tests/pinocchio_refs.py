"""Reference computations built with Pinocchio's own API, for tests.

``sole_rooted_model`` rebuilds one leg of a :class:`~gaitplan.robot.biped.Robot` as a
fixed-base chain rooted at its sole, with the trunk's inertia at the end of the
chain: the robot standing on that foot. Its ``computeGeneralizedGravity`` is
then the joint torques that hold the trunk still under gravity, an answer
independent of gaitplan's Jacobians.

Reversing a chain: in the robot, link i follows link i-1 through
T_{i-1,i} = X_i R(a_i, q_i). Walking from the sole up, T_{i,i-1} =
R(-a_i, q_i) X_i^-1, so reversed joint i has axis -a_i and the same angle
q_i; its torque is the same motor torque (the reaction on the trunk side, about
-a_i).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from gaitplan.robot.biped import Leg, Robot, revolute_axis


def sole_rooted_model(robot: Robot, leg: Leg | str) -> tuple[pin.Model, list[int]]:
    """A fixed-base model rooted at the sole of ``leg``, carrying the trunk's inertia.

    Returns:
        (model, order): the chain's joint k is the leg's joint ``order[k]``
        (trunk-to-foot index), so q_rev[k] = q_leg[order[k]] and
        tau_rev[k] = tau_leg[order[k]]. The model has a frame ``trunk_com`` at the
        robot's trunk-COM frame and ``trunk`` at the trunk frame. Gravity is the
        Pinocchio default (0, 0, -9.81) in the sole's (world-aligned) axes.
    """
    leg = robot.leg(leg)
    src = robot.model
    sole = src.frames[leg.sole_frame]
    assert sole.parentJoint == leg.joint_ids[-1]
    model = pin.Model()
    model.name = f"{src.name}_{leg.name}_sole_rooted"
    parent = 0
    placement = sole.placement.inverse()  # T_sole_L6
    order = []
    for k in reversed(range(6)):
        j = leg.joint_ids[k]
        axis = -revolute_axis(src.joints[j])
        parent = model.addJoint(
            parent,
            pin.JointModelRevoluteUnaligned(*axis),
            placement,
            f"rev_{src.names[j]}",
        )
        order.append(k)
        placement = src.jointPlacements[j].inverse()  # X_i^-1, to the next joint up
    # `placement` is now X_1^-1: from the last reversed joint to the trunk (root joint) frame.
    model.appendBodyToJoint(parent, placement.act(src.inertias[1]), pin.SE3.Identity())
    trunk = src.frames[robot.trunk_frame]
    com = src.frames[robot.com_frame]
    for name, frame in (("trunk", trunk), ("trunk_com", com)):
        assert frame.parentJoint == 1
        model.addFrame(
            pin.Frame(name, parent, 0, placement * frame.placement, pin.FrameType.OP_FRAME)
        )
    return model, order


def gravity_torques(robot: Robot, leg: Leg | str, q_leg: np.ndarray) -> np.ndarray:
    """Static joint torques (6,) of ``leg`` (trunk-to-foot order) standing on it at ``q_leg``.

    ``computeGeneralizedGravity`` on :func:`sole_rooted_model`.
    """
    model, order = sole_rooted_model(robot, leg)
    data = model.createData()
    q_rev = np.asarray(q_leg, dtype=float)[order]
    g_rev = pin.computeGeneralizedGravity(model, data, q_rev)
    tau = np.empty(6)
    tau[order] = g_rev
    return tau
