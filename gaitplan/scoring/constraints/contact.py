"""SC, FFL and YML on the multibody contact wrenches (docs/model.md, "Physical model").

Under the physical model a robot whose legs have mass is judged on the ground
wrenches that its whole-body dynamics needs
(:mod:`gaitplan.scoring.dynamics`), not on the pattern's lumped force: the
same names, symbols and limits as the paper's constraints.

- SC (``zmp``): the multibody ZMP, the centre of pressure of the total ground
  wrench, inside the AZR (SSP) or the hull of both AZRs (DSP) [m], limit 0.
- FFL (``friction``): per foot in contact, |f_xy| / f_z <= mu [-].
- YML (``yaw``): per foot, |m_z| about its sole centre <= Y_max [N m].
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.model.azr import zmp_distance
from gaitplan.scoring.constraints.base import ConstraintResult
from gaitplan.scoring.constraints.friction import Friction
from gaitplan.scoring.constraints.yaw import YawMoment
from gaitplan.scoring.constraints.zmp import ZMPStability

if TYPE_CHECKING:
    from gaitplan.scoring.step import MotionStep


@dataclass(frozen=True)
class MultibodyZMP(ZMPStability):
    """SC on the multibody ZMP [m] <= 0."""

    quantity: str = "multibody ZMP distance outside its region (< 0: inside)"
    needs: str = "motion"

    def evaluate(self, step: MotionStep) -> ConstraintResult:
        zmp = step.body.zmp
        state = replace(step.samples.state, p=zmp[..., 0], q=zmp[..., 1])
        samples = replace(step.samples, state=state)
        return self.judge(step, zmp_distance(samples, step.pattern, step.problem.foot))


def _wrenches(step: MotionStep) -> np.ndarray:
    """(2, K, N, 6): the left and right soles' ground wrenches."""
    return np.stack([step.body.wrench_left, step.body.wrench_right])


@dataclass(frozen=True)
class ContactFriction(Friction):
    """FFL per foot: |f_xy| / f_z <= mu [-] where the foot carries load."""

    quantity: str = "max |f_xy| / f_z of a sole"
    needs: str = "motion"

    def evaluate(self, step: MotionStep) -> ConstraintResult:
        w = _wrenches(step)
        fz = w[..., 2]
        fxy = np.hypot(w[..., 0], w[..., 1])
        loaded = (fz != 0.0) | (fxy != 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(fz > 0.0, fxy / fz, np.inf)  # a pulling foot slips at once
        ratio = np.where(loaded, ratio, 0.0)
        return self.judge(step, ratio.max(axis=0))


@dataclass(frozen=True)
class ContactYaw(YawMoment):
    """YML per foot: |m_z| about the sole centre <= Y_max [N m]."""

    quantity: str = "max |yaw moment| about a sole centre"
    needs: str = "motion"

    def evaluate(self, step: MotionStep) -> ConstraintResult:
        return self.judge(step, np.abs(_wrenches(step)[..., 5]).max(axis=0))
