"""Joint and actuator limits of the physical model, and the per-joint report (docs/model.md).

:class:`JointLimits` holds the URDF's limits of the leg joints (+inf, or -inf
for a lower bound, where the URDF declares none: a value that is not finite or
not positive for speed and effort). :func:`joint_report` gives, per joint, the
peak torque, speed, current, voltage and motor speed and the RMS current of one
step, each with its limit (None where there is none) and margin
1 - value / limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitplan.robot.biped import Robot, position_limits
from gaitplan.scoring.drive import DriveParams, rms

#: The limits of the physical model, by constraint name (docs/model.md, "Physical model").
LIMIT_NAMES = (
    "joint_position",
    "joint_velocity",
    "joint_effort",
    "motor_speed",
    "voltage",
    "current",
    "rms_current",
)


@dataclass(frozen=True, eq=False)
class JointLimits:
    """The URDF's limits of the leg joints, arrays (J,) in ``joint_names`` order."""

    lower: np.ndarray  # [rad], -inf: none
    upper: np.ndarray  # [rad], +inf: none
    velocity: np.ndarray  # [rad/s], +inf: none
    effort: np.ndarray  # [N m], +inf: none


def _declared(values: np.ndarray) -> np.ndarray:
    values = np.asarray(values, dtype=float).copy()
    values[~(np.isfinite(values) & (values > 0.0))] = np.inf
    return values


def joint_limits(robot: Robot, joint_names: tuple[str, ...]) -> JointLimits:
    """The URDF limits (as Pinocchio loaded them) of ``joint_names``."""
    model = robot.model
    ids = [model.getJointId(j) for j in joint_names]
    iq = [model.joints[i].idx_q for i in ids]
    iv = [model.joints[i].idx_v for i in ids]
    lower, upper = position_limits(model, iq)
    return JointLimits(
        lower=lower,
        upper=upper,
        velocity=_declared(np.asarray(model.velocityLimit)[iv]),
        effort=_declared(np.asarray(model.effortLimit)[iv]),
    )


def _entry(value: float, limit: float) -> dict:
    """{value, limit, margin}, JSON-ready: None for no limit or a value that is not finite."""
    has_limit = bool(np.isfinite(limit))
    known = bool(np.isfinite(value))
    return {
        "value": float(value) if known else None,
        "limit": float(limit) if has_limit else None,
        "margin": float(1.0 - value / limit) if has_limit and known else None,
    }


def joint_report(
    joint_names: tuple[str, ...],
    t: np.ndarray,
    tau: np.ndarray,
    qd: np.ndarray,
    current: np.ndarray,
    voltage: np.ndarray,
    motor_speed: np.ndarray,
    limits: JointLimits,
    drive: DriveParams,
) -> dict[str, dict[str, dict]]:
    """Per joint: {quantity: {value, limit, margin}} for one step (arrays (N, J)).

    Quantities: peak_torque [N m], peak_speed [rad/s], peak_current [A],
    peak_voltage [V], peak_motor_speed [rad/s] and rms_current [A].
    """
    peaks = {
        "peak_torque": (np.abs(tau).max(axis=0), limits.effort),
        "peak_speed": (np.abs(qd).max(axis=0), limits.velocity),
        "peak_current": (np.abs(current).max(axis=0), drive.I_peak),
        "peak_voltage": (np.abs(voltage).max(axis=0), drive.U_supply),
        "peak_motor_speed": (np.abs(motor_speed).max(axis=0), drive.omega_max),
        "rms_current": (rms(current, t), drive.I_cont),
    }
    return {
        j: {k: _entry(v[i], lim[i]) for k, (v, lim) in peaks.items()}
        for i, j in enumerate(joint_names)
    }
