"""The studies as typed jobs of the sweep runner, keyed so that equal work runs once.

A :class:`StudyProblem` names a problem by what the studies change in it (the
reading's force convention and coefficients, the method, eta, F_v and
regeneration); it builds that problem from the base one. Jobs are frozen
dataclasses naming their :class:`StudyProblem`: two equal jobs are the same
work, so a :class:`StudyPlan` keeps one of each, whichever study asked first
(docs/model.md, "The paper's studies").

Baselines (methods 1 and 2 of Fig. 8): their smoothed ZMP leaves the AZR at
touch-down for S > 2 eta a / (1 - T_ds/T) (docs/natural_zmp.md), so they are
scored twice (:class:`BothVariantsJob`): with SC enforced (the main result) and
with SC relaxed (:class:`SCRelaxedProblem`: the ZMP stability constraint is not
checked; the reference ZMP is inside the allowed region by construction, and
the excursion of the followed ZMP at the optimum is reported as ``zmp_worst``).
The relaxed optimum is computed first; when it satisfies SC it is also the
SC-enforced optimum (the SC-feasible set is a subset of the relaxed one) and is
reused.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from concurrent.futures import Executor
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from gaitplan.model.params import MotorParams
from gaitplan.scoring.problem import Problem, Scores
from gaitplan.search.optimizer import Bounds
from gaitplan.search.runner import OptimizeJob, run_jobs
from gaitplan.studies.records import (
    Fig5Study,
    Fig6Study,
    Fig7Study,
    Fig8Study,
    OptimumRecord,
    ReadingStudy,
    SensitivityRow,
)
from gaitplan.studies.settings import BASELINES, READINGS, StudySettings
from gaitplan.studies.verdicts import (
    claim1_verdict,
    claim2_verdict,
    claim3_verdict,
    eta_arrays,
    fig5_numbers,
    sweep_arrays,
)


class SCRelaxedProblem(Problem):
    """A problem whose ZMP stability constraint (SC) is not enforced.

    ``score`` reports SC as satisfied (margin 1) so that neither the feasible
    set nor the optimiser sees it; ``worst["zmp"]`` keeps the true excursion. Every
    other constraint of the problem (under the physical model its joint and actuator
    limits too) still counts, and so does a finite MSR.
    """

    @classmethod
    def of(cls, problem: Problem) -> SCRelaxedProblem:
        """The same problem with SC relaxed."""
        return cls(**problem.arguments())

    def score(self, speed: float, S, z) -> Scores:
        s = super().score(speed, S, z)
        ok = {**s.ok, "zmp": np.ones_like(s.ok["zmp"])}
        margin = {**s.margin, "zmp": np.ones_like(s.margin["zmp"])}
        feasible = np.logical_and.reduce([*ok.values(), np.isfinite(s.msr)])
        return replace(s, ok=ok, margin=margin, feasible=feasible)


@dataclass(frozen=True)
class StudyProblem:
    """A problem of the studies: the base problem with these changes (a public, typed key).

    Attributes:
        force_convention, coefficients: The reading's model options.
        model: "paper" or "physical" (the reading's model; under "physical" the robot's
            physical motors, bus and limits, docs/model.md, "Physical model").
        method: The pattern method.
        eta: The ZMP allowance [-].
        F_v: Motor viscous friction of every joint [N m s/rad]; None keeps the base's.
        regeneration: Whether braking returns energy.
    """

    force_convention: str
    coefficients: str
    method: str
    eta: float
    F_v: float | None
    regeneration: bool
    model: str = "paper"

    @classmethod
    def of(cls, base: Problem, reading: str = "default", **changes) -> StudyProblem:
        """The key of ``base`` under ``reading`` (a name of READINGS) with ``changes``."""
        o = replace(base.options, **READINGS[reading])
        key = cls(o.force_convention, o.coefficients, o.method, base.foot.eta, None,
                  o.regeneration, o.model)  # fmt: skip
        return replace(key, **changes)

    def build(self, base: Problem) -> Problem:
        """``base`` with the changes of this key."""
        p = base.replace(foot=replace(base.foot, eta=float(self.eta))).with_options(
            force_convention=self.force_convention,
            coefficients=self.coefficients,
            method=self.method,
            regeneration=self.regeneration,
            model=self.model,
        )
        if self.F_v is None:
            return p
        motors = p.motors
        if isinstance(motors, MotorParams):
            motors = replace(motors, F_v=float(self.F_v))
        else:
            motors = [replace(m, F_v=float(self.F_v)) for m in motors]
        return p.replace(motors=motors)


def _record(problem: Problem, job: OptimizeJob, variant: str) -> OptimumRecord:
    return OptimumRecord.from_optimum(
        job.run(problem),
        problem.options.method,
        variant,
        problem.foot.eta,
        len(problem.joint_names),
    )


@dataclass(frozen=True)
class RecordJob:
    """The optimum (SC enforced) of a study problem at one speed, as a record."""

    problem_key: StudyProblem
    speed: float  # [m/s]
    bounds: Bounds
    grid_shape: tuple[int, int]

    def run(self, problem: Problem) -> OptimumRecord:
        job = OptimizeJob(self.problem_key, self.speed, self.bounds, self.grid_shape)
        return _record(problem, job, "sc")


@dataclass(frozen=True)
class BothVariantsJob:
    """The optimum with SC enforced and with SC relaxed: (strict, relaxed) records."""

    problem_key: StudyProblem
    speed: float  # [m/s]
    bounds: Bounds
    grid_shape: tuple[int, int]

    def run(self, problem: Problem) -> tuple[OptimumRecord, OptimumRecord]:
        job = OptimizeJob(self.problem_key, self.speed, self.bounds, self.grid_shape)
        relaxed = _record(SCRelaxedProblem.of(problem), job, "sc_relaxed")
        if relaxed.feasible and relaxed.zmp_worst <= 0.0:
            return replace(relaxed, variant="sc"), relaxed
        return _record(problem, job, "sc"), relaxed


@dataclass(frozen=True)
class Fig5Job:
    """The (S, z_c) map at one speed, the optimum there and J along S and z_c through it."""

    problem_key: StudyProblem
    speed: float  # [m/s]
    bounds: Bounds
    grid_shape: tuple[int, int]
    map_shape: tuple[int, int]  # (n_S, n_z)
    slice_points: int

    def run(self, problem: Problem) -> Fig5Study:
        from gaitplan.search.optimizer import feasibility_map

        rec = RecordJob(self.problem_key, self.speed, self.bounds, self.grid_shape).run(problem)
        (s_lo, s_hi), (z_lo, z_hi) = self.bounds.step_length, self.bounds.com_height
        grid = feasibility_map(
            problem,
            rec.speed,
            np.linspace(s_lo, s_hi, self.map_shape[0]),
            np.linspace(z_lo, z_hi, self.map_shape[1]),
        )
        n = self.slice_points
        sS, sz = np.linspace(s_lo, s_hi, n), np.linspace(z_lo, z_hi, n)
        if rec.feasible:  # the slices pass through the optimum itself
            sS = np.unique(np.append(sS, rec.step_length))
            sz = np.unique(np.append(sz, rec.com_height))
            a = problem.score(rec.speed, sS, np.full(sS.size, rec.com_height))
            b = problem.score(rec.speed, np.full(sz.size, rec.step_length), sz)
            mS = np.where(a.feasible, a.msr, np.nan)
            mz = np.where(b.feasible, b.msr, np.nan)
        else:
            mS = mz = np.full(n, np.nan)
        rS = np.linspace(s_lo, s_hi, n)
        if rec.feasible:
            rS = np.unique(np.append(rS, rec.step_length))
        rz = reach_top(problem, rec.speed, rS, z_lo, z_hi)
        reach = np.isfinite(rz)
        r_all = np.full(rS.size, np.nan)
        r_feas = np.full(rS.size, np.nan)
        if reach.any():
            c = problem.score(rec.speed, rS[reach], rz[reach])
            r_all[reach] = c.msr
            r_feas[reach] = np.where(c.feasible, c.msr, np.nan)
        return Fig5Study(
            speed=rec.speed,
            step_length=grid.step_length,
            com_height=grid.com_height,
            msr=grid.msr,
            feasible=grid.feasible,
            ok=dict(grid.ok),
            optimum=rec,
            slice_S=sS,
            slice_S_msr=mS,
            slice_z=sz,
            slice_z_msr=mz,
            reach_S=rS,
            reach_z=rz,
            reach_msr=r_feas,
            reach_msr_all=r_all,
        )


def reach_top(
    problem: Problem, speed: float, S: np.ndarray, z_lo: float, z_hi: float, iters: int = 48
) -> np.ndarray:
    """The highest z_c in [z_lo, z_hi] at which the legs reach, for each S [m] (NaN: none).

    Bisection on the pruning constraints' margin (GC; pattern only, no kinematics),
    which is >= 0 from z_lo up to the reach's top; ``iters`` halvings of the interval.
    """
    S = np.asarray(S, dtype=float)
    lo, hi = np.full(S.size, float(z_lo)), np.full(S.size, float(z_hi))
    ok_lo = problem.reach_margin(speed, S, lo) >= 0.0
    top = problem.reach_margin(speed, S, hi) >= 0.0
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        ok = problem.reach_margin(speed, S, mid) >= 0.0
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return np.where(top, float(z_hi), np.where(ok_lo, lo, np.nan))


StudyJob = RecordJob | BothVariantsJob | Fig5Job


@dataclass(frozen=True)
class Pick:
    """Where an optimum record comes from: a job and which part of its result.

    ``part``: "record" (a RecordJob), "optimum" (the optimum of a Fig5Job),
    "strict" or "relaxed" (of a BothVariantsJob).
    """

    job: StudyJob
    part: str = "record"

    def of(self, results: Mapping[StudyJob, Any]) -> OptimumRecord:
        r = results[self.job]
        if self.part == "record":
            return r
        if self.part == "optimum":
            return r.optimum
        return r[0] if self.part == "strict" else r[1]


@dataclass
class StudyPlan:
    """The problems and the distinct jobs of a set of studies on one base problem."""

    base: Problem
    settings: StudySettings
    problems: dict[StudyProblem, Problem] = field(default_factory=dict)
    jobs: dict[StudyJob, None] = field(default_factory=dict)  # insertion-ordered set

    def add(self, job: StudyJob) -> StudyJob:
        """Add ``job`` unless an equal one is there; returns the one kept."""
        if job.problem_key not in self.problems:
            self.problems[job.problem_key] = job.problem_key.build(self.base)
        self.jobs.setdefault(job, None)
        return job

    def _kw(self) -> dict:
        return {"bounds": self.settings.bounds, "grid_shape": self.settings.grid_shape}

    def map_job(self, key: StudyProblem, map_shape: tuple[int, int]) -> Fig5Job:
        """The Fig. 5 job of ``key`` at the map speed; an existing map of ``key`` is reused."""
        cfg = self.settings
        for job in self.jobs:
            if isinstance(job, Fig5Job) and job.problem_key == key and job.speed == cfg.map_speed:
                return job
        return self.add(Fig5Job(key, cfg.map_speed, **self._kw(), map_shape=map_shape,
                                slice_points=cfg.slice_points))  # fmt: skip

    def optimum(self, key: StudyProblem, speed: float, fig5: Fig5Job | None = None) -> Pick:
        """The SC-enforced optimum of ``key`` at ``speed``: from the map job at the map speed,
        from the two-variant job at eta = 0 (a point AZR, also scored with SC relaxed)."""
        if fig5 is not None and fig5.problem_key == key and fig5.speed == speed:
            return Pick(fig5, "optimum")
        if key.eta == 0.0:
            return Pick(self.add(BothVariantsJob(key, speed, **self._kw())), "strict")
        return Pick(self.add(RecordJob(key, speed, **self._kw())))

    def run(
        self,
        executor: Executor | None = None,
        progress: Callable[[int, int, Any, Any], None] | None = None,
    ) -> dict[StudyJob, Any]:
        """Run every job through the sweep runner (long jobs first); ``{job: result}``."""
        jobs = sorted(self.jobs, key=lambda j: not isinstance(j, BothVariantsJob))
        results = run_jobs(jobs, self.problems, executor, progress=progress)
        return dict(zip(jobs, results, strict=True))


@dataclass(frozen=True)
class ReadingPlan:
    """Which job gives each number of the four studies under one reading."""

    name: str
    options: dict
    fig5: Fig5Job
    fig6: tuple[Pick, ...]
    fig7_speed: float
    fig7: tuple[Pick, ...]
    fig7_zero: Pick | None
    fig8: tuple[Pick, ...]
    baselines: dict[tuple[str, str], tuple[Pick, ...]]
    fig7_map_speed: float | None = None
    fig7_map: tuple[Pick, ...] = ()
    fig7_map_zero: Pick | None = None

    def assemble(self, results: Mapping[StudyJob, Any]) -> ReadingStudy:
        """The :class:`ReadingStudy` from the plan's results."""

        def get(picks):
            return tuple(p.of(results) for p in picks)

        fig7 = Fig7Study(
            self.fig7_speed,
            get(self.fig7),
            self.fig7_zero.of(results) if self.fig7_zero is not None else None,
        )
        fig8 = Fig8Study(get(self.fig8), {k: get(v) for k, v in self.baselines.items()})
        fig7_map = None
        if self.fig7_map_speed is not None:
            zero = self.fig7_map_zero
            fig7_map = Fig7Study(
                self.fig7_map_speed, get(self.fig7_map), zero.of(results) if zero else None
            )
        return ReadingStudy(
            self.name,
            self.options,
            results[self.fig5],
            Fig6Study(get(self.fig6)),
            fig7,
            fig8,
            fig7_map,
        )


