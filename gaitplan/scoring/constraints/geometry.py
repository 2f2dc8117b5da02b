"""GC, the geometric constraint: the legs reach their soles (docs/model.md, "Constraints").

For both legs over the whole step, the hip-to-ankle distance |hip - ankle| must lie
in the band the legs can reach, [l_min + m_leg l, (1 - m_leg) l]: l the leg's
straight length, l_min its shortest reach (the knee bent as far as its limit
allows, |l_thigh - l_shank| for a knee that folds flat) and m_leg the leg
margin (:class:`~gaitplan.model.params.Limits`), which keeps the knee away
from both singular poses (straight and folded). ``worst`` is the largest
signed distance of |hip - ankle| outside that band over the step and both legs
[m] (negative inside: the smallest slack); the limit is 0 and the margin is
normalised by the longest reach (1 - m_leg) l. The extremes are those of the
continuous step, not only of its samples (:mod:`gaitplan.robot.reach`,
docs/model.md, "Geometric reach").

A candidate that violates GC has no motion: it skips the kinematics, and a
candidate whose kinematics fails counts as violating GC.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.robot.reach import leg_reach
from gaitplan.scoring.constraints.base import Constraint, ConstraintResult, worst_over_step

if TYPE_CHECKING:
    from gaitplan.scoring.problem import Problem
    from gaitplan.scoring.step import PatternStep


@dataclass(frozen=True)
class Geometry(Constraint):
    """GC: |hip - ankle| of both legs within their reach over the whole step [m]."""

    name: str = "geometry"
    symbol: str = "GC"
    unit: str = "m"
    limit: float | None = 0.0
    needs: str = "pattern"
    prunes: bool = True
    colour: str | None = "#c9c9c9"
    quantity: str = "|hip - ankle| outside the legs' reach (< 0: inside)"

    def scale(self, problem: Problem) -> float:
        """The longest reach (1 - m_leg) l [m]."""
        return problem.leg_reach()[1]

    def evaluate(self, step: PatternStep) -> ConstraintResult:
        # The extremes over the continuous step (robot/reach.py), not only at the samples:
        # longest, then shortest, of the left then the right leg.
        reach = leg_reach(step.problem.robot, step.pattern)
        lo, hi = step.problem.leg_reach()
        outside = np.stack(
            [v for r in (reach["left"], reach["right"]) for v in (r.longest - hi, lo - r.shortest)],
            axis=1,
        )
        when = np.stack(
            [v for r in (reach["left"], reach["right"]) for v in (r.t_longest, r.t_shortest)],
            axis=1,
        )
        problem = step.problem
        return worst_over_step(
            self.name, outside, when, self.limit_for(problem), self.scale(problem)
        )
