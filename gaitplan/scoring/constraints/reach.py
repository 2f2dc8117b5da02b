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

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from gaitplan.scoring.constraints.base import ConstraintResult
from gaitplan.scoring.constraints.geometry import Geometry

if TYPE_CHECKING:
    from gaitplan.scoring.step import PatternStep


@dataclass(frozen=True)
class WholeBodyGeometry(Geometry):
    """GC with the trunk placed by the whole-body COM of the reference posture [m]."""

    def evaluate(self, step: PatternStep) -> ConstraintResult:
        from gaitplan.scoring.dynamics import body_model

        robot = step.problem.robot
        shift = robot.com_offset - body_model(robot).reference_com  # trunk-COM frame - COM
        return super().evaluate(replace(step, com=step.com + shift))
