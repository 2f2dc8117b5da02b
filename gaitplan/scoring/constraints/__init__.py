"""The constraints of a gait, one module each, and their registry (docs/model.md, "Constraints").

:data:`DEFAULT_CONSTRAINTS` is the one list of the model's constraints, in the
paper's order: GC (:mod:`.geometry`), SC (:mod:`.zmp`), FFL (:mod:`.friction`)
and YML (:mod:`.yaw`). A :class:`~gaitplan.scoring.problem.Problem` holds a list
of constraints (this one by default); the scorer, the optimiser, the CLI and the
plots iterate that list. The interface is in :mod:`.base`.
"""

from gaitplan.scoring.constraints.base import (
    Constraint,
    ConstraintResult,
    worst_over_step,
)
from gaitplan.scoring.constraints.friction import Friction
from gaitplan.scoring.constraints.geometry import Geometry
from gaitplan.scoring.constraints.yaw import YawMoment
from gaitplan.scoring.constraints.zmp import ZMPStability

#: The model's constraints, in the paper's order (section II.2): GC, SC, FFL, YML.
DEFAULT_CONSTRAINTS: tuple[Constraint, ...] = (Geometry(), ZMPStability(), Friction(), YawMoment())

#: Their names (the keys of results and JSON).
CONSTRAINT_NAMES: tuple[str, ...] = tuple(c.name for c in DEFAULT_CONSTRAINTS)

__all__ = [
    "CONSTRAINT_NAMES",
    "DEFAULT_CONSTRAINTS",
    "Constraint",
    "ConstraintResult",
    "Friction",
    "Geometry",
    "YawMoment",
    "ZMPStability",
    "worst_over_step",
]
