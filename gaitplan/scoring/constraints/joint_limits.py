"""The URDF's joint limits as constraints of the physical model (docs/model.md, "Physical model").

Each leg joint's position range, speed and effort limit where the URDF declares
one (a limit that is not finite or not positive counts as not declared). The
position limit's ``worst`` is the largest excursion of a joint angle beyond its
range over the step and the joints [rad] (negative inside: the smallest
clearance), limit 0. The speed and effort limits are utilisations: ``worst`` is
the largest |qd_j| / qd_max_j (|tau_j| / tau_max_j) over the step and the
joints [-], limit 1. Per joint, the peaks, limits and margins are in
:func:`gaitplan.scoring.limits.joint_table`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.scoring.constraints.base import Constraint, ConstraintResult

if TYPE_CHECKING:
    from gaitplan.scoring.step import MotionStep


def utilisation(values: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """max_j |values_j| / limits_j over the joints with a finite limit, (K, N) [-].

    Args:
        values: (K, N, J) per joint and sample.
        limits: (J,) positive limits, +inf where there is none.
    """
    finite = np.isfinite(limits)
    return (np.abs(values[..., finite]) / limits[finite]).max(axis=-1)


@dataclass(frozen=True)
class JointPositionLimit(Constraint):
    """QLIM: every joint angle inside its URDF range [rad]."""

    name: str = "joint_position"
    symbol: str = "QLIM"
    quantity: str = "joint angle beyond its URDF range (< 0: inside)"
    unit: str = "rad"
    limit: float | None = 0.0
    needs: str = "motion"
    colour: str | None = "#8c6d31"

    def evaluate(self, step: MotionStep) -> ConstraintResult:
        lim = step.problem.joint_limits
        finite = np.isfinite(lim.lower) | np.isfinite(lim.upper)
        q = step.q[..., finite]
        excess = np.maximum(q - lim.upper[finite], lim.lower[finite] - q)
        return self.judge(step, excess.max(axis=-1))


@dataclass(frozen=True)
class JointVelocityLimit(Constraint):
    """QDLIM: |qd_j| <= the URDF's velocity limit of every joint (utilisation [-])."""

    name: str = "joint_velocity"
    symbol: str = "QDLIM"
    quantity: str = "max |qd| / URDF velocity limit"
    unit: str = "-"
    limit: float | None = 1.0
    needs: str = "motion"
    colour: str | None = "#bd9e39"

    def evaluate(self, step: MotionStep) -> ConstraintResult:
        return self.judge(step, utilisation(step.qd, step.problem.joint_limits.velocity))


@dataclass(frozen=True)
class JointEffortLimit(Constraint):
    """TLIM: |tau_j| <= the URDF's effort limit of every joint (utilisation [-])."""

    name: str = "joint_effort"
    symbol: str = "TLIM"
    quantity: str = "max |tau| / URDF effort limit"
    unit: str = "-"
    limit: float | None = 1.0
    needs: str = "motion"
    colour: str | None = "#e7ba52"

    def evaluate(self, step: MotionStep) -> ConstraintResult:
        return self.judge(step, utilisation(step.tau, step.problem.joint_limits.effort))
