"""YML, the yaw moment limit (docs/model.md, "Constraints").

M_z = ((r_zmp - c) x F) . z [N m], c the centre of the support leg's sole (in
double support: of the sole of the leg with the larger share); ``worst`` is the
largest |M_z| over the step, the limit Y_max (:class:`~gaitplan.model.params.Limits`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.model.forces import check_convention, check_mass, support_share
from gaitplan.model.params import Limits
from gaitplan.model.pattern import DSP_FIRST, SSP, StepPattern, StepSamples
from gaitplan.scoring.constraints.base import Constraint, ConstraintResult, worst_over_step

if TYPE_CHECKING:
    from gaitplan.scoring.problem import Problem
    from gaitplan.scoring.step import PatternStep


@dataclass(frozen=True)
class YawMoment(Constraint):
    """YML: |M_z| <= Y_max at every sample [N m]."""

    name: str = "yaw"
    symbol: str = "YML"
    unit: str = "N m"
    limit: float | None = None
    needs: str = "pattern"
    colour: str | None = "#b2abd2"
    quantity: str = "max |yaw moment|"

    def problem_limit(self, problem: Problem) -> float:
        """Y_max of the problem's limits [N m]."""
        return problem.limits.yaw_max

    def evaluate(self, step: PatternStep) -> ConstraintResult:
        p = step.problem
        mz = yaw_moment_values(
            step.samples, step.pattern, p.robot.mass, p.options.force_convention, step.share
        )
        return self.judge(step, np.abs(mz))


def yaw_moment_values(
    samples: StepSamples,
    pattern: StepPattern,
    mass: float,
    convention: str = "physical",
    share: np.ndarray | None = None,
) -> np.ndarray:
    """M_z = ((r_zmp - c) x F) . z = (p - c_x) F_y - (q - c_y) F_x at every sample [N m].

    c is the support sole's centre (0, W/2) in SSP; in DSP it is the centre of the
    sole of the leg with the larger share (the support leg when w >= 1/2, otherwise
    the other foot at (-+S, -W/2)). F is :func:`~gaitplan.model.forces.com_force` with
    ``convention`` (the two conventions give M_z of opposite signs, equal |M_z|).
    """
    g = pattern.gait
    st = samples.state
    check_convention(convention)
    check_mass(mass)
    # F_x, F_y = sign (xdd, ydd): com_force without building the (K, N, 3) array.
    sign = mass if convention == "physical" else -mass
    if share is None:
        share = support_share(pattern, samples)
    other = (samples.phase != SSP) & (share < 0.5)
    half_w = 0.5 * g.step_width
    if not other.any():  # c = (0, W/2) at every sample (always so when w >= 1/2)
        mz = st.p * st.ydd
        lever_y = st.q - half_w
        lever_y *= st.xdd
        mz -= lever_y
        mz *= sign
        return mz
    s = g.step_length
    cx = np.where(other, np.where(samples.phase == DSP_FIRST, -s, s), 0.0)
    cy = np.where(other, -half_w, half_w)
    return sign * ((st.p - cx) * st.ydd - (st.q - cy) * st.xdd)


def yaw_moment(
    samples: StepSamples,
    pattern: StepPattern,
    mass: float,
    limits: Limits | None = None,
    convention: str = "physical",
    share: np.ndarray | None = None,
) -> ConstraintResult:
    """YML (docs/model.md, "Constraints"): worst = max |M_z| over the step [N m]; limit Y_max.

    Args:
        samples: The sampled step.
        pattern: Its pattern.
        mass: Total mass m [kg].
        limits: Y_max (default :class:`~gaitplan.model.params.Limits`).
        convention: ``force_convention`` of the leg force ("physical" or "as_printed").
        share: The support share w (K, N) if already computed.
    """
    limits = Limits() if limits is None else limits
    mz = yaw_moment_values(samples, pattern, mass, convention, share)
    return worst_over_step("yaw", np.abs(mz), samples.t, limits.yaw_max, single=pattern.single)
