"""The drives' limits as constraints of the physical model (docs/model.md, "Physical model").

From the motor of each joint (:class:`~gaitplan.model.params.MotorParams`), where
it gives the limit: motor speed |n qd| <= omega_max, voltage |u| <= U_supply,
peak current |i| <= I_peak, and the RMS current over the step <= I_cont
(thermal; only when I_cont is given, the RMS current is always reported).
``worst`` is the utilisation, the largest ratio of the quantity to its limit
over the step and the joints [-]; the limit 1. The currents and voltages are
the drive model's (:mod:`gaitplan.scoring.drive`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.scoring.constraints.base import Constraint, ConstraintResult
from gaitplan.scoring.constraints.joint_limits import utilisation
from gaitplan.scoring.drive import rms

if TYPE_CHECKING:
    from gaitplan.scoring.step import MotionStep


@dataclass(frozen=True)
class MotorSpeedLimit(Constraint):
    """WLIM: |omega_m| = |n qd| <= omega_max (utilisation [-])."""

    name: str = "motor_speed"
    symbol: str = "WLIM"
    quantity: str = "max |n qd| / omega_max"
    unit: str = "-"
    limit: float | None = 1.0
    needs: str = "motion"
    colour: str | None = "#637939"

    def evaluate(self, step: MotionStep) -> ConstraintResult:
        return self.judge(step, utilisation(step.drive.omega_m, step.problem.drive.omega_max))


@dataclass(frozen=True)
class VoltageLimit(Constraint):
    """ULIM: |u| <= U_supply (utilisation [-])."""

    name: str = "voltage"
    symbol: str = "ULIM"
    quantity: str = "max |u| / U_supply"
    unit: str = "-"
    limit: float | None = 1.0
    needs: str = "motion"
    colour: str | None = "#8ca252"

    def evaluate(self, step: MotionStep) -> ConstraintResult:
        return self.judge(step, utilisation(step.drive.voltage, step.problem.drive.U_supply))


@dataclass(frozen=True)
class CurrentLimit(Constraint):
    """ILIM: |i| <= I_peak (utilisation [-])."""

    name: str = "current"
    symbol: str = "ILIM"
    quantity: str = "max |i| / I_peak"
    unit: str = "-"
    limit: float | None = 1.0
    needs: str = "motion"
    colour: str | None = "#b5cf6b"

    def evaluate(self, step: MotionStep) -> ConstraintResult:
        return self.judge(step, utilisation(step.drive.current, step.problem.drive.I_peak))


@dataclass(frozen=True)
class RMSCurrentLimit(Constraint):
    """IRMS: the RMS current over the step <= I_cont (utilisation [-])."""

    name: str = "rms_current"
    symbol: str = "IRMS"
    quantity: str = "RMS current / I_cont"
    unit: str = "-"
    limit: float | None = 1.0
    needs: str = "motion"
    colour: str | None = "#cedb9c"

    def evaluate(self, step: MotionStep) -> ConstraintResult:
        i_rms = rms(step.drive.current, step.t)[:, None, :]  # (K, 1, J)
        value = utilisation(i_rms, step.problem.drive.I_cont)
        return self.judge(step, np.broadcast_to(value, step.t.shape))
