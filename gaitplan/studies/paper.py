"""The paper's studies (section IV, Figs. 5-8) and automatic verdicts on its claims.

Each study returns plain frozen dataclasses of numbers; :func:`run_reading`
runs all four under one model reading (a set of :class:`ModelOptions`
changes), :func:`run_sensitivity` a small table over the motor friction F_v
and regeneration, and the ``*_verdict`` functions test the four claims of
MODEL.md section 10 from those numbers alone (so they can be checked on
synthetic inputs).

Baselines (methods 1 and 2 of Fig. 8): their smoothed ZMP leaves the AZR at
touch-down for S > 2 eta a / (1 - T_ds/T) (docs/natural_zmp.md), so they are
scored twice: with SC enforced (the main result) and with SC relaxed
(:class:`SCRelaxedProblem`: the ZMP stability constraint is not checked; the
reference ZMP is inside the allowed region by construction, and the excursion
of the followed ZMP at the optimum is reported as ``zmp_worst``). The relaxed
optimum is computed first; when it satisfies SC it is also the SC-enforced
optimum (the SC-feasible set is a subset of the relaxed one) and is reused.

All energies are per step [J]; J is the mechanical specific resistance
E / (m g S) [-].
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field, replace

import numpy as np

from gaitplan.exceptions import ParameterError
from gaitplan.model.params import MotorParams
from gaitplan.scoring.problem import CONSTRAINT_NAMES, Problem, Scores
from gaitplan.search.optimizer import Bounds, Optimum, feasibility_map, optimize

#: Model readings of the study: name -> ModelOptions changes.
READINGS: dict[str, dict] = {
    "default": {},
    "as_printed": {"force_convention": "as_printed", "coefficients": "as_printed"},
}
#: Energy terms of the motor model (MODEL.md section 8): heat a tau^2,
#: mechanical b tau qdot, viscous c qdot^2.
TERMS = ("heat", "mechanical", "viscous")
#: Verdict values.
HOLDS, PARTLY, FAILS = "holds", "partly", "does not hold"
#: The paper's numbers the claims are compared with.
PAPER_BEST_SPEED = 1.7  # [m/s], Fig. 6
PAPER_ETA_SAVING = 0.18  # [-], Fig. 7, eta 0.8 vs 0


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


class SCRelaxedProblem(Problem):
    """A problem whose ZMP stability constraint (SC) is not enforced.

    ``score`` reports SC as satisfied (margin 1) so that neither the feasible
    set nor the optimiser sees it; ``worst["zmp"]`` keeps the true excursion.
    """

    @classmethod
    def of(cls, problem: Problem) -> SCRelaxedProblem:
        """The same problem with SC relaxed."""
        return cls(**problem.arguments())

    def score(self, speed: float, S, z) -> Scores:
        s = super().score(speed, S, z)
        ok = {**s.ok, "zmp": np.ones_like(s.ok["zmp"])}
        margin = {**s.margin, "zmp": np.ones_like(s.margin["zmp"])}
        feasible = np.logical_and.reduce([ok[n] for n in CONSTRAINT_NAMES])
        return replace(s, ok=ok, margin=margin, feasible=feasible)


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

    @staticmethod
    def from_optimum(opt: Optimum, method: str, variant: str, eta: float) -> OptimumRecord:
        """Record of an :class:`Optimum` evaluated with ``keep_result=True``."""
        r = opt.result
        nan12 = np.full(12, np.nan)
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
            heat=np.asarray(r.joint_heat) if r is not None else nan12,
            mechanical=np.asarray(r.joint_mechanical) if r is not None else nan12,
            viscous=np.asarray(r.joint_viscous) if r is not None else nan12,
            energy=np.asarray(r.joint_energy) if r is not None else nan12,
        )

    def msr_terms(self) -> dict[str, np.ndarray]:
        """Each term's share of J per joint, E_term / (m g S) [-] (12,) each."""
        scale = self.msr / self.energy_J if self.energy_J else math.nan
        return {t: getattr(self, t) * scale for t in TERMS}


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


@dataclass(frozen=True)
class Verdict:
    """A claim's verdict with the checks and numbers it follows from."""

    claim: int
    verdict: str  # HOLDS, PARTLY or FAILS
    checks: dict[str, bool]
    numbers: dict


# --------------------------------------------------------------------------- jobs


