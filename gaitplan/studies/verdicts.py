"""Automatic verdicts on the paper's four claims (docs/model.md, "The paper's studies").

Each ``claim*_verdict`` judges a claim from numbers alone (so it can be checked
on synthetic inputs); :func:`reading_verdicts` applies them to a reading.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitplan.studies.records import Fig5Study, OptimumRecord, ReadingStudy

#: Verdict values; NO_GAIT: the claim cannot be tested, the robot has no feasible gait there.
HOLDS, PARTLY, FAILS, NO_GAIT = "holds", "partly", "does not hold", "no gait"
#: The paper's numbers the claims are compared with.
PAPER_BEST_SPEED = 1.7  # [m/s], Fig. 6
PAPER_ETA_SAVING = 0.18  # [-], Fig. 7, eta 0.8 vs 0


@dataclass(frozen=True)
class Verdict:
    """A claim's verdict with the checks and numbers it follows from."""

    claim: int
    verdict: str  # HOLDS, PARTLY or FAILS
    checks: dict[str, bool]
    numbers: dict


def eta_arrays(optima: Sequence[OptimumRecord], zero_relaxed: OptimumRecord | None):
    """(etas, J*, J* at eta = 0 with SC relaxed or NaN) for :func:`claim3_verdict`."""
    etas = np.array([o.eta for o in optima])
    msr = np.array([o.msr for o in optima])
    return etas, msr, (zero_relaxed.msr if zero_relaxed is not None else math.nan)


def sweep_arrays(optima: Sequence[OptimumRecord]):
    """(V, J*, S*, z_c*) of the optima for :func:`claim2_verdict`."""
    return (
        np.array([o.speed for o in optima]),
        np.array([o.msr for o in optima]),
        np.array([o.step_length for o in optima]),
        np.array([o.com_height for o in optima]),
    )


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
            for n in f.ok:
                if not f.ok[n][iz, i_s + 1]:
                    edge[part][n] = edge[part].get(n, 0) + 1
    pad = np.pad(feas, 1)
    near = pad[:-2, 1:-1] | pad[2:, 1:-1] | pad[1:-1, :-2] | pad[1:-1, 2:]
    boundary = near & ~feas
    o = f.optimum
    s_min = single_interior_minimum(f.slice_S, f.slice_S_msr, o.step_length)
    z_min = single_interior_minimum(f.slice_z, f.slice_z_msr, o.com_height)
    reach: dict = {}
    if f.reach_S.size:
        fin = np.isfinite(f.reach_msr_all)
        reach = {
            "feasible": single_interior_minimum(f.reach_S, f.reach_msr, o.step_length),
            "all": single_interior_minimum(f.reach_S[fin], f.reach_msr_all[fin], o.step_length)
            if fin.any()
            else single_interior_minimum(f.reach_S, f.reach_msr_all, o.step_length),
            "S_first": float(f.reach_S[fin][0]) if fin.any() else math.nan,
            "msr_first": float(f.reach_msr_all[fin][0]) if fin.any() else math.nan,
        }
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
        "slice_reach": reach,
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
    top = float(speeds[fin].max()) if fin.any() else math.nan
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
        "top_speed": top,
    }
    return Verdict(2, _combine(checks) if fin.any() else NO_GAIT, checks, numbers)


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
        "n_infeasible": int((~fin).sum()),
    }
    return Verdict(3, _combine(checks) if fin.any() else NO_GAIT, checks, numbers)


def claim4_verdict(speeds, proposed, natural1, natural2) -> Verdict:
    """Claim 4 (Fig. 8): the proposed J is below both baselines' at every V, more so at low V.

    Speeds at which no method has a feasible gait are left out (``n_no_gait``); a
    baseline with no feasible gait (NaN) counts as beaten. The margin is
    1 - J_proposed / min(J_1, J_2); "more so at low speed" asks the margin at the
    lowest V to be positive and exceed that at the highest, and a negative rank
    correlation with V.
    """
    speeds = np.asarray(speeds, float)
    p, a, b = (np.asarray(x, float) for x in (proposed, natural1, natural2))
    walks = np.isfinite(p) | np.isfinite(a) | np.isfinite(b)
    n_no_gait = int((~walks).sum())
    if not walks.any():
        numbers = {"n_speeds": 0, "n_no_gait": n_no_gait, "n_beaten": 0, "speeds_not_beaten": [],
                   "margin": [], "margin_low_speed": math.nan, "margin_high_speed": math.nan,
                   "rank_corr": math.nan}  # fmt: skip
        return Verdict(4, NO_GAIT, {}, numbers)
    speeds, p, a, b = speeds[walks], p[walks], a[walks], b[walks]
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
        "n_no_gait": n_no_gait,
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

    Keys 1, 2, 3, "4" (SC enforced) and "4_relaxed" (SC relaxed for the baselines), and
    "3_map" (claim 3 at the map speed) where the reading has that eta study.
    """
    V6, J6, S6, z6 = sweep_arrays(r.fig6.optima)
    f8 = r.fig8
    V8 = [o.speed for o in f8.proposed]
    Jp = [o.msr for o in f8.proposed]

    def j(m, var):
        return [o.msr for o in f8.baselines[(m, var)]]

    out = {
        1: claim1_verdict(fig5_numbers(r.fig5)),
        2: claim2_verdict(V6, J6, S6, z6),
        3: claim3_verdict(*eta_arrays(r.fig7.optima, r.fig7.zero_relaxed)),
        "4": claim4_verdict(V8, Jp, j("natural1", "sc"), j("natural2", "sc")),
        "4_relaxed": claim4_verdict(
            V8, Jp, j("natural1", "sc_relaxed"), j("natural2", "sc_relaxed")
        ),
    }
    if r.fig7_map is not None:
        out["3_map"] = claim3_verdict(*eta_arrays(r.fig7_map.optima, r.fig7_map.zero_relaxed))
    return out
