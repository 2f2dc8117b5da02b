"""What the studies record: each optimum with its per-joint energy, and each figure's numbers.

Plain frozen dataclasses of numbers (docs/model.md, "The paper's studies"); the
joint arrays have one entry per actuated joint of the problem's robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gaitplan.scoring.limits import LIMIT_NAMES
from gaitplan.search.optimizer import FeasibilityMap, Optimum

#: Energy terms: the paper's motor model (docs/model.md section 7: heat a tau^2,
#: mechanical b tau qdot, viscous c qdot^2), and under the physical model the drive's
#: parts (docs/model.md, "Physical model": heat R_a i^2, mechanical tau qd, viscous
#: F_v omega_m^2, and the gear, rotor and Coulomb parts, zero under the paper's model).
TERMS = ("heat", "mechanical", "viscous", "gear", "rotor", "coulomb")


def stopped_by(grid: FeasibilityMap | None) -> tuple[str, ...]:
    """What rules out every reachable point of an optimiser's coarse grid
    (:meth:`~gaitplan.search.optimizer.FeasibilityMap.stopped_by`; empty without a grid)."""
    return () if grid is None else grid.stopped_by()


@dataclass(frozen=True)
class OptimumRecord:
    """The optimum of one (method, variant, V, eta) with its per-joint energy.

    ``heat``, ``mechanical``, ``viscous`` and ``energy`` are per joint (order of
    ``joint_names``) [J per step]; NaN when infeasible.
    """

    method: str
    variant: str  # "sc" (SC enforced) or "sc_relaxed"
    speed: float  # V [m/s]
    eta: float  # [-]
    feasible: bool
    step_length: float  # S* [m]
    com_height: float  # z_c* [m]
    msr: float  # J* [-]
    energy_J: float  # E* [J]
    binding: tuple[str, ...]
    zmp_worst: float  # signed distance of the followed ZMP outside the allowed region [m]
    joint_names: tuple[str, ...]
    heat: np.ndarray
    mechanical: np.ndarray
    viscous: np.ndarray
    energy: np.ndarray
    gear: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rotor: np.ndarray = field(default_factory=lambda: np.zeros(0))
    coulomb: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: when infeasible: what rules out every reachable point of the grid (:func:`stopped_by`)
    stopped_by: tuple[str, ...] = ()
    #: at the optimum: each joint or actuator limit's worst value over its limit (the
    #: utilisation, 1 at the limit; the joint-position excursion [rad] for ``joint_position``)
    limits: dict[str, float] = field(default_factory=dict)

    @property
    def step_rate(self) -> float:
        """Steps per second V / S* [1/s] (NaN when infeasible)."""
        return self.speed / self.step_length if self.feasible else math.nan

    @staticmethod
    def from_optimum(
        opt: Optimum, method: str, variant: str, eta: float, n_joints: int
    ) -> OptimumRecord:
        """Record of an :class:`Optimum` evaluated with ``keep_result=True``.

        ``n_joints`` sizes the NaN joint arrays of an infeasible optimum.
        """
        r = opt.result
        nan_joints = np.full(n_joints, np.nan)

        def joints(name: str) -> np.ndarray:
            if r is None:
                return nan_joints
            v = np.asarray(getattr(r, name))
            return v if v.size else np.zeros(n_joints)

        limits = {}
        if r is not None:
            limits = {n: float(c.worst) for n, c in r.constraints.items() if n in LIMIT_NAMES}
        return OptimumRecord(
            method=method,
            variant=variant,
            speed=float(opt.speed),
            eta=float(eta),
            feasible=bool(opt.feasible),
            step_length=float(opt.step_length),
            com_height=float(opt.com_height),
            msr=float(opt.msr),
            energy_J=float(r.energy_J) if r is not None else math.nan,
            binding=tuple(opt.binding),
            zmp_worst=float(r.constraints["zmp"].worst) if r is not None else math.nan,
            joint_names=tuple(r.joint_names) if r is not None else (),
            heat=joints("joint_heat"),
            mechanical=joints("joint_mechanical"),
            viscous=joints("joint_viscous"),
            energy=joints("joint_energy"),
            gear=joints("joint_gear"),
            rotor=joints("joint_rotor"),
            coulomb=joints("joint_coulomb"),
            stopped_by=() if opt.feasible else stopped_by(opt.grid),
            limits=limits,
        )

    def msr_terms(self) -> dict[str, np.ndarray]:
        """Each term's share of J per joint, E_term / (m g S) [-] (n_joints,) each."""
        scale = self.msr / self.energy_J if self.energy_J else math.nan
        n = len(self.heat)
        return {
            t: (getattr(self, t) if getattr(self, t).size else np.zeros(n)) * scale for t in TERMS
        }