def _record(problem: Problem, V: float, kw: dict, method: str, variant: str, eta: float):
    opt = optimize(problem, V, keep_result=True, **kw)
    return OptimumRecord.from_optimum(opt, method, variant, eta)


def _job(spec: tuple) -> object:
    """Run one job (picklable, for the process pool)."""
    kind = spec[0]
    if kind == "opt":
        _, problem, V, kw = spec
        return _record(problem, V, kw, problem.options.method, "sc", problem.foot.eta)
    if kind == "both":  # SC relaxed first, SC enforced only when the relaxed optimum breaks SC
        _, problem, V, kw = spec
        m, eta = problem.options.method, problem.foot.eta
        relaxed = _record(SCRelaxedProblem.of(problem), V, kw, m, "sc_relaxed", eta)
        if relaxed.feasible and relaxed.zmp_worst <= 0.0:
            strict = replace(relaxed, variant="sc")
        else:
            strict = _record(problem, V, kw, m, "sc", eta)
        return strict, relaxed
    if kind == "map":
        _, problem, V, kw, shape, n_slice = spec
        rec = _record(problem, V, kw, problem.options.method, "sc", problem.foot.eta)
        return _fig5(problem, rec, shape, n_slice, kw.get("bounds") or Bounds())
    raise ValueError(kind)  # pragma: no cover


def _fig5(problem: Problem, rec: OptimumRecord, shape, n_slice: int, bounds: Bounds) -> Fig5Study:
    (s_lo, s_hi), (z_lo, z_hi) = bounds.step_length, bounds.com_height
    grid = feasibility_map(
        problem, rec.speed, np.linspace(s_lo, s_hi, shape[0]), np.linspace(z_lo, z_hi, shape[1])
    )
    sS = np.linspace(s_lo, s_hi, n_slice)
    sz = np.linspace(z_lo, z_hi, n_slice)
    if rec.feasible:  # the slices pass through the optimum itself
        sS = np.unique(np.append(sS, rec.step_length))
        sz = np.unique(np.append(sz, rec.com_height))
        a = problem.score(rec.speed, sS, np.full(sS.size, rec.com_height))
        b = problem.score(rec.speed, np.full(sz.size, rec.step_length), sz)
        mS = np.where(a.feasible, a.msr, np.nan)
        mz = np.where(b.feasible, b.msr, np.nan)
    else:
        mS = mz = np.full(n_slice, np.nan)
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
    )


def run_jobs(
    jobs: dict, executor: Executor | None = None, progress: Callable[[int, int], None] | None = None
) -> dict:
    """Run {key: job spec} (through ``executor`` when given); returns {key: result}."""
    out: dict = {}
    n = len(jobs)
    if executor is None:
        for i, (key, spec) in enumerate(jobs.items()):
            out[key] = _job(spec)
            if progress:
                progress(i + 1, n)
        return out
    futures = {executor.submit(_job, spec): key for key, spec in jobs.items()}
    for i, fut in enumerate(as_completed(futures)):
        out[futures[fut]] = fut.result()
        if progress:
            progress(i + 1, n)
    return out


def _with_eta(problem: Problem, eta: float) -> Problem:
    return problem.replace(foot=replace(problem.foot, eta=float(eta)))


def _with_motor(problem: Problem, F_v: float, regeneration: bool) -> Problem:
    motors = problem.motors
    if isinstance(motors, MotorParams):
        motors = replace(motors, F_v=float(F_v))
    else:
        motors = [replace(m, F_v=float(F_v)) for m in motors]
    return problem.replace(
        motors=motors, options=replace(problem.options, regeneration=bool(regeneration))
    )


