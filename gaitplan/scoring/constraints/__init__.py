"""The constraints of a gait, one module each, and their registry (docs/model.md, "Constraints").

:data:`DEFAULT_CONSTRAINTS` is the one list of the model's constraints, in the
paper's order: GC (:mod:`.geometry`), SC (:mod:`.zmp`), FFL (:mod:`.friction`)
and YML (:mod:`.yaw`). A :class:`~gaitplan.scoring.problem.Problem` holds a list
of constraints (this one by default); the scorer, the optimiser, the CLI and the
plots iterate that list. The interface is in :mod:`.base`. Under the paper's model
:func:`paper_constraints` gives the list: these four, and the URDF's joint position
limits (``joint_position``, :mod:`.joint_limits`) where the URDF declares some. Under
the physical model :func:`physical_constraints` gives it: the same four (SC, FFL and
YML on the multibody wrenches, :mod:`.contact`, when the legs have mass) and the joint
and actuator limits (:mod:`.joint_limits`, :mod:`.motor_limits`).
"""

from gaitplan.scoring.constraints.base import (
    Constraint,
    ConstraintResult,
    worst_over_step,
)
from gaitplan.scoring.constraints.contact import ContactFriction, ContactYaw, MultibodyZMP
from gaitplan.scoring.constraints.friction import Friction
from gaitplan.scoring.constraints.geometry import Geometry
from gaitplan.scoring.constraints.joint_limits import (
    JointEffortLimit,
    JointPositionLimit,
    JointVelocityLimit,
)
from gaitplan.scoring.constraints.motor_limits import (
    CurrentLimit,
    MotorSpeedLimit,
    RMSCurrentLimit,
    VoltageLimit,
)
from gaitplan.scoring.constraints.reach import WholeBodyGeometry
from gaitplan.scoring.constraints.yaw import YawMoment
from gaitplan.scoring.constraints.zmp import ZMPStability

#: The model's constraints, in the paper's order (section II.2): GC, SC, FFL, YML.
DEFAULT_CONSTRAINTS: tuple[Constraint, ...] = (Geometry(), ZMPStability(), Friction(), YawMoment())

#: The joint and actuator limits of the physical model by name, in the order of
#: :data:`gaitplan.scoring.limits.LIMIT_NAMES`.
_LIMIT_CLASSES = (
    JointPositionLimit,
    JointVelocityLimit,
    JointEffortLimit,
    MotorSpeedLimit,
    VoltageLimit,
    CurrentLimit,
    RMSCurrentLimit,
)
LIMIT_CONSTRAINTS: dict[str, type[Constraint]] = {c.name: c for c in _LIMIT_CLASSES}

#: Their names (the keys of results and JSON).
CONSTRAINT_NAMES: tuple[str, ...] = tuple(c.name for c in DEFAULT_CONSTRAINTS)

__all__ = [
    "CONSTRAINT_NAMES",
    "DEFAULT_CONSTRAINTS",
    "LIMIT_CONSTRAINTS",
    "Constraint",
    "ConstraintResult",
    "ContactFriction",
    "ContactYaw",
    "CurrentLimit",
    "Friction",
    "Geometry",
    "JointEffortLimit",
    "JointPositionLimit",
    "JointVelocityLimit",
    "MotorSpeedLimit",
    "MultibodyZMP",
    "RMSCurrentLimit",
    "VoltageLimit",
    "WholeBodyGeometry",
    "YawMoment",
    "ZMPStability",
    "paper_constraints",
    "physical_constraints",
    "worst_over_step",
]


def paper_constraints(problem) -> tuple[Constraint, ...]:
    """The constraints of the paper's model for ``problem`` (docs/model.md, "Constraints").

    GC, SC, FFL and YML (:data:`DEFAULT_CONSTRAINTS`), then ``joint_position`` when
    the URDF declares a position bound for some leg joint: the paper's model has no
    joint limits, but a pose beyond the robot's own range is not a gait of it.
    """
    import numpy as np

    lim = problem.joint_limits
    if np.isfinite(np.concatenate([lim.lower, lim.upper])).any():
        return (*DEFAULT_CONSTRAINTS, JointPositionLimit())
    return DEFAULT_CONSTRAINTS


def physical_constraints(problem) -> tuple[Constraint, ...]:
    """The constraints of the physical model for ``problem`` (docs/model.md, "Physical model").

    GC, SC, FFL and YML: when the legs have mass GC with the trunk placed by the
    whole-body COM (:mod:`.reach`) and the other three on the multibody wrenches
    (the paper's lumped ones otherwise: there they are the same), then each limit
    of :mod:`.joint_limits` and :mod:`.motor_limits` that some joint has (the
    URDF's, and the motors' where they give them).
    """
    import numpy as np

    from gaitplan.scoring.dynamics import body_model

    if body_model(problem.robot).leg_mass > 0.0:
        out: list[Constraint] = [
            WholeBodyGeometry(),
            MultibodyZMP(),
            ContactFriction(),
            ContactYaw(),
        ]
    else:
        out = list(DEFAULT_CONSTRAINTS)
    lim, drive = problem.joint_limits, problem.drive
    for constraint, bounds in (
        (JointPositionLimit(), np.concatenate([lim.lower, lim.upper])),
        (JointVelocityLimit(), lim.velocity),
        (JointEffortLimit(), lim.effort),
        (MotorSpeedLimit(), drive.omega_max),
        (VoltageLimit(), drive.U_supply),
        (CurrentLimit(), drive.I_peak),
        (RMSCurrentLimit(), drive.I_cont),
    ):
        if np.isfinite(bounds).any():
            out.append(constraint)
    return tuple(out)
