"""The studies' results as data: CSV rows, JSON records, per-reading files and the summary.

The summary (:func:`reading_summary`, :func:`sensitivity_summary`) is what the
report is generated from (:mod:`gaitplan.studies.report`); the files are those
of one reading's folder (:func:`write_reading`) and the sensitivity table
(:func:`write_sensitivity`). Every file is written atomically
(:mod:`gaitplan.fileio`).
"""

from __future__ import annotations

import copy
import csv
import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from gaitplan.fileio import atomic_write, write_text_atomic
from gaitplan.scoring.problem import Problem
from gaitplan.studies.attribution import (
    difference_contributions,
    largest_contributions,
    term_shares,
)
from gaitplan.studies.records import TERMS, OptimumRecord, ReadingStudy, SensitivityRow
from gaitplan.studies.settings import StudySettings
from gaitplan.studies.verdicts import Verdict, reading_verdicts

#: Titles of the readings in the figures and the report.
READING_TITLES = {
    "default": "default (physical forces, consistent coefficients)",
    "as_printed": "as printed (force convention and coefficients as printed)",
    "physical": "physical (the physical model: drive losses and the motors' limits)",
}


def study_settings(cfg: StudySettings, problem: Problem, physical: Problem | None = None) -> dict:
    """The study settings and the base problem's provenance record (its method aside: the
    studies set it), for the summary; with ``physical`` (the physical reading's problem) its
    motors, bus and constraint names under ``physical``."""
    d = asdict(cfg)
    d["problem"] = {**copy.deepcopy(problem.settings()), "bounds": asdict(cfg.bounds)}
    d["problem"]["options"].pop("method", None)
    if physical is not None:
        ps = physical.settings()
        d["physical"] = {
            "motors": copy.deepcopy(ps["motors"]),
            "bus": dict(ps["bus"]),
            "constraints": list(physical.constraint_names),
        }
    return d


# -------------------------------------------------------------------- data files


def round_floats(obj, sig: int = 6):
    """Floats to ``sig`` significant digits (NaN/inf to None), recursively."""
    if isinstance(obj, dict):
        return {str(k): round_floats(v, sig) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [round_floats(v, sig) for v in obj]
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        x = float(obj)
        if not math.isfinite(x):
            return None
        return float(f"{x:.{sig}g}")
    return obj


def record_row(o: OptimumRecord) -> dict:
    """One optimum as a flat row (CSV and summary), with each energy term's share of J*."""
    shares = term_shares(o) if o.feasible else dict.fromkeys(TERMS, math.nan)
    top = max(o.limits.items(), key=lambda kv: kv[1], default=("", math.nan))
    return {
        "method": o.method,
        "variant": o.variant,
        "speed": o.speed,
        "eta": o.eta,
        "feasible": o.feasible,
        "step_length": o.step_length,
        "com_height": o.com_height,
        "step_time": o.step_length / o.speed,
        "msr": o.msr,
        "binding": ";".join(o.binding),
        "zmp_worst_mm": 1e3 * o.zmp_worst,
        **{f"msr_{t}": shares[t] for t in TERMS},
        "step_rate": o.step_rate,
        "stopped_by": ";".join(o.stopped_by),
        "top_limit": top[0] if o.feasible else "",
        "top_limit_use": top[1] if o.feasible else math.nan,
    }


def write_csv(path: Path, rows: list[dict]) -> Path:
    """``rows`` (dicts with the same keys) as CSV, a non-finite number as an empty cell."""

    def write(f) -> None:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if isinstance(v, float) and not math.isfinite(v) else v)
                        for k, v in r.items()})  # fmt: skip

    return atomic_write(path, write)


def record_json(o: OptimumRecord) -> dict:
    """One optimum with its per-joint energy (optima.json)."""
    d = record_row(o)
    d["binding"] = list(o.binding)
    d["energy_J"] = o.energy_J
    d["stopped_by"] = list(o.stopped_by)
    d["limits"] = dict(o.limits)
    d["joints"] = {
        n: {t: getattr(o, t)[i] for t in (*TERMS, "energy")} for i, n in enumerate(o.joint_names)
    }
    return d


