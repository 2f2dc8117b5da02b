"""Settings of the paper's studies: the model readings and the resolution of each study.

docs/model.md, "The paper's studies".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from gaitplan.exceptions import ParameterError
from gaitplan.search.optimizer import Bounds

#: Model readings of the study: name -> ModelOptions changes of the paper's model. "physical"
#: is the physical model (docs/model.md, "Physical model") on the paper's robot, with the
#: default force convention and coefficients (the printed ones are the paper model's).
READINGS: dict[str, dict] = {
    "default": {},
    "as_printed": {"force_convention": "as_printed", "coefficients": "as_printed"},
    "physical": {"model": "physical"},
}
#: The pattern methods the studies compare (Fig. 8): the proposed one and the two baselines.
BASELINES = ("natural1", "natural2")


def _grid(lo: float, hi: float, step: float) -> tuple[float, ...]:
    n = round((hi - lo) / step)
    return tuple(round(lo + i * step, 10) for i in range(n + 1))


@dataclass(frozen=True)
class StudySettings:
    """Resolution and ranges of the studies (defaults: the paper's)."""

    fig6_speeds: tuple[float, ...] = _grid(0.1, 2.0, 0.1)  # [m/s]
    fig7_speed: float = 1.7  # [m/s]
    fig7_etas: tuple[float, ...] = _grid(0.0, 0.8, 0.1)  # [-]
    fig8_speeds: tuple[float, ...] = _grid(0.4, 1.7, 0.1)  # [m/s]
    map_speed: float = 0.4  # [m/s]
    map_shape: tuple[int, int] = (48, 32)  # (n_S, n_z) of the Fig. 5 map
    slice_points: int = 61  # samples of each Fig. 5 slice
    grid_shape: tuple[int, int] = (24, 16)  # the optimiser's coarse grid (n_S, n_z)
    sens_F_v: tuple[float, ...] = (0.0, 1e-5, 1e-4)  # [N m s/rad]
    sens_regeneration: tuple[bool, ...] = (True, False)
    sens_speeds: tuple[float, ...] = (0.4, 1.0, 1.7, 2.0)  # [m/s] (2.0: is 1.7 a minimum?)
    sens_etas: tuple[float, ...] = (0.0, 0.8)  # [-], at fig7_speed
    sens_map_shape: tuple[int, int] = (24, 16)
    bounds: Bounds = field(default_factory=Bounds)
    #: readings whose eta study (Fig. 7) is also run at the map speed: under the physical
    #: model the robot does not walk at fig7_speed (its top speed is lower)
    fig7_map_readings: tuple[str, ...] = ("physical",)

    def __post_init__(self) -> None:
        for name in ("fig6_speeds", "fig8_speeds", "sens_speeds"):
            v = getattr(self, name)
            if not v or any(not (math.isfinite(x) and x > 0) for x in v):
                raise ParameterError(name, v, "a non-empty list of speeds > 0 m/s")
        for name in ("fig7_etas", "sens_etas"):
            v = getattr(self, name)
            if len(v) < 2 or any(not 0 <= x < 1 for x in v):
                raise ParameterError(name, v, "at least two eta values in [0, 1)")
        for name in ("map_shape", "grid_shape", "sens_map_shape"):
            v = getattr(self, name)
            if len(v) != 2 or min(v) < 3:
                raise ParameterError(name, v, "(n_S, n_z) with both >= 3")
        unknown = sorted(set(self.fig7_map_readings) - set(READINGS))
        if unknown:
            raise ParameterError("fig7_map_readings", unknown, f"names among {list(READINGS)}")
        if self.slice_points < 5:
            raise ParameterError("slice_points", self.slice_points, ">= 5")

    @classmethod
    def quick(cls) -> StudySettings:
        """The reduced resolution of the tests (a few seconds)."""
        return cls(
            fig6_speeds=(0.4, 1.0, 1.7),
            fig7_etas=(0.0, 0.4, 0.8),
            fig8_speeds=(0.4, 1.7),
            map_shape=(12, 8),
            slice_points=9,
            grid_shape=(8, 6),
            sens_F_v=(0.0, 1e-4),
            sens_speeds=(0.4, 1.7),
            sens_map_shape=(8, 6),
        )
