"""FFL, the friction limit: the leg force inside the friction cone (docs/model.md, "Constraints").

The horizontal over vertical leg force ratio |F_h| / F_z = sqrt(xdd^2 + ydd^2) / g
for F = m (xdd, ydd, g); ``worst`` is its largest value over the step [-], the
limit the friction coefficient mu (:class:`~gaitplan.model.params.Limits`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.model.params import Limits
from gaitplan.model.pattern import StepPattern, StepSamples
from gaitplan.scoring.constraints.base import Constraint, ConstraintResult, worst_over_step

if TYPE_CHECKING:
    from gaitplan.scoring.problem import Problem
    from gaitplan.scoring.step import PatternStep


@dataclass(frozen=True)
class Friction(Constraint):
    """FFL: sqrt(xdd^2 + ydd^2) / g <= mu at every sample [-]."""

    name: str = "friction"
    symbol: str = "FFL"
    unit: str = "-"
    limit: float | None = None
    needs: str = "pattern"
    colour: str | None = "#92c5de"
    quantity: str = "max |horizontal COM acceleration| / g"

    def problem_limit(self, problem: Problem) -> float:
        """mu of the problem's limits [-]."""
        return problem.limits.mu

    def evaluate(self, step: PatternStep) -> ConstraintResult:
        return self.judge(step, friction_ratio(step.samples, step.problem.gravity))


def friction_ratio(samples: StepSamples, gravity: float) -> np.ndarray:
    """|F_h| / F_z = sqrt(xdd^2 + ydd^2) / g at every sample, (K, N) [-]."""
    st = samples.state
    ratio = st.xdd * st.xdd
    tmp = st.ydd * st.ydd
    ratio += tmp
    np.sqrt(ratio, out=ratio)
    ratio /= gravity
    return ratio


def friction(
    samples: StepSamples, pattern: StepPattern, limits: Limits | None = None
) -> ConstraintResult:
    """FFL: worst = max sqrt(xdd^2 + ydd^2) / g over the step [-]; limit mu.

    The horizontal over vertical leg force ratio, |F_h| / F_z, for F = m (xdd, ydd, g).
    """
    limits = Limits() if limits is None else limits
    ratio = friction_ratio(samples, pattern.gait.gravity)
    return worst_over_step("friction", ratio, samples.t, limits.mu, single=pattern.single)