def write_reading(r: ReadingStudy, folder: Path) -> dict[str, str]:
    """CSV, JSON and PNG files of one reading; {role: file name}."""
    from gaitplan.search.optimizer import FeasibilityMap
    from gaitplan.viz.plots import plot_feasibility, plot_sweep
    from gaitplan.viz.study_plots import plot_eta, plot_methods

    f5 = r.fig5
    grid = FeasibilityMap(f5.speed, f5.step_length, f5.com_height, f5.msr, f5.feasible, f5.ok)
    cut = grid.cut_by()
    names = list(f5.ok)
    rows = []
    for iz, z in enumerate(f5.com_height):
        for i_s, s in enumerate(f5.step_length):
            rows.append({
                "step_length": s, "com_height": z, "msr": f5.msr[iz, i_s],
                "feasible": bool(f5.feasible[iz, i_s]),
                **{f"ok_{n}": bool(f5.ok[n][iz, i_s]) for n in names},
                "cut_by": names[cut[iz, i_s]] if cut[iz, i_s] >= 0 else "",
            })  # fmt: skip
    files = {"fig5_map_csv": write_csv(folder / "fig5_map.csv", rows).name}
    slices = [{"axis": "S", "step_length": x, "com_height": f5.optimum.com_height, "msr": y}
              for x, y in zip(f5.slice_S, f5.slice_S_msr, strict=True)]  # fmt: skip
    slices += [{"axis": "z_c", "step_length": f5.optimum.step_length, "com_height": x, "msr": y}
               for x, y in zip(f5.slice_z, f5.slice_z_msr, strict=True)]  # fmt: skip
    slices += [{"axis": "reach", "step_length": x, "com_height": z, "msr": y}
               for x, z, y in zip(f5.reach_S, f5.reach_z, f5.reach_msr, strict=True)]  # fmt: skip
    files["fig5_slices_csv"] = write_csv(folder / "fig5_slices.csv", slices).name
    title = READING_TITLES.get(r.name, r.name)
    files["fig5_png"] = plot_feasibility(
        grid,
        folder / "fig5_feasibility.png",
        f5.optimum,
        slices={"S": (f5.slice_S, f5.slice_S_msr), "z_c": (f5.slice_z, f5.slice_z_msr)},
        title=f"Fig. 5, V = {f5.speed:.2f} m/s, reading: {title}",
    ).name
    files["fig6_csv"] = write_csv(
        folder / "fig6_optimum_vs_speed.csv", [record_row(o) for o in r.fig6.optima]
    ).name
    files["fig6_png"] = plot_sweep(
        r.fig6.optima, folder / "fig6_optimum_vs_speed.png", title=f"Fig. 6, reading: {title}"
    ).name
    files["fig7_csv"] = write_csv(
        folder / "fig7_eta.csv", [record_row(o) for o in r.fig7.optima]
    ).name
    files["fig7_png"] = plot_eta(
        r.fig7, folder / "fig7_eta.png", title=f"Fig. 7, V = {r.fig7.speed} m/s, reading: {title}"
    ).name
    rows8 = [record_row(o) for o in r.fig8.proposed]
    for opts in r.fig8.baselines.values():
        rows8 += [record_row(o) for o in opts]
    files["fig8_csv"] = write_csv(folder / "fig8_methods.csv", rows8).name
    files["fig8_png"] = plot_methods(
        r.fig8, folder / "fig8_methods.png", title=f"Fig. 8, reading: {title}"
    ).name
    if r.fig7.zero_relaxed is not None:
        rows7 = [record_row(r.fig7.zero_relaxed)]
        write_csv(folder / "fig7_eta0_sc_relaxed.csv", rows7)
        files["fig7_eta0_csv"] = "fig7_eta0_sc_relaxed.csv"
    f7m = r.fig7_map
    if f7m is not None:
        rows7 = [record_row(o) for o in f7m.optima]
        if f7m.zero_relaxed is not None:
            rows7.append(record_row(f7m.zero_relaxed))
        files["fig7_map_csv"] = write_csv(folder / "fig7_eta_map_speed.csv", rows7).name
        files["fig7_map_png"] = plot_eta(
            f7m,
            folder / "fig7_eta_map_speed.png",
            title=f"Fig. 7 at V = {f7m.speed} m/s (the map speed), reading: {title}",
        ).name
    every = {
        "reading": r.name,
        "options": r.options,
        "fig5_optimum": record_json(f5.optimum),
        "fig6": [record_json(o) for o in r.fig6.optima],
        "fig7": [record_json(o) for o in r.fig7.optima],
        "fig7_map_speed": [record_json(o) for o in f7m.optima] if f7m is not None else [],
        "fig8_proposed": [record_json(o) for o in r.fig8.proposed],
        "fig8_baselines": {
            f"{m}/{v}": [record_json(o) for o in opts] for (m, v), opts in r.fig8.baselines.items()
        },
    }
    write_text_atomic(folder / "optima.json", json.dumps(round_floats(every, 12), indent=1) + "\n")
    files["optima_json"] = "optima.json"
    return files


def _verdict_json(v: Verdict) -> dict:
    return {"claim": v.claim, "verdict": v.verdict, "checks": v.checks, "numbers": v.numbers}


