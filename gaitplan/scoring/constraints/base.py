"""The constraint interface: a named, limited quantity judged over a sampled step.

docs/model.md, "Constraints". A constraint is a frozen dataclass with

- ``name``: its key in results and JSON (``constraints.<name>.{ok,worst}``),
- ``symbol``: its short name in the model's vocabulary (GC, SC, FFL, YML, ...),
  shown beside the name in text output and plots,
- ``unit``: the unit of ``worst`` and ``limit``,
- ``limit``: the bound ``worst`` is compared with (``ok = worst <= limit``);
  None where the problem gives it (e.g. mu from :class:`~gaitplan.model.params.Limits`),
  see :meth:`Constraint.limit_for`,
- ``needs``: "pattern" (judged on the COM/ZMP pattern, the feet and the leg
  forces, before the kinematics) or "motion" (needs the joint angles, speeds and
  torques as well),
- ``prunes``: True when a candidate that violates it has no motion at all (the
  legs cannot reach): such candidates skip the kinematics, and a candidate whose
  kinematics fails counts as violating it,
- ``colour``: its colour in the plots (None: a palette colour by position),
- ``quantity``: what ``worst`` is, in words, for text output,

and a method ``evaluate(step) -> ConstraintResult`` batched over the K
candidates of the step (:class:`~gaitplan.scoring.step.PatternStep` or
:class:`~gaitplan.scoring.step.MotionStep`). A new constraint takes a few lines::

    @dataclass(frozen=True)
    class ComHeight(Constraint):
        name: str = "com_height"
        symbol: str = "CH"
        unit: str = "m"
        limit: float = 0.8

        def evaluate(self, step):
            return self.judge(step, step.com[..., 2])

and is used by passing ``Problem(constraints=[*DEFAULT_CONSTRAINTS, ComHeight()])``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.exceptions import ParameterError

if TYPE_CHECKING:
    from gaitplan.scoring.problem import Problem
    from gaitplan.scoring.step import PatternStep

#: What a constraint may need: the pattern only, or the motion (q, qd, tau) too.
NEEDS = ("pattern", "motion")

#: Absolute tolerance of every verdict (in the constraint's unit), for round-off of a
#: pattern that sits exactly on a limit.
TOLERANCE = 1e-9


@dataclass(frozen=True)
class ConstraintResult:
    """Outcome of one constraint over a step.

    For a batch, ``ok``, ``worst``, ``time`` and ``margin`` are (K,) arrays; for a
    single candidate (the module-level functions on an unbatched pattern) a bool
    and floats.

    Attributes:
        name: The constraint's name.
        ok: worst <= limit (up to :data:`TOLERANCE`).
        worst: The worst value over the step (unit of the constraint).
        time: Time of the worst sample in the step [s].
        limit: The limit compared with.
        margin: Normalised slack (limit - worst) / scale [-], >= 0 where it holds.
    """

    name: str
    ok: np.ndarray | bool
    worst: np.ndarray | float
    time: np.ndarray | float
    limit: float
    margin: np.ndarray | float


def worst_over_step(
    name: str,
    value: np.ndarray,
    t: np.ndarray,
    limit: float,
    scale: float | None = None,
    single: bool = False,
) -> ConstraintResult:
    """The worst (largest) of ``value`` (K, N) per candidate, with its time and verdict.

    Args:
        name: The constraint's name.
        value: The constrained quantity at every sample, (K, N).
        t: Sample times, broadcastable to ``value`` [s].
        limit: The bound on ``value``.
        scale: Normalises the margin (default ``|limit|``, 1 when the limit is 0).
        single: Return a bool and floats (K must be 1).
    """
    value = np.asarray(value, dtype=float)
    t = np.broadcast_to(np.asarray(t, dtype=float), value.shape)
    idx = np.argmax(value, axis=-1)
    worst = np.take_along_axis(value, idx[..., None], axis=-1)[..., 0]
    time = np.take_along_axis(t, idx[..., None], axis=-1)[..., 0]
    ok = worst <= limit + TOLERANCE
    if scale is None:
        scale = abs(limit) if limit != 0 else 1.0
    margin = (limit - worst) / scale
    if single:
        return ConstraintResult(
            name,
            bool(ok.reshape(-1)[0]),
            float(worst.reshape(-1)[0]),
            float(time.reshape(-1)[0]),
            float(limit),
            float(margin.reshape(-1)[0]),
        )
    return ConstraintResult(name, ok, worst, time, float(limit), margin)


@dataclass(frozen=True)
class Constraint:
    """Base of every constraint (module docstring); subclasses set the fields' defaults.

    Attributes:
        name: Key in results and JSON.
        symbol: Short name in the model's vocabulary (docs/model.md, "Constraints").
        unit: Unit of ``worst`` and ``limit``.
        limit: The bound, or None where :meth:`problem_limit` gives it.
        needs: "pattern" or "motion".
        prunes: A violating candidate has no motion (skips the kinematics).
        colour: Plot colour (any matplotlib colour), None for a palette colour.
        quantity: What ``worst`` is, in words (text output).
    """

    name: str = ""
    symbol: str = ""
    unit: str = ""
    limit: float | None = None
    needs: str = "pattern"
    prunes: bool = False
    colour: str | None = None
    quantity: str = ""

    def __post_init__(self) -> None:
        if not self.name or not self.name.isidentifier():
            raise ParameterError("constraint name", self.name, "a non-empty identifier")
        if self.needs not in NEEDS:
            raise ParameterError(f"{self.name}.needs", self.needs, " or ".join(map(repr, NEEDS)))
        if self.limit is not None and not np.isfinite(self.limit):
            raise ParameterError(f"{self.name}.limit", self.limit, "a finite number or None")

    @property
    def label(self) -> str:
        """``name (symbol)``, or the name alone, for text output and legends."""
        return f"{self.name} ({self.symbol})" if self.symbol else self.name

    def problem_limit(self, problem: Problem) -> float:
        """The limit the problem gives when ``limit`` is None (subclasses that allow it)."""
        raise ParameterError(f"{self.name}.limit", None, "a number (the problem gives none)")

    def limit_for(self, problem: Problem) -> float:
        """The limit in force for ``problem``: ``limit``, else :meth:`problem_limit`."""
        return float(self.limit) if self.limit is not None else self.problem_limit(problem)

    def scale(self, problem: Problem) -> float:
        """The margin's normalisation (default ``|limit|``, 1 for a zero limit)."""
        limit = self.limit_for(problem)
        return abs(limit) if limit != 0 else 1.0

    def judge(self, step: PatternStep, value: np.ndarray) -> ConstraintResult:
        """The result of ``value`` (K, N), the constrained quantity at each sample of ``step``."""
        problem = step.problem
        return worst_over_step(
            self.name, value, step.t, self.limit_for(problem), self.scale(problem)
        )

    def evaluate(self, step: PatternStep) -> ConstraintResult:
        """Judge the K candidates of ``step`` (a MotionStep when ``needs == "motion"``)."""
        raise NotImplementedError(f"constraint {self.name!r} defines no evaluate(step)")
