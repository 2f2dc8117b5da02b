"""GC for legs with mass under the physical model (docs/model.md, "Physical model").

The paper's GC (:mod:`.geometry`) places the trunk with its COM frame on the
planned COM. Under the physical model the planned COM is the whole body's, and
the trunk sits where the legs' masses put it: for the check before any IK the
trunk is placed with the whole-body COM of the reference posture on the planned
COM (the placement the dynamics starts its Newton from, within millimetres of
where it ends). A candidate whose exact placement then cannot reach still fails
GC, through the kinematics (as any IK failure does).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.robot.kinematics import leg_extension
from gaitplan.scoring.constraints.base import ConstraintResult
from gaitplan.scoring.constraints.geometry import Geometry

if TYPE_CHECKING:
    from gaitplan.scoring.step import PatternStep


@dataclass(frozen=True)
class WholeBodyGeometry(Geometry):
    """GC with the trunk placed by the whole-body COM of the reference posture [m], judged
    at the samples."""

    def evaluate(self, step: PatternStep) -> ConstraintResult:
        from gaitplan.scoring.dynamics import body_model

        robot = step.problem.robot
        com = step.com + (robot.com_offset - body_model(robot).reference_com)
        ext = np.stack(
            [
                leg_extension(robot, robot.legs["left"], com, step.left),
                leg_extension(robot, robot.legs["right"], com, step.right),
            ]
        )
        lo, hi = step.problem.leg_reach()
        return self.judge(step, np.maximum(ext.max(axis=0) - hi, lo - ext.min(axis=0)))