def plan_reading(plan: StudyPlan, name: str) -> ReadingPlan:
    """Add the jobs of Figs. 5-8 under the reading ``name`` (of READINGS) to ``plan``."""
    cfg = plan.settings
    key = StudyProblem.of(plan.base, name, method="proposed")
    fig5 = plan.map_job(key, cfg.map_shape)

    def prop(V: float, eta: float | None = None) -> Pick:
        k = key if eta is None else replace(key, eta=float(eta))
        return plan.optimum(k, V, fig5)

    baselines: dict[tuple[str, str], tuple[Pick, ...]] = {}
    for m in BASELINES:
        jobs = [
            plan.add(BothVariantsJob(replace(key, method=m), V, cfg.bounds, cfg.grid_shape))
            for V in cfg.fig8_speeds
        ]
        baselines[(m, "sc")] = tuple(Pick(j, "strict") for j in jobs)
        baselines[(m, "sc_relaxed")] = tuple(Pick(j, "relaxed") for j in jobs)
    zero = None
    if 0.0 in cfg.fig7_etas:
        zero = Pick(prop(cfg.fig7_speed, 0.0).job, "relaxed")
    low: dict = {}
    if name in cfg.fig7_map_readings:
        low = {
            "fig7_map_speed": cfg.map_speed,
            "fig7_map": tuple(prop(cfg.map_speed, e) for e in cfg.fig7_etas),
            "fig7_map_zero": Pick(prop(cfg.map_speed, 0.0).job, "relaxed")
            if 0.0 in cfg.fig7_etas
            else None,
        }
    base = plan.base.with_options(**READINGS[name]).options
    options = {
        k: getattr(base, k) for k in ("model", "force_convention", "coefficients", "regeneration")
    }
    return ReadingPlan(
        name=name,
        options=options,
        fig5=fig5,
        fig6=tuple(prop(V) for V in cfg.fig6_speeds),
        fig7_speed=cfg.fig7_speed,
        fig7=tuple(prop(cfg.fig7_speed, e) for e in cfg.fig7_etas),
        fig7_zero=zero,
        fig8=tuple(prop(V) for V in cfg.fig8_speeds),
        baselines=baselines,
        **low,
    )