def reading_jobs(problem: Problem, settings: StudySettings, tag: str = "") -> dict:
    """The jobs of the four studies of one reading (``problem`` is its proposed method).

    Keys: (tag, kind, method, V, eta); the Fig. 5 job also yields the optimum at
    the map speed, and duplicate optima (e.g. Fig. 7 at the default eta) run once.
    """
    kw = {"bounds": settings.bounds, "grid_shape": settings.grid_shape}
    prop = problem.with_options(method="proposed")
    eta0 = prop.foot.eta
    jobs: dict = {}
    jobs[(tag, "map", "proposed", settings.map_speed, eta0)] = (
        "map", prop, settings.map_speed, kw, settings.map_shape, settings.slice_points
    )  # fmt: skip
    speeds = sorted(set(settings.fig6_speeds) | set(settings.fig8_speeds))
    for V in speeds:
        if V != settings.map_speed:
            jobs[(tag, "opt", "proposed", V, eta0)] = ("opt", prop, V, kw)
    for e in settings.fig7_etas:
        key = (tag, "opt", "proposed", settings.fig7_speed, e)
        if e == 0.0:  # a point AZR: also scored with SC relaxed (see Fig7Study)
            jobs[(tag, "both", "proposed", settings.fig7_speed, e)] = (
                "both", _with_eta(prop, e), settings.fig7_speed, kw
            )  # fmt: skip
        elif key not in jobs and not (e == eta0 and settings.fig7_speed == settings.map_speed):
            jobs[key] = ("opt", _with_eta(prop, e), settings.fig7_speed, kw)
    for m in ("natural1", "natural2"):
        for V in settings.fig8_speeds:
            jobs[(tag, "both", m, V, eta0)] = ("both", problem.with_options(method=m), V, kw)
    return dict(sorted(jobs.items(), key=lambda kv: kv[1][0] != "both"))  # long jobs first


def assemble_reading(
    name: str, problem: Problem, settings: StudySettings, results: dict, tag: str = ""
) -> ReadingStudy:
    """The :class:`ReadingStudy` from the results of :func:`reading_jobs`."""
    eta0 = problem.foot.eta
    fig5: Fig5Study = results[(tag, "map", "proposed", settings.map_speed, eta0)]

    def prop(V: float, eta: float = eta0) -> OptimumRecord:
        if V == settings.map_speed and eta == eta0:
            return fig5.optimum
        both = results.get((tag, "both", "proposed", V, eta))
        return both[0] if both is not None else results[(tag, "opt", "proposed", V, eta)]

    fig6 = Fig6Study(tuple(prop(V) for V in settings.fig6_speeds))
    zero = results.get((tag, "both", "proposed", settings.fig7_speed, 0.0))
    fig7 = Fig7Study(
        settings.fig7_speed,
        tuple(prop(settings.fig7_speed, e) for e in settings.fig7_etas),
        zero[1] if zero is not None else None,
    )
    baselines = {}
    for m in ("natural1", "natural2"):
        pairs = [results[(tag, "both", m, V, eta0)] for V in settings.fig8_speeds]
        baselines[(m, "sc")] = tuple(p[0] for p in pairs)
        baselines[(m, "sc_relaxed")] = tuple(p[1] for p in pairs)
    fig8 = Fig8Study(tuple(prop(V) for V in settings.fig8_speeds), baselines)
    opts = {
        k: getattr(problem.options, k) for k in ("force_convention", "coefficients", "regeneration")
    }
    return ReadingStudy(name, opts, fig5, fig6, fig7, fig8)


def run_reading(
    problem: Problem,
    settings: StudySettings | None = None,
    name: str = "default",
    executor: Executor | None = None,
) -> ReadingStudy:
    """Figs. 5-8 under the options of ``problem`` (its method is ignored)."""
    settings = settings or StudySettings()
    results = run_jobs(reading_jobs(problem, settings), executor)
    return assemble_reading(name, problem, settings, results)


@dataclass(frozen=True)
class SensitivityRow:
    """One (F_v, regeneration) of the sensitivity table (default force/coefficient reading)."""

    F_v: float  # [N m s/rad]
    regeneration: bool
    optima: tuple[OptimumRecord, ...]  # at sens_speeds, eta default
    eta_optima: tuple[OptimumRecord, ...]  # at fig7_speed, sens_etas
    zero_relaxed: OptimumRecord | None  # eta = 0 with SC relaxed
    fig5: Fig5Study  # coarse map at the map speed
    verdicts: dict[int, Verdict]


