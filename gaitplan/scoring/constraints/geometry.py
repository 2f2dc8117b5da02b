"""GC, the geometric constraint: the legs reach their soles (docs/model.md, "Constraints").

For both legs at every sample, the hip-to-ankle distance |hip - ankle| must lie
in the band the legs can reach, [l_min + m_leg l, (1 - m_leg) l]: l the leg's
straight length, l_min its shortest reach (the knee bent as far as its limit
allows, |l_thigh - l_shank| for a knee that folds flat) and m_leg the leg
margin (:class:`~gaitplan.model.params.Limits`), which keeps the knee away
from both singular poses (straight and folded). ``worst`` is the largest
signed distance of |hip - ankle| outside that band over the step and both legs
[m] (negative inside: the smallest slack); the limit is 0 and the margin is
normalised by the longest reach (1 - m_leg) l.

A candidate that violates GC has no motion: it skips the kinematics, and a
candidate whose kinematics fails counts as violating GC.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.robot.kinematics import leg_extension
from gaitplan.scoring.constraints.base import Constraint, ConstraintResult

if TYPE_CHECKING:
    from gaitplan.scoring.problem import Problem
    from gaitplan.scoring.step import PatternStep


@dataclass(frozen=True)
class Geometry(Constraint):
    """GC: |hip - ankle| of both legs within their reach at every sample [m]."""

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
        robot = step.problem.robot
        ext = np.stack(
            [
                leg_extension(robot, robot.legs["left"], step.com, step.left),
                leg_extension(robot, robot.legs["right"], step.com, step.right),
            ]
        )
        lo, hi = step.problem.leg_reach()
        outside = np.maximum(ext.max(axis=0) - hi, lo - ext.min(axis=0))
        return self.judge(step, outside)