def _contrib(items) -> list[dict]:
    return [{"joint": j, "term": t, "msr": x} for j, t, x in items]


def reading_summary(r: ReadingStudy, files: dict[str, str]) -> dict:
    """What the report shows of one reading: optima, verdicts and energy attribution."""
    verdicts = reading_verdicts(r)
    f6 = r.fig6.optima
    feas6 = [o for o in f6 if o.feasible]
    energy: dict = {"fig6": []}
    if feas6:
        best = min(feas6, key=lambda o: o.msr)
        picks = {id(o): o for o in (feas6[0], best, feas6[-1])}.values()
        for o in sorted(picks, key=lambda o: o.speed):
            energy["fig6"].append({
                "speed": o.speed, "msr": o.msr, "shares": term_shares(o),
                "largest": _contrib(largest_contributions(o)),
            })  # fmt: skip
    f7 = [o for o in r.fig7.optima if o.feasible]
    z7 = r.fig7.zero_relaxed
    if z7 is not None and z7.feasible and all(o.eta > 0 for o in f7):
        f7 = [z7, *f7]  # eta = 0 with SC relaxed stands in for the infeasible point
    if len(f7) >= 2:
        lo, hi = min(f7, key=lambda o: o.eta), max(f7, key=lambda o: o.eta)
        energy["fig7"] = {
            "eta_high": hi.eta,
            "eta_low": lo.eta,
            "delta_msr": hi.msr - lo.msr,
            "shares_low": term_shares(lo),
            "shares_high": term_shares(hi),
            "largest": _contrib(difference_contributions(hi, lo)),
        }
    energy["fig8"] = []
    for variant in ("sc", "sc_relaxed"):
        props = r.fig8.proposed
        for i in sorted({0, len(props) - 1}):
            p = props[i]
            cands = [r.fig8.baselines[(m, variant)][i] for m in ("natural1", "natural2")]
            cands = [c for c in cands if c.feasible]
            if not (p.feasible and cands):
                continue
            b = min(cands, key=lambda o: o.msr)
            energy["fig8"].append({
                "variant": variant, "speed": p.speed, "baseline": b.method,
                "delta_msr": p.msr - b.msr,
                "largest": _contrib(difference_contributions(p, b)),
            })  # fmt: skip
    fig8 = []
    for i, p in enumerate(r.fig8.proposed):
        row = {"speed": p.speed, "proposed": record_row(p)}
        for (m, v), opts in r.fig8.baselines.items():
            row[f"{m}/{v}"] = record_row(opts[i])
        fig8.append(row)
    return {
        "options": r.options,
        "files": files,
        "fig5": {"optimum": record_row(r.fig5.optimum), "numbers": verdicts[1].numbers},
        "fig6": [record_row(o) for o in f6],
        "fig7": [record_row(o) for o in r.fig7.optima],
        "fig7_zero_relaxed": record_row(z7) if z7 is not None else None,
        **_fig7_map_summary(r),
        "fig8": fig8,
        "verdicts": {str(k): _verdict_json(v) for k, v in verdicts.items()},
        "energy": energy,
    }


def _fig7_map_summary(r: ReadingStudy) -> dict:
    """The eta study at the map speed, where the reading has one."""
    f = r.fig7_map
    if f is None:
        return {}
    z = f.zero_relaxed
    return {
        "fig7_map_speed": f.speed,
        "fig7_map": [record_row(o) for o in f.optima],
        "fig7_map_zero_relaxed": record_row(z) if z is not None else None,
    }


def sensitivity_summary(row: SensitivityRow) -> dict:
    """One row of the sensitivity table for the summary."""
    return {
        "F_v": row.F_v,
        "regeneration": row.regeneration,
        "optima": [record_row(o) for o in row.optima],
        "eta_optima": [record_row(o) for o in row.eta_optima],
        "zero_relaxed": record_row(row.zero_relaxed) if row.zero_relaxed else None,
        "verdicts": {str(k): _verdict_json(v) for k, v in row.verdicts.items()},
        "largest": _contrib(largest_contributions(row.optima[-1]))
        if row.optima[-1].feasible
        else [],
    }


def write_sensitivity(rows: list[dict], folder: Path) -> None:
    """``sensitivity.csv`` (one line per F_v, regeneration and optimum) and ``.json``."""
    flat = []
    for r in rows:
        for o in r["optima"] + r["eta_optima"]:
            flat.append({"F_v": r["F_v"], "regeneration": r["regeneration"], **o})
    write_csv(folder / "sensitivity.csv", flat)
    write_text_atomic(folder / "sensitivity.json", json.dumps(round_floats(rows), indent=1) + "\n")