@dataclass(frozen=True)
class Fig5Study:
    """The (S, z_c) map at one speed, its MSR slices through the optimum, and the optimum.

    Map arrays are (n_z, n_S); ``ok`` maps each constraint name to where it holds.
    """

    speed: float  # [m/s]
    step_length: np.ndarray  # (n_S,) [m]
    com_height: np.ndarray  # (n_z,) [m]
    msr: np.ndarray  # (n_z, n_S) [-], NaN where the legs cannot reach
    feasible: np.ndarray  # (n_z, n_S) bool
    ok: dict[str, np.ndarray]
    optimum: OptimumRecord
    slice_S: np.ndarray  # S samples at z_c* [m]
    slice_S_msr: np.ndarray  # J there, NaN where infeasible
    slice_z: np.ndarray  # z_c samples at S* [m]
    slice_z_msr: np.ndarray  # J there, NaN where infeasible
    # J along the reach: at each S the highest z_c the legs reach (NaN where none)
    reach_S: np.ndarray = field(default_factory=lambda: np.zeros(0))  # [m]
    reach_z: np.ndarray = field(default_factory=lambda: np.zeros(0))  # [m]
    reach_msr: np.ndarray = field(default_factory=lambda: np.zeros(0))  # NaN where infeasible
    reach_msr_all: np.ndarray = field(default_factory=lambda: np.zeros(0))  # feasible or not


@dataclass(frozen=True)
class Fig6Study:
    """Optimum against speed."""

    optima: tuple[OptimumRecord, ...]


@dataclass(frozen=True)
class Fig7Study:
    """Optimum against eta at one speed (eta = 0 is the fixed-ZMP pattern).

    At eta = 0 the AZR is a point (the sole centre) and in double support the
    allowed region is the segment between the two sole centres, which the
    pattern's ZMP does not follow exactly, so SC rejects every gait;
    ``zero_relaxed`` is the eta = 0 optimum with SC relaxed (None if eta = 0 is
    not studied).
    """

    speed: float  # [m/s]
    optima: tuple[OptimumRecord, ...]
    zero_relaxed: OptimumRecord | None = None


@dataclass(frozen=True)
class Fig8Study:
    """Proposed vs the natural-ZMP baselines, each at its own optimum, per speed.

    ``baselines[(method, variant)]`` for method "natural1"/"natural2" and
    variant "sc" (SC enforced) or "sc_relaxed".
    """

    proposed: tuple[OptimumRecord, ...]
    baselines: dict[tuple[str, str], tuple[OptimumRecord, ...]]


@dataclass(frozen=True)
class ReadingStudy:
    """The four studies under one model reading."""

    name: str
    options: dict
    fig5: Fig5Study
    fig6: Fig6Study
    fig7: Fig7Study
    fig8: Fig8Study
    fig7_map: Fig7Study | None = None  # the eta study at the map speed (some readings)


@dataclass(frozen=True)
class SensitivityRow:
    """One (F_v, regeneration) of the sensitivity table (default force/coefficient reading)."""

    F_v: float  # [N m s/rad]
    regeneration: bool
    optima: tuple[OptimumRecord, ...]  # at sens_speeds, eta default
    eta_optima: tuple[OptimumRecord, ...]  # at fig7_speed, sens_etas
    zero_relaxed: OptimumRecord | None  # eta = 0 with SC relaxed
    fig5: Fig5Study  # coarse map at the map speed
    verdicts: dict  # claim -> Verdict (gaitplan.studies.verdicts)
