"""SC, ZMP stability: the ZMP inside its allowed region (docs/model.md, "Constraints").

In single support the ZMP must lie in the AZR of the support sole, in double
support in the convex hull of both soles' AZRs. ``worst`` is the largest signed
distance of the ZMP outside that region over the step [m] (negative: the
smallest margin inside); the limit is 0 and the margin is normalised by the
sole's half length a. The region is the problem's AZR (foot eta), for every
pattern (also the fixed-ZMP baseline, whose own ZMP allowance is 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from gaitplan.model.azr import zmp_distance
from gaitplan.model.params import FootParams
from gaitplan.model.pattern import StepPattern, StepSamples
from gaitplan.scoring.constraints.base import Constraint, ConstraintResult, worst_over_step

if TYPE_CHECKING:
    from gaitplan.scoring.problem import Problem
    from gaitplan.scoring.step import PatternStep


@dataclass(frozen=True)
class ZMPStability(Constraint):
    """SC: the signed distance of the ZMP outside its allowed region [m] <= 0."""

    name: str = "zmp"
    symbol: str = "SC"
    unit: str = "m"
    limit: float | None = 0.0
    needs: str = "pattern"
    colour: str | None = "#f4a582"
    quantity: str = "ZMP distance outside its region (< 0: inside)"

    def scale(self, problem: Problem) -> float:
        """The sole's half length a [m]."""
        return problem.foot.half_length

    def evaluate(self, step: PatternStep) -> ConstraintResult:
        return self.judge(step, zmp_distance(step.samples, step.pattern, step.problem.foot))


def zmp_stability(
    samples: StepSamples, pattern: StepPattern, foot: FootParams | None = None
) -> ConstraintResult:
    """SC: the ZMP in the AZR in SSP and in the hull of both AZRs in DSP.

    worst = the largest signed distance of the ZMP outside its allowed region over
    the step [m] (negative: the smallest margin inside); limit 0. See
    :func:`~gaitplan.model.azr.zmp_distance`.
    """
    d = zmp_distance(samples, pattern, foot)
    foot = pattern.foot if foot is None else foot
    return worst_over_step("zmp", d, samples.t, 0.0, foot.half_length, pattern.single)
