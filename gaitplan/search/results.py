"""The optimiser's results: the search box, the Fig. 5 map and the optimum at one speed.

They import only numpy, so that a process that only reads or draws them (the main job's
plot process) unpickles them without loading the scoring pipeline. Also exported by
:mod:`gaitplan.search.optimizer` and :mod:`gaitplan`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.exceptions import ParameterError

if TYPE_CHECKING:
    from gaitplan.scoring.constraints import Constraint
    from gaitplan.scoring.problem import EvalResult


@dataclass(frozen=True)
class Bounds:
    """Search box for the optimiser [m]."""

    step_length: tuple[float, float] = (0.05, 1.2)  # S [m]
    com_height: tuple[float, float] = (0.35, 0.85)  # z_c [m]

    def __post_init__(self) -> None:
        for name in ("step_length", "com_height"):
            lo, hi = (float(v) for v in getattr(self, name))
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
                raise ParameterError(name, (lo, hi), "0 < lower < upper")
            object.__setattr__(self, name, (lo, hi))


@dataclass(frozen=True)
class FeasibilityMap:
    """Scores of a grid over (S, z_c): arrays (n_z, n_S), the paper's Fig. 5.

    ``msr`` is NaN where the legs cannot reach (GC violated: no torque exists).
    ``ok`` maps each constraint name, in the problem's order, to where it holds;
    ``constraints`` are those constraints (for their symbols and colours; empty
    when the map was rebuilt from its data alone).
    """

    speed: float  # [m/s]
    step_length: np.ndarray  # (n_S,) [m]
    com_height: np.ndarray  # (n_z,) [m]
    msr: np.ndarray  # (n_z, n_S) [-]
    feasible: np.ndarray  # (n_z, n_S) bool
    ok: dict[str, np.ndarray]  # name -> (n_z, n_S) bool
    constraints: tuple[Constraint, ...] = ()

    def cut_by(self) -> np.ndarray:
        """Per grid point, the index in ``ok`` (its order) of the first one violated (-1: none)."""
        stack = np.stack([~v for v in self.ok.values()])
        first = np.argmax(stack, axis=0)
        return np.where(stack.any(axis=0), first, -1)

    def stopped_by(self) -> tuple[str, ...]:
        """The constraints that rule out every point of the map that the legs reach.

        Those that, each on its own, rule out every point the legs reach and the other
        constraints allow (dropping it alone would leave a gait), else every constraint
        violated somewhere the legs reach; empty when a point is feasible. The legs reach
        where the pruning constraints hold (geometry, for a map rebuilt from its data).
        """
        if self.feasible.any():
            return ()
        ok = self.ok
        pruning = {c.name for c in self.constraints if c.prunes} or {"geometry"} & set(ok)
        reach = np.logical_and.reduce([ok[n] for n in pruning]) if pruning else True
        judged = [n for n in ok if n not in pruning]
        out = []
        for name in judged:
            others = np.logical_and.reduce([reach, *(ok[n] for n in judged if n != name)])
            if np.any(others) and not np.any(others & ok[name]):
                out.append(name)
        if not out:
            out = [n for n in judged if not np.all(ok[n] | ~reach)]
        return tuple(out)


@dataclass(frozen=True)
class Optimum:
    """The feasible minimum of J at one speed.

    When nothing in the bounds is feasible, ``feasible`` is False, the optimum
    fields are NaN and ``message`` says so.
    """

    speed: float  # [m/s]
    feasible: bool
    step_length: float  # S* [m]
    com_height: float  # z_c* [m]
    msr: float  # J* [-]
    binding: tuple[str, ...]  # constraints or bounds that stop a better J
    grid: FeasibilityMap
    result: EvalResult | None = None  # the optimum, with its trajectories
    message: str = ""
    n_evaluations: int = 0

    @property
    def period(self) -> float:
        """Step time T = S* / V [s]."""
        return self.step_length / self.speed

    def summary(self) -> dict:
        """The optimum as a JSON-ready dict."""
        from gaitplan.scoring.results import json_number

        return {
            "speed": self.speed,
            "feasible": self.feasible,
            "step_length": json_number(self.step_length),
            "com_height": json_number(self.com_height),
            "step_time": json_number(self.period),
            "msr": json_number(self.msr),
            "binding": list(self.binding),
            "message": self.message,
            "n_evaluations": self.n_evaluations,
        }
