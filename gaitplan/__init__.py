"""gaitplan: energy-efficient reference walking trajectories for biped robots.

An implementation of Shin and Kim, "Energy-efficient reference walking
trajectory generation using allowable ZMP region for biped robots" (ICROS
2011): a 3D-LIPM pattern whose ZMP moves inside an allowable region of the
sole, scored by the energy of geared DC motors (mechanical specific
resistance) and optimised over step length and COM height at each speed.

Typical use::

    from gaitplan import Problem, optimize
    problem = Problem()                        # the paper's robot and defaults
    result = problem.evaluate(0.4, 0.3, 0.65)  # V [m/s], S [m], z_c [m]
    best = optimize(problem, 0.4)
"""

from typing import TYPE_CHECKING

from gaitplan.exceptions import (
    GaitplanError,
    ParameterError,
    ResultFileError,
    RobotModelError,
    UnreachablePoseError,
    ViewerError,
)

__version__ = "0.1.0"

#: Where each export but the exceptions is defined. They are imported on first use
#: (PEP 562): ``import gaitplan`` and its light modules (the command line's parsers, the
#: plotting) then need neither numpy nor Pinocchio, so the main job can fork its plot
#: process before loading them; and writing a URDF needs yourdfpy (and its trimesh and
#: SciPy chain), which loading or scoring a robot does not.
_EXPORTS = {
    "METHODS": "gaitplan.model.methods",
    "make_pattern": "gaitplan.model.methods",
    "Natural1Pattern": "gaitplan.model.natural",
    "Natural2Pattern": "gaitplan.model.natural",
    "NaturalZMPPattern": "gaitplan.model.natural",
    "BipedParams": "gaitplan.model.params",
    "FootParams": "gaitplan.model.params",
    "GaitParams": "gaitplan.model.params",
    "Limits": "gaitplan.model.params",
    "MotorParams": "gaitplan.model.params",
    "GaitBatch": "gaitplan.model.pattern",
    "StepPattern": "gaitplan.model.pattern",
    "StepSamples": "gaitplan.model.pattern",
    "FixedZMPPattern": "gaitplan.model.proposed",
    "ProposedPattern": "gaitplan.model.proposed",
    "Walk": "gaitplan.model.walk",
    "walk": "gaitplan.model.walk",
    "Leg": "gaitplan.robot.biped",
    "Robot": "gaitplan.robot.biped",
    "load_paper_robot": "gaitplan.robot.biped",
    "CONSTRAINT_NAMES": "gaitplan.scoring.constraints",
    "Constraint": "gaitplan.scoring.constraints",
    "ConstraintResult": "gaitplan.scoring.constraints",
    "DEFAULT_CONSTRAINTS": "gaitplan.scoring.constraints",
    "PowerCoefficients": "gaitplan.scoring.energy",
    "power_coefficients": "gaitplan.scoring.energy",
    "EvalResult": "gaitplan.scoring.problem",
    "ModelOptions": "gaitplan.scoring.problem",
    "Problem": "gaitplan.scoring.problem",
    "Scores": "gaitplan.scoring.problem",
    "evaluate": "gaitplan.scoring.problem",
    "Bounds": "gaitplan.search.results",
    "FeasibilityMap": "gaitplan.search.results",
    "Optimum": "gaitplan.search.results",
    "feasibility_map": "gaitplan.search.optimizer",
    "optimize": "gaitplan.search.optimizer",
    "FeasibilityMapJob": "gaitplan.search.runner",
    "OptimizeJob": "gaitplan.search.runner",
    "make_executor": "gaitplan.search.runner",
    "run_jobs": "gaitplan.search.runner",
    "paper_biped_urdf": "gaitplan.robot.urdf",
    "write_urdf": "gaitplan.robot.urdf",
}

if TYPE_CHECKING:  # the same names, for type checkers and editors
    from gaitplan.model.methods import METHODS, make_pattern
    from gaitplan.model.natural import Natural1Pattern, Natural2Pattern, NaturalZMPPattern
    from gaitplan.model.params import BipedParams, FootParams, GaitParams, Limits, MotorParams
    from gaitplan.model.pattern import GaitBatch, StepPattern, StepSamples
    from gaitplan.model.proposed import FixedZMPPattern, ProposedPattern
    from gaitplan.model.walk import Walk, walk
    from gaitplan.robot.biped import Leg, Robot, load_paper_robot
    from gaitplan.robot.urdf import paper_biped_urdf, write_urdf
    from gaitplan.scoring.constraints import (
        CONSTRAINT_NAMES,
        DEFAULT_CONSTRAINTS,
        Constraint,
        ConstraintResult,
    )
    from gaitplan.scoring.energy import PowerCoefficients, power_coefficients
    from gaitplan.scoring.problem import EvalResult, ModelOptions, Problem, Scores, evaluate
    from gaitplan.search.optimizer import feasibility_map, optimize
    from gaitplan.search.results import Bounds, FeasibilityMap, Optimum
    from gaitplan.search.runner import FeasibilityMapJob, OptimizeJob, make_executor, run_jobs


def __getattr__(name: str):
    """Import an export of ``_EXPORTS`` when first asked for (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'gaitplan' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


__all__ = [
    "CONSTRAINT_NAMES",
    "DEFAULT_CONSTRAINTS",
    "METHODS",
    "BipedParams",
    "Bounds",
    "Constraint",
    "ConstraintResult",
    "EvalResult",
    "FeasibilityMap",
    "FeasibilityMapJob",
    "FixedZMPPattern",
    "FootParams",
    "GaitBatch",
    "GaitParams",
    "GaitplanError",
    "Leg",
    "Limits",
    "ModelOptions",
    "MotorParams",
    "Natural1Pattern",
    "Natural2Pattern",
    "NaturalZMPPattern",
    "OptimizeJob",
    "Optimum",
    "ParameterError",
    "PowerCoefficients",
    "Problem",
    "ProposedPattern",
    "ResultFileError",
    "Robot",
    "RobotModelError",
    "Scores",
    "StepPattern",
    "StepSamples",
    "UnreachablePoseError",
    "ViewerError",
    "Walk",
    "evaluate",
    "feasibility_map",
    "load_paper_robot",
    "make_executor",
    "make_pattern",
    "optimize",
    "paper_biped_urdf",
    "power_coefficients",
    "run_jobs",
    "walk",
    "write_urdf",
]
