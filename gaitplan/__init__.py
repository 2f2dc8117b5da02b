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

from gaitplan.exceptions import (
    GaitplanError,
    ParameterError,
    ResultFileError,
    RobotModelError,
    UnreachablePoseError,
    ViewerError,
)
from gaitplan.model.methods import METHODS, make_pattern
from gaitplan.model.natural import Natural1Pattern, Natural2Pattern, NaturalZMPPattern
from gaitplan.model.params import BipedParams, FootParams, GaitParams, Limits, MotorParams
from gaitplan.model.pattern import GaitBatch, StepPattern, StepSamples
from gaitplan.model.proposed import FixedZMPPattern, ProposedPattern
from gaitplan.model.walk import Walk, walk
from gaitplan.robot.biped import Leg, Robot, load_paper_robot
from gaitplan.scoring.constraints import (
    CONSTRAINT_NAMES,
    DEFAULT_CONSTRAINTS,
    Constraint,
    ConstraintResult,
)
from gaitplan.scoring.energy import PowerCoefficients, power_coefficients
from gaitplan.scoring.problem import EvalResult, ModelOptions, Problem, Scores, evaluate
from gaitplan.search.optimizer import (
    Bounds,
    FeasibilityMap,
    Optimum,
    feasibility_map,
    optimize,
)
from gaitplan.search.runner import FeasibilityMapJob, OptimizeJob, make_executor, run_jobs

__version__ = "0.1.0"

#: Exports imported on first use: writing a URDF needs yourdfpy (and its trimesh
#: and SciPy chain), which loading or scoring a robot does not.
_LAZY = {"paper_biped_urdf": "gaitplan.robot.urdf", "write_urdf": "gaitplan.robot.urdf"}


def __getattr__(name: str):
    """Import the exports of ``_LAZY`` when first asked for (PEP 562)."""
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'gaitplan' has no attribute {name!r}")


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