@dataclass(frozen=True)
class SensitivityPlan:
    """Which job gives each number of one (F_v, regeneration) row of the sensitivity table."""

    F_v: float  # [N m s/rad]
    regeneration: bool
    fig5: Fig5Job
    optima: tuple[Pick, ...]
    eta_optima: tuple[Pick, ...]
    zero: Pick | None

    def assemble(self, results: Mapping[StudyJob, Any]) -> SensitivityRow:
        """The row, with its verdicts of claims 1-3."""
        fig5 = results[self.fig5]
        optima = tuple(p.of(results) for p in self.optima)
        eta_optima = tuple(p.of(results) for p in self.eta_optima)
        zero = self.zero.of(results) if self.zero is not None else None
        verdicts = {
            1: claim1_verdict(fig5_numbers(fig5)),
            2: claim2_verdict(*sweep_arrays(optima)),
            3: claim3_verdict(*eta_arrays(eta_optima, zero)),
        }
        return SensitivityRow(self.F_v, self.regeneration, optima, eta_optima, zero, fig5, verdicts)


def plan_sensitivity(plan: StudyPlan) -> list[SensitivityPlan]:
    """Add the jobs of the sensitivity table (default reading; F_v x regeneration) to ``plan``.

    The row of the base problem's own F_v and regeneration shares the default
    reading's jobs, its Fig. 5 map included, when that reading is planned first.
    """
    cfg = plan.settings
    rows = []
    base_fv = plan.base.motors.F_v if isinstance(plan.base.motors, MotorParams) else None
    for fv in cfg.sens_F_v:
        for regen in cfg.sens_regeneration:
            key = StudyProblem.of(plan.base, "default", method="proposed", regeneration=regen)
            if fv != base_fv:
                key = replace(key, F_v=float(fv))
            fig5 = plan.map_job(key, cfg.sens_map_shape)
            optima = tuple(plan.optimum(key, V, fig5) for V in cfg.sens_speeds)
            etas = tuple(
                plan.optimum(replace(key, eta=float(e)), cfg.fig7_speed, fig5)
                for e in cfg.sens_etas
            )
            zero = None
            if 0.0 in cfg.sens_etas:
                zero = Pick(plan.optimum(replace(key, eta=0.0), cfg.fig7_speed).job, "relaxed")
            rows.append(SensitivityPlan(float(fv), bool(regen), fig5, optima, etas, zero))
    return rows


def run_reading(
    problem: Problem,
    settings: StudySettings | None = None,
    name: str = "default",
    executor: Executor | None = None,
) -> ReadingStudy:
    """Figs. 5-8 under the reading ``name`` of ``problem`` (its method is ignored)."""
    plan = StudyPlan(problem, settings or StudySettings())
    reading = plan_reading(plan, name)
    return reading.assemble(plan.run(executor))