def sensitivity_jobs(problem: Problem, settings: StudySettings) -> dict:
    """Jobs of the sensitivity table; keys start with ("sens", F_v, regeneration)."""
    kw = {"bounds": settings.bounds, "grid_shape": settings.grid_shape}
    jobs: dict = {}
    for fv in settings.sens_F_v:
        for regen in settings.sens_regeneration:
            p = _with_motor(problem.with_options(method="proposed"), fv, regen)
            tag = ("sens", fv, regen)
            eta0 = p.foot.eta
            jobs[(tag, "map", "proposed", settings.map_speed, eta0)] = (
                "map", p, settings.map_speed, kw, settings.sens_map_shape, settings.slice_points
            )  # fmt: skip
            for V in settings.sens_speeds:
                if V != settings.map_speed:
                    jobs[(tag, "opt", "proposed", V, eta0)] = ("opt", p, V, kw)
            for e in settings.sens_etas:
                key = (tag, "opt", "proposed", settings.fig7_speed, e)
                if e == 0.0:
                    jobs[(tag, "both", "proposed", settings.fig7_speed, e)] = (
                        "both", _with_eta(p, e), settings.fig7_speed, kw
                    )  # fmt: skip
                elif key not in jobs and not (
                    e == eta0 and settings.fig7_speed == settings.map_speed
                ):
                    jobs[key] = ("opt", _with_eta(p, e), settings.fig7_speed, kw)
    return jobs


def assemble_sensitivity(
    problem: Problem, settings: StudySettings, results: dict
) -> list[SensitivityRow]:
    """The rows of the sensitivity table from the results of :func:`sensitivity_jobs`."""
    rows = []
    eta0 = problem.foot.eta
    for fv in settings.sens_F_v:
        for regen in settings.sens_regeneration:
            tag = ("sens", fv, regen)
            fig5 = results[(tag, "map", "proposed", settings.map_speed, eta0)]

            def get(V, eta, tag=tag, fig5=fig5, which=0):
                if V == settings.map_speed and eta == eta0:
                    return fig5.optimum
                both = results.get((tag, "both", "proposed", V, eta))
                if both is not None:
                    return both[which]
                return results[(tag, "opt", "proposed", V, eta)]

            optima = tuple(get(V, eta0) for V in settings.sens_speeds)
            eta_optima = tuple(get(settings.fig7_speed, e) for e in settings.sens_etas)
            zero = None
            if 0.0 in settings.sens_etas:
                zero = get(settings.fig7_speed, 0.0, which=1)
            verdicts = {
                1: claim1_verdict(fig5_numbers(fig5)),
                2: claim2_verdict(*_sweep_arrays(optima)),
                3: claim3_verdict(*_eta_arrays(eta_optima, zero)),
            }
            rows.append(SensitivityRow(fv, regen, optima, eta_optima, zero, fig5, verdicts))
    return rows


def _eta_arrays(optima: Sequence[OptimumRecord], zero_relaxed: OptimumRecord | None):
    """(etas, J*, J* at eta = 0 with SC relaxed or NaN) for :func:`claim3_verdict`."""
    etas = np.array([o.eta for o in optima])
    msr = np.array([o.msr for o in optima])
    return etas, msr, (zero_relaxed.msr if zero_relaxed is not None else math.nan)


def _sweep_arrays(optima: Sequence[OptimumRecord]):
    return (
        np.array([o.speed for o in optima]),
        np.array([o.msr for o in optima]),
        np.array([o.step_length for o in optima]),
        np.array([o.com_height for o in optima]),
    )


# ----------------------------------------------------------------------- verdicts


def _combine(checks: dict[str, bool]) -> str:
    n = sum(bool(v) for v in checks.values())
    return HOLDS if n == len(checks) else (FAILS if n == 0 else PARTLY)


def _rank_corr(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman rank correlation (average ranks for ties); NaN if either is constant."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    good = np.isfinite(x) & np.isfinite(y)
    x, y = x[good], y[good]
    if x.size < 2:
        return math.nan

    def ranks(a):
        order = np.argsort(a, kind="stable")
        r = np.empty(a.size)
        r[order] = np.arange(a.size, dtype=float)
        for v in np.unique(a):  # average ties
            r[a == v] = r[a == v].mean()
        return r

    rx, ry = ranks(x), ranks(y)
    if rx.std() == 0 or ry.std() == 0:
        return math.nan
    return float(np.corrcoef(rx, ry)[0, 1])


def single_interior_minimum(x: np.ndarray, y: np.ndarray, x_opt: float, rtol: float = 1e-6) -> dict:
    """Whether J(x) has one local minimum, inside its feasible stretch, near ``x_opt``.

    The stretch is the contiguous run of finite samples nearest ``x_opt``.
    Returns {"single", "interior", "argmin", "n_minima", "lo", "hi"}.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    fin = np.isfinite(y)
    if not fin.any():
        return {"single": False, "interior": False, "argmin": math.nan, "n_minima": 0,
                "lo": math.nan, "hi": math.nan}  # fmt: skip
    idx = np.flatnonzero(fin)
    c = idx[np.argmin(np.abs(x[idx] - x_opt))]
    lo = c
    while lo > 0 and fin[lo - 1]:
        lo -= 1
    hi = c
    while hi < len(x) - 1 and fin[hi + 1]:
        hi += 1
    seg = y[lo : hi + 1]
    tol = rtol * max(1.0, float(np.nanmax(np.abs(seg))))
    n_min = 0
    for i in range(seg.size):
        left = seg[i - 1] if i > 0 else math.inf
        right = seg[i + 1] if i < seg.size - 1 else math.inf
        if (seg[i] < left - tol and seg[i] < right - tol) or seg.size == 1:
            n_min += 1
    k = int(np.argmin(seg))
    return {
        "single": n_min == 1,
        "interior": 0 < k < seg.size - 1,
        "argmin": float(x[lo + k]),
        "n_minima": n_min,
        "lo": float(x[lo]),
        "hi": float(x[hi]),
    }


def fig5_numbers(f: Fig5Study) -> dict:
    """The numbers claim 1 is judged on.

    For each z_c row with a feasible cell, the cell just past the largest
    feasible S (the region's edge at large S) and the constraints violated there;
    rows in the upper half of the feasible z_c range are "large z_c", the others
    "small z_c". ``friction_on_boundary`` counts infeasible cells next to a
    feasible one where FFL is violated.
    """
    S, Z, feas = f.step_length, f.com_height, f.feasible
    rows = np.flatnonzero(feas.any(axis=1))
    edge: dict[str, dict[str, int]] = {"large_z": {}, "small_z": {}}
    n_rows = {"large_z": 0, "small_z": 0, "at_bound_large_z": 0, "at_bound_small_z": 0}
    if rows.size:
        z_mid = 0.5 * (Z[rows[0]] + Z[rows[-1]])
        for iz in rows:
            part = "large_z" if Z[iz] > z_mid else "small_z"
            i_s = int(np.flatnonzero(feas[iz])[-1])
            if i_s == len(S) - 1:
                n_rows[f"at_bound_{part}"] += 1
                continue
            n_rows[part] += 1
            for n in CONSTRAINT_NAMES:
                if not f.ok[n][iz, i_s + 1]:
                    edge[part][n] = edge[part].get(n, 0) + 1
    pad = np.pad(feas, 1)
    near = pad[:-2, 1:-1] | pad[2:, 1:-1] | pad[1:-1, :-2] | pad[1:-1, 2:]
    boundary = near & ~feas
    o = f.optimum
    s_min = single_interior_minimum(f.slice_S, f.slice_S_msr, o.step_length)
    z_min = single_interior_minimum(f.slice_z, f.slice_z_msr, o.com_height)
    return {
        "speed": f.speed,
        "edge_cuts": edge,
        "edge_rows": n_rows,
        "friction_on_boundary": int((boundary & ~f.ok["friction"]).sum()),
        "boundary_cells": int(boundary.sum()),
        "friction_binds_at_optimum": "friction" in o.binding,
        "optimum": {
            "S": o.step_length,
            "z_c": o.com_height,
            "msr": o.msr,
            "binding": list(o.binding),
        },
        "slice_S": s_min,
        "slice_z": z_min,
    }


def _share(cuts: dict[str, int], rows: int, name: str) -> float:
    return cuts.get(name, 0) / rows if rows else math.nan


def claim1_verdict(n: dict) -> Verdict:
    """Claim 1 (Fig. 5): GC cuts at large S and z_c, YML at large S and small z_c,
    FFL never binds, one interior minimum of J along S and along z_c.

    A cut "holds" when the constraint is violated at the large-S edge of more
    than half of the rows of that half of the region.
    """
    gc = _share(n["edge_cuts"]["large_z"], n["edge_rows"]["large_z"], "geometry")
    yml = _share(n["edge_cuts"]["small_z"], n["edge_rows"]["small_z"], "yaw")
    checks = {
        "GC cuts at large S, large z_c": bool(gc > 0.5),
        "YML cuts at large S, small z_c": bool(yml > 0.5),
        "FFL never binds": n["friction_on_boundary"] == 0 and not n["friction_binds_at_optimum"],
        "single interior minimum along S": bool(
            n["slice_S"]["single"] and n["slice_S"]["interior"]
        ),
        "single interior minimum along z_c": bool(
            n["slice_z"]["single"] and n["slice_z"]["interior"]
        ),
    }
    numbers = {**n, "gc_share_large_z": gc, "yml_share_small_z": yml}
    return Verdict(1, _combine(checks), checks, numbers)


def claim2_verdict(speeds, msr, S, z, near: float = 0.2, min_change: float = 0.01) -> Verdict:
    """Claim 2 (Fig. 6): min J lowest near 1.7 m/s; S* grows and z_c* falls with V.

    "Near" is within ``near`` m/s; "grows"/"falls" is a rank correlation with V of
    at least +0.8 / at most -0.8 and a net change over the range above
    ``min_change`` [m].
    """
    speeds, msr, S, z = (np.asarray(a, float) for a in (speeds, msr, S, z))
    fin = np.isfinite(msr)
    best = float(speeds[fin][np.argmin(msr[fin])]) if fin.any() else math.nan
    rs, rz = _rank_corr(speeds, S), _rank_corr(speeds, z)
    dS = float(S[fin][-1] - S[fin][0]) if fin.sum() >= 2 else math.nan
    dz = float(z[fin][-1] - z[fin][0]) if fin.sum() >= 2 else math.nan
    checks = {
        f"lowest min J near {PAPER_BEST_SPEED} m/s": bool(
            abs(best - PAPER_BEST_SPEED) <= near + 1e-9
        ),
        "S* grows with V": bool(rs >= 0.8 and dS > min_change),
        "z_c* falls with V": bool(rz <= -0.8 and dz < -min_change),
    }
    numbers = {
        "best_speed": best,
        "min_msr": float(np.min(msr[fin])) if fin.any() else math.nan,
        "rank_corr_S": rs,
        "rank_corr_z": rz,
        "S_change": dS,
        "z_change": dz,
        "n_infeasible": int((~fin).sum()),
    }
    return Verdict(2, _combine(checks), checks, numbers)


def claim3_verdict(etas, msr, msr_zero_relaxed: float = math.nan, tol: float = 0.06) -> Verdict:
    """Claim 3 (Fig. 7): min J falls as eta grows; eta 0.8 saves about 18 % vs eta 0.

    "Falls" is a rank correlation of J with eta of at most -0.8 and a saving > 0;
    "about 18 %" is within ``tol`` of 0.18. The saving compares the largest and
    the smallest eta given. When J at eta = 0 is NaN (no gait satisfies SC with a
    point AZR), ``msr_zero_relaxed`` (eta = 0 with SC relaxed) stands in for it,
    and ``numbers["eta0_sc_relaxed"]`` says so.
    """
    etas, msr = np.asarray(etas, float), np.asarray(msr, float).copy()
    i0, i1 = int(np.argmin(etas)), int(np.argmax(etas))
    stand_in = bool(etas[i0] == 0.0 and not math.isfinite(msr[i0]))
    if stand_in:
        msr[i0] = msr_zero_relaxed
    saving = float(1.0 - msr[i1] / msr[i0]) if msr[i0] > 0 else math.nan
    r = _rank_corr(etas, msr)
    falls = bool((len(etas) == 2 or r <= -0.8) and saving > 0)
    checks = {
        "min J falls as eta grows": falls,
        f"saving about {PAPER_ETA_SAVING:.0%}": bool(abs(saving - PAPER_ETA_SAVING) <= tol),
    }
    fin = np.isfinite(msr)
    numbers = {
        "eta_low": float(etas[i0]),
        "eta_high": float(etas[i1]),
        "saving": saving,
        "rank_corr": r,
        "msr_low": float(msr[i0]),
        "msr_high": float(msr[i1]),
        "eta0_sc_relaxed": stand_in,
        "eta_best": float(etas[fin][np.argmin(msr[fin])]) if fin.any() else math.nan,
    }
    return Verdict(3, _combine(checks), checks, numbers)


def claim4_verdict(speeds, proposed, natural1, natural2) -> Verdict:
    """Claim 4 (Fig. 8): the proposed J is below both baselines' at every V, more so at low V.

    A baseline with no feasible gait (NaN) counts as beaten. The margin is
    1 - J_proposed / min(J_1, J_2); "more so at low speed" asks the margin at the
    lowest V to be positive and exceed that at the highest, and a negative rank
    correlation with V.
    """
    speeds = np.asarray(speeds, float)
    p, a, b = (np.asarray(x, float) for x in (proposed, natural1, natural2))
    best_base = np.fmin(a, b)
    beats = np.isfinite(p) & (~np.isfinite(best_base) | (p < best_base))
    margin = np.where(np.isfinite(best_base), 1.0 - p / best_base, np.nan)
    r = _rank_corr(speeds, margin)
    lo, hi = int(np.argmin(speeds)), int(np.argmax(speeds))
    low_more = bool(margin[lo] > max(margin[hi], 0.0) and (len(speeds) == 2 or r < 0))
    checks = {
        "beats both baselines at every V": bool(beats.all()),
        "margin larger at low speed": low_more,
    }
    numbers = {
        "n_speeds": int(speeds.size),
        "n_beaten": int(beats.sum()),
        "speeds_not_beaten": [float(v) for v in speeds[~beats]],
        "margin": [float(m) for m in margin],
        "margin_low_speed": float(margin[lo]),
        "margin_high_speed": float(margin[hi]),
        "rank_corr": r,
    }
    verdict = _combine(checks) if beats.any() else FAILS
    return Verdict(4, verdict, checks, numbers)


def reading_verdicts(r: ReadingStudy) -> dict:
    """Verdicts of the four claims for one reading; claim 4 for both SC variants.

    Keys 1, 2, 3, "4" (SC enforced) and "4_relaxed" (SC relaxed for the baselines).
    """
    V6, J6, S6, z6 = _sweep_arrays(r.fig6.optima)
    f8 = r.fig8
    V8 = [o.speed for o in f8.proposed]
    Jp = [o.msr for o in f8.proposed]

    def j(m, var):
        return [o.msr for o in f8.baselines[(m, var)]]

    return {
        1: claim1_verdict(fig5_numbers(r.fig5)),
        2: claim2_verdict(V6, J6, S6, z6),
        3: claim3_verdict(*_eta_arrays(r.fig7.optima, r.fig7.zero_relaxed)),
        "4": claim4_verdict(V8, Jp, j("natural1", "sc"), j("natural2", "sc")),
        "4_relaxed": claim4_verdict(
            V8, Jp, j("natural1", "sc_relaxed"), j("natural2", "sc_relaxed")
        ),
    }


# ------------------------------------------------------------------ energy reasons


def term_shares(rec: OptimumRecord) -> dict[str, float]:
    """Each term's contribution to J* summed over the joints [-]."""
    return {t: float(np.sum(v)) for t, v in rec.msr_terms().items()}


def joint_groups(joint_names: Sequence[str]) -> list[str]:
    """Joint names without their leg prefix (both legs' joints of a kind grouped)."""
    out = []
    for n in joint_names:
        s = n
        for p in ("left_", "right_", "l_", "r_", "L", "R"):
            if s.startswith(p):
                s = s[len(p) :]
                break
        out.append(s)
    return out


def largest_contributions(rec: OptimumRecord, top: int = 3) -> list[tuple[str, str, float]]:
    """The (joint kind, term, J contribution) with the largest |contribution| at an optimum."""
    return _top(_grouped(rec), top)


def difference_contributions(
    a: OptimumRecord, b: OptimumRecord, top: int = 3
) -> list[tuple[str, str, float]]:
    """Where J(a) - J(b) comes from: the (joint kind, term, delta J) of largest |delta|."""
    ga, gb = _grouped(a), _grouped(b)
    return _top({k: ga[k] - gb.get(k, 0.0) for k in ga}, top)


def _grouped(rec: OptimumRecord) -> dict[tuple[str, str], float]:
    out: dict[tuple[str, str], float] = {}
    if not rec.feasible or not rec.joint_names:
        return out
    kinds = joint_groups(rec.joint_names)
    for t, v in rec.msr_terms().items():
        for kind, x in zip(kinds, v, strict=True):
            out[(kind, t)] = out.get((kind, t), 0.0) + float(x)
    return out


def _top(d: dict[tuple[str, str], float], top: int) -> list[tuple[str, str, float]]:
    items = sorted(d.items(), key=lambda kv: -abs(kv[1]))[:top]
    return [(k[0], k[1], v) for k, v in items]
