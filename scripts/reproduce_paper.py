#!/usr/bin/env python3
"""Reproduce the paper's section IV (Figs. 5-8) and write the report docs/reproduction.md.

    .venv/bin/python scripts/reproduce_paper.py [--out DIR] [--quick] [--workers N] [--doc PATH]

Writes, into DIR (default results/paper), for each model reading
(``default``, ``as_printed``): the PNGs of Figs. 5-8, a CSV of every number
plotted and ``optima.json`` (every optimum with its per-joint energy); at the
top: ``sensitivity.csv`` / ``.json`` (F_v x regeneration) and ``summary.json``
(everything the report shows, rounded to 6 significant digits). The report is
then generated from ``summary.json`` alone (:func:`render_report`), and that
data is embedded at its end, so that the document can be checked against it.
Output files appear only when everything succeeded. Exit code 2 on bad input
(one line on stderr).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import shlex
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from gaitplan.cli.types import positive_int
from gaitplan.exceptions import GaitplanError, ResultFileError
from gaitplan.fileio import write_text_atomic
from gaitplan.progress import ProgressBar
from gaitplan.result_folder import ResultFolder
from gaitplan.scoring.problem import CONSTRAINT_NAMES, Problem
from gaitplan.search.main_job import settings
from gaitplan.search.runner import make_executor
from gaitplan.studies import paper as st

FORMAT = "gaitplan.reproduction/1"
DATA_BEGIN = "<!-- reproduction-data"
DATA_END = "reproduction-data -->"
READING_TITLES = {
    "default": "default (physical forces, consistent coefficients)",
    "as_printed": "as printed (force convention and coefficients as printed)",
}


# ----------------------------------------------------------------------------- CLI


def get_argument_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="results/paper", help="output folder (default %(default)s)")
    p.add_argument("--quick", action="store_true", help="reduced resolution (the tests')")
    p.add_argument("--workers", type=positive_int, default=None, help="processes (default: cores)")
    p.add_argument("--doc", default="docs/reproduction.md", help="report (default %(default)s)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    return p


def _check_doc(path: Path) -> None:
    if path.is_dir():
        raise ResultFileError(path, "is a folder, not a file")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise ResultFileError(path, "its folder does not exist or cannot be written")


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = get_argument_parser().parse_args(argv)
    doc = Path(args.doc)
    try:
        _check_doc(doc)
        folder = ResultFolder(args.out)
    except GaitplanError as exc:
        print(f"reproduce_paper: {exc}", file=sys.stderr)
        return 2
    try:
        with folder:
            run(args, folder.out, folder.staging, doc, argv)
            folder.commit()
        text = render_report(json.loads((folder.out / "summary.json").read_text()))
        write_text_atomic(doc, text)
    except GaitplanError as exc:
        print(f"reproduce_paper: {exc}", file=sys.stderr)
        return 2
    return 0


# ------------------------------------------------------------------------ the run


def run(args, out: Path, staging: Path, doc: Path, argv: list[str]) -> dict:
    """Run every study, write the data files and plots into ``staging``; the summary."""
    from gaitplan.robot.biped import load_paper_robot

    t0 = time.perf_counter()
    cfg = st.StudySettings.quick() if args.quick else st.StudySettings()
    robot = load_paper_robot()
    base = Problem(robot=robot)
    problems = {name: base.with_options(**ch) for name, ch in st.READINGS.items()}
    jobs: dict = {}
    for name, p in problems.items():
        jobs.update(st.reading_jobs(p, cfg, tag=name))
    sens = st.sensitivity_jobs(base, cfg)
    aliases = {}  # sensitivity jobs that the default reading already runs
    for key, spec in sens.items():
        tag = key[0]
        same = ("default", *key[1:])
        if tag[1:] == (base.motors.F_v, base.options.regeneration) and same in jobs:
            aliases[key] = same
        else:
            jobs[key] = spec
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    bar = ProgressBar(len(jobs), "reproducing", enabled=not args.no_progress)
    executor = make_executor("processes", workers)
    try:
        results = st.run_jobs(jobs, executor, progress=lambda d, n: bar.update(d, "optima"))
    finally:
        if executor is not None:
            executor.shutdown()
    for key, same in aliases.items():
        results[key] = results[same]
    readings = {n: st.assemble_reading(n, p, cfg, results, tag=n) for n, p in problems.items()}
    sens_rows = st.assemble_sensitivity(base, cfg, results)
    compute_s = time.perf_counter() - t0
    summary = {
        "format": FORMAT,
        "command": " ".join(["python scripts/reproduce_paper.py", *map(shlex.quote, argv)]).strip(),
        "quick": bool(args.quick),
        "workers": workers,
        "n_jobs": len(jobs),
        "fig_prefix": Path(os.path.relpath(out.resolve(), doc.resolve().parent)).as_posix(),
        "settings": _settings(cfg, base),
        "readings": {},
        "sensitivity": [_sens_row(r, cfg) for r in sens_rows],
    }
    for name, r in readings.items():
        folder = staging / name
        folder.mkdir()
        files = write_reading(r, folder)
        summary["readings"][name] = _reading_summary(r, files)
    write_sensitivity(summary["sensitivity"], staging)
    summary["wall_time_s"] = time.perf_counter() - t0
    summary["compute_time_s"] = compute_s
    summary = _round(summary)
    (staging / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary


def _settings(cfg: st.StudySettings, problem: Problem) -> dict:
    d = asdict(cfg)
    d["problem"] = settings(problem, cfg.bounds)
    d["problem"]["motors"] = asdict(problem.motors)
    d["problem"]["options"].pop("method", None)
    return d


# -------------------------------------------------------------------- data files


def _num(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _round(obj, sig: int = 6):
    """Floats to ``sig`` significant digits (NaN/inf to None), recursively."""
    if isinstance(obj, dict):
        return {str(k): _round(v, sig) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_round(v, sig) for v in obj]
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


def _record_row(o: st.OptimumRecord) -> dict:
    shares = st.term_shares(o) if o.feasible else dict.fromkeys(st.TERMS, math.nan)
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
        **{f"msr_{t}": shares[t] for t in st.TERMS},
    }


def _write_csv(path: Path, rows: list[dict]) -> Path:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if isinstance(v, float) and not math.isfinite(v) else v)
                        for k, v in r.items()})  # fmt: skip
    return path


def _record_json(o: st.OptimumRecord) -> dict:
    d = _record_row(o)
    d["binding"] = list(o.binding)
    d["energy_J"] = o.energy_J
    d["joints"] = {
        n: {t: getattr(o, t)[i] for t in (*st.TERMS, "energy")} for i, n in enumerate(o.joint_names)
    }
    return d


def write_reading(r: st.ReadingStudy, folder: Path) -> dict[str, str]:
    """CSV, JSON and PNG files of one reading; {role: file name}."""
    from gaitplan.search.optimizer import FeasibilityMap
    from gaitplan.viz.plots import plot_feasibility, plot_sweep
    from gaitplan.viz.study_plots import plot_eta, plot_methods

    f5 = r.fig5
    grid = FeasibilityMap(f5.speed, f5.step_length, f5.com_height, f5.msr, f5.feasible, f5.ok)
    cut = grid.cut_by()
    rows = []
    for iz, z in enumerate(f5.com_height):
        for i_s, s in enumerate(f5.step_length):
            rows.append({
                "step_length": s, "com_height": z, "msr": f5.msr[iz, i_s],
                "feasible": bool(f5.feasible[iz, i_s]),
                **{f"ok_{n}": bool(f5.ok[n][iz, i_s]) for n in CONSTRAINT_NAMES},
                "cut_by": CONSTRAINT_NAMES[cut[iz, i_s]] if cut[iz, i_s] >= 0 else "",
            })  # fmt: skip
    files = {"fig5_map_csv": _write_csv(folder / "fig5_map.csv", rows).name}
    slices = [{"axis": "S", "step_length": x, "com_height": f5.optimum.com_height, "msr": y}
              for x, y in zip(f5.slice_S, f5.slice_S_msr, strict=True)]  # fmt: skip
    slices += [{"axis": "z_c", "step_length": f5.optimum.step_length, "com_height": x, "msr": y}
               for x, y in zip(f5.slice_z, f5.slice_z_msr, strict=True)]  # fmt: skip
    files["fig5_slices_csv"] = _write_csv(folder / "fig5_slices.csv", slices).name
    title = READING_TITLES.get(r.name, r.name)
    files["fig5_png"] = plot_feasibility(
        grid,
        folder / "fig5_feasibility.png",
        f5.optimum,
        slices={"S": (f5.slice_S, f5.slice_S_msr), "z_c": (f5.slice_z, f5.slice_z_msr)},
        title=f"Fig. 5, V = {f5.speed:.2f} m/s, reading: {title}",
    ).name
    files["fig6_csv"] = _write_csv(
        folder / "fig6_optimum_vs_speed.csv", [_record_row(o) for o in r.fig6.optima]
    ).name
    files["fig6_png"] = plot_sweep(
        r.fig6.optima, folder / "fig6_optimum_vs_speed.png", title=f"Fig. 6, reading: {title}"
    ).name
    files["fig7_csv"] = _write_csv(
        folder / "fig7_eta.csv", [_record_row(o) for o in r.fig7.optima]
    ).name
    files["fig7_png"] = plot_eta(
        r.fig7, folder / "fig7_eta.png", title=f"Fig. 7, V = {r.fig7.speed} m/s, reading: {title}"
    ).name
    rows8 = [_record_row(o) for o in r.fig8.proposed]
    for opts in r.fig8.baselines.values():
        rows8 += [_record_row(o) for o in opts]
    files["fig8_csv"] = _write_csv(folder / "fig8_methods.csv", rows8).name
    files["fig8_png"] = plot_methods(
        r.fig8, folder / "fig8_methods.png", title=f"Fig. 8, reading: {title}"
    ).name
    if r.fig7.zero_relaxed is not None:
        rows7 = [_record_row(r.fig7.zero_relaxed)]
        _write_csv(folder / "fig7_eta0_sc_relaxed.csv", rows7)
        files["fig7_eta0_csv"] = "fig7_eta0_sc_relaxed.csv"
    every = {
        "reading": r.name,
        "options": r.options,
        "fig5_optimum": _record_json(f5.optimum),
        "fig6": [_record_json(o) for o in r.fig6.optima],
        "fig7": [_record_json(o) for o in r.fig7.optima],
        "fig8_proposed": [_record_json(o) for o in r.fig8.proposed],
        "fig8_baselines": {
            f"{m}/{v}": [_record_json(o) for o in opts] for (m, v), opts in r.fig8.baselines.items()
        },
    }
    (folder / "optima.json").write_text(json.dumps(_round(every, 12), indent=1) + "\n")
    files["optima_json"] = "optima.json"
    return files


def _verdict_json(v: st.Verdict) -> dict:
    return {"claim": v.claim, "verdict": v.verdict, "checks": v.checks, "numbers": v.numbers}


def _contrib(items) -> list[dict]:
    return [{"joint": j, "term": t, "msr": x} for j, t, x in items]


def _reading_summary(r: st.ReadingStudy, files: dict[str, str]) -> dict:
    verdicts = st.reading_verdicts(r)
    f6 = r.fig6.optima
    feas6 = [o for o in f6 if o.feasible]
    energy: dict = {"fig6": []}
    if feas6:
        best = min(feas6, key=lambda o: o.msr)
        picks = {id(o): o for o in (feas6[0], best, feas6[-1])}.values()
        for o in sorted(picks, key=lambda o: o.speed):
            energy["fig6"].append({
                "speed": o.speed, "msr": o.msr, "shares": st.term_shares(o),
                "largest": _contrib(st.largest_contributions(o)),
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
            "shares_low": st.term_shares(lo),
            "shares_high": st.term_shares(hi),
            "largest": _contrib(st.difference_contributions(hi, lo)),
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
                "largest": _contrib(st.difference_contributions(p, b)),
            })  # fmt: skip
    fig8 = []
    for i, p in enumerate(r.fig8.proposed):
        row = {"speed": p.speed, "proposed": _record_row(p)}
        for (m, v), opts in r.fig8.baselines.items():
            row[f"{m}/{v}"] = _record_row(opts[i])
        fig8.append(row)
    return {
        "options": r.options,
        "files": files,
        "fig5": {"optimum": _record_row(r.fig5.optimum), "numbers": verdicts[1].numbers},
        "fig6": [_record_row(o) for o in f6],
        "fig7": [_record_row(o) for o in r.fig7.optima],
        "fig7_zero_relaxed": _record_row(z7) if z7 is not None else None,
        "fig8": fig8,
        "verdicts": {str(k): _verdict_json(v) for k, v in verdicts.items()},
        "energy": energy,
    }


def _sens_row(row: st.SensitivityRow, cfg: st.StudySettings) -> dict:
    return {
        "F_v": row.F_v,
        "regeneration": row.regeneration,
        "optima": [_record_row(o) for o in row.optima],
        "eta_optima": [_record_row(o) for o in row.eta_optima],
        "zero_relaxed": _record_row(row.zero_relaxed) if row.zero_relaxed else None,
        "verdicts": {str(k): _verdict_json(v) for k, v in row.verdicts.items()},
        "largest": _contrib(st.largest_contributions(row.optima[-1]))
        if row.optima[-1].feasible
        else [],
    }


def write_sensitivity(rows: list[dict], folder: Path) -> None:
    """``sensitivity.csv`` (one line per F_v, regeneration and optimum) and ``.json``."""
    flat = []
    for r in rows:
        for o in r["optima"] + r["eta_optima"]:
            flat.append({"F_v": r["F_v"], "regeneration": r["regeneration"], **o})
    _write_csv(folder / "sensitivity.csv", flat)
    (folder / "sensitivity.json").write_text(json.dumps(_round(rows), indent=1) + "\n")


# ------------------------------------------------------------------------ report


def _f(x, fmt: str = ".4f") -> str:
    if x is None:
        return "-"
    text = format(x, fmt)
    # a value that rounds to zero prints as zero, not "-0.0000"
    return text.replace("-", "", 1) if text.startswith("-") and float(text) == 0 else text


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def _verdict_cell(v: dict) -> str:
    return f"**{v['verdict']}**"


def _checks(v: dict) -> str:
    return "; ".join(f"{k}: {'yes' if ok else 'no'}" for k, ok in v["checks"].items())


def _contrib_text(items: list[dict]) -> str:
    return ", ".join(f"{c['joint']} {c['term']} {c['msr']:+.4f}" for c in items) or "-"


def _fig(summary: dict, reading: str, key: str) -> str:
    name = summary["readings"][reading]["files"][key]
    return f"{summary['fig_prefix']}/{reading}/{name}"


_HAND_WRITTEN = """\
## How to read this report

This file is generated by `scripts/reproduce_paper.py` from the `summary.json`
it writes (the same data is embedded at the end of this file); only this
section is hand-written in the script's template. Every verdict is computed
from the numbers shown next to it by the functions of `gaitplan/study.py`
(`claim1_verdict` .. `claim4_verdict`, whose docstrings give the thresholds).

- **Readings.** *default* is the model of MODEL.md as decided there (physical
  leg forces F = m (xdd, ydd, g), energy coefficients consistent with the motor
  equations, F_v = 0, regeneration on). *as printed* takes the paper's printed
  force convention m (-xdd, -ydd, g) and its printed energy coefficients.
- **Baselines.** The natural-ZMP patterns' smoothed ZMP leaves the AZR just
  after touch-down for any step longer than 2 eta a / (1 - T_ds/T) = 0.15 m
  (docs/natural_zmp.md). The main result scores them with SC enforced, like
  every other method; the *SC relaxed* variant drops SC for the baselines only
  (their reference ZMP is inside the allowed region by construction), and
  reports how far the followed ZMP leaves it at the optimum (column "ZMP out").
- **eta = 0.** The AZR of eta = 0 is a point (the sole centre), and in double
  support the allowed region is the segment between the two sole centres,
  which the pattern's ZMP does not follow exactly: SC rejects every eta = 0
  gait. Fig. 7 therefore also shows eta = 0 with SC relaxed, and the eta 0.8
  vs 0 saving uses that value when the SC-enforced point is infeasible.
- **Why the optimum hugs the bounds.** The cost is J = E / (m g S), E the
  motors' energy per step (heat a tau^2 + mechanical b tau qdot + viscous
  c qdot^2, summed over the 12 joints). With F_v = 0 there is no viscous term,
  and with regeneration the mechanical term integrates to the net work of the
  joints over a periodic step, which is zero on level ground: what is left is
  the heat of carrying the weight, a tau^2 over the step time T = S / V. Per
  metre that is (heat rate) / (m g V), whatever S: so the optimiser minimises
  the heat rate, i.e. the joint torques of supporting 60 kg, which straight
  legs (the highest z_c the legs reach) and short steps (little sway, the legs
  closest to straight) minimise, and J falls like 1 / V. The shares of J by
  term in the energy sections below show how close each reading is to this.
  Motor friction (F_v > 0) or no regeneration add costs that grow with joint
  speed; the sensitivity table shows how far they move the optimum.
- **Why a ZMP away from the ankle costs energy.** With massless legs the ankle
  torque of the support leg is about the weight m g times the ZMP's distance
  from the ankle (plus the horizontal force times the ankle height). When the
  heat a tau^2 is the only cost, every millimetre the ZMP moves under the sole
  is paid in ankle (and, through the leg, hip) torque, while the variable
  ZMP's benefit, smaller COM accelerations, is small next to gravity in the
  short steps the optimum takes. The proposed pattern puts the lateral ZMP at
  the AZR's inner edge (W/2 - eta b, that is eta b from the ankle) in single
  support; the fixed ZMP and method 1 keep it under the ankle. Where the
  breakdowns below show roll-joint heat carrying a difference, this is the
  mechanism; under the as-printed force convention the horizontal force part
  changes sign, and with it the balance of these torques.
"""


def render_report(summary: dict) -> str:
    """The markdown report from the data of ``summary.json`` (a pure function)."""
    if summary.get("format") != FORMAT:
        raise ResultFileError("summary.json", f"format is not {FORMAT!r}")
    s = summary
    cfg = s["settings"]
    prob = cfg["problem"]
    names = list(s["readings"])
    L: list[str] = []
    add = L.append
    add("# Reproduction of Shin and Kim (ICROS 2011), section IV: Figs. 5-8\n")
    add("Generated; do not edit. Produced by (from the project root):\n")
    add(f"```bash\n.venv/bin/{s['command']}\n```\n")
    add(
        f"Run: {'reduced (--quick)' if s['quick'] else 'default'} resolution, "
        f"{s['n_jobs']} optimisation jobs on {s['workers']} worker process(es), "
        f"wall time {s['wall_time_s']:.1f} s (studies {s['compute_time_s']:.1f} s). "
        f"Figures and data files: `{s['fig_prefix']}/<reading>/` (written by the command "
        "above).\n"
    )
    b = cfg["bounds"]
    add("Settings:\n")
    add("| setting | value |\n|---|---|")
    add(f"| robot | {prob['robot']}, foot a = {prob['foot']['half_length']} m, "
        f"b = {prob['foot']['half_width']} m, eta = {prob['foot']['eta']} |")  # fmt: skip
    add(f"| gait | W = {prob['step_width']} m, C = {prob['clearance']} m, "
        f"T_ds / T = {prob['dsp_ratio']} |")  # fmt: skip
    add(f"| limits | mu = {prob['limits']['mu']}, Y_max = {prob['limits']['yaw_max']} N m, "
        f"leg margin {prob['limits']['leg_margin']} |")  # fmt: skip
    m = prob["motors"]
    add(f"| motors | R_a = {m['R_a']} Ohm, K_t = {m['K_t']} N m/A, K_b = {m['K_b']} V s/rad, "
        f"n = {m['n']}, F_v = {m['F_v']} N m s/rad |")  # fmt: skip
    add(f"| samples per step | {prob['options']['n_samples']} ({prob['options']['kinematics']} "
        "kinematics) |")  # fmt: skip
    add(f"| search box | S in [{b['step_length'][0]}, {b['step_length'][1]}] m, "
        f"z_c in [{b['com_height'][0]}, {b['com_height'][1]}] m; coarse grid "
        f"{cfg['grid_shape'][0]} x {cfg['grid_shape'][1]}, then SLSQP and a pattern "
        "search |")  # fmt: skip
    add(f"| Fig. 5 | V = {cfg['map_speed']} m/s, map {cfg['map_shape'][0]} x "
        f"{cfg['map_shape'][1]} (S x z_c), slices of {cfg['slice_points']} points |")  # fmt: skip
    add(f"| Fig. 6 | V = {_speeds(cfg['fig6_speeds'])} m/s |")
    add(f"| Fig. 7 | V = {cfg['fig7_speed']} m/s, eta = {_speeds(cfg['fig7_etas'])} |")
    add(f"| Fig. 8 | V = {_speeds(cfg['fig8_speeds'])} m/s |")
    add(f"| sensitivity | F_v in {cfg['sens_F_v']} N m s/rad x regeneration in "
        f"{cfg['sens_regeneration']}; V = {_speeds(cfg['sens_speeds'])} m/s, eta "
        f"{_speeds(cfg['sens_etas'])} at {cfg['fig7_speed']} m/s; map "
        f"{cfg['sens_map_shape'][0]} x {cfg['sens_map_shape'][1]} |\n")  # fmt: skip

    add("## Verdicts\n")
    head = "| claim (MODEL.md section 10) | " + " | ".join(names) + " |"
    add(head + "\n|---|" + "---|" * len(names))
    labels = {
        "1": "1. V = 0.4: GC cuts at large S, z_c; YML at large S, small z_c; FFL never "
        "binds; one minimum in S and z_c",
        "2": "2. min J lowest near 1.7 m/s; S* grows, z_c* falls with V",
        "3": "3. at 1.7 m/s min J falls with eta; eta 0.8 saves ~18 %",
        "4": "4. proposed beats both baselines at every V, more at low V (SC enforced)",
        "4_relaxed": "4'. the same, SC relaxed for the baselines",
    }
    for k, label in labels.items():
        cells = [_verdict_cell(s["readings"][n]["verdicts"][k]) for n in names]
        add(f"| {label} | " + " | ".join(cells) + " |")
    add("")
    add(_HAND_WRITTEN)

    add("## Claim 1: the feasible region and J at V = 0.4 m/s (Fig. 5)\n")
    add("Paper: the region is bounded by GC at large S and z_c and by YML at large S "
        "and small z_c; FFL does not bind; J is parabola-like with a single minimum "
        "along S and along z_c.\n")  # fmt: skip
    add("| reading | optimum S*, z_c*, J* | binding | GC at large-S edge, upper half | "
        "YML at large-S edge, lower half | FFL cells on boundary | along S | "
        "along z_c |")  # fmt: skip
    add("|---|---|---|---|---|---|---|---|")
    for n in names:
        r = s["readings"][n]
        num = r["verdicts"]["1"]["numbers"]
        o = r["fig5"]["optimum"]
        add(f"| {n} | {_f(o['step_length'], '.3f')} m, {_f(o['com_height'], '.3f')} m, "
            f"{_f(o['msr'])} | {o['binding'] or '(interior)'} | "
            f"{_share_text(num, 'large_z', 'geometry')} | {_share_text(num, 'small_z', 'yaw')} | "
            f"{num['friction_on_boundary']} of {num['boundary_cells']} | "
            f"{_slice_text(num['slice_S'])} | {_slice_text(num['slice_z'])} |")  # fmt: skip
    add("")
    for n in names:
        v = s["readings"][n]["verdicts"]["1"]
        add(f"- {n}: {_verdict_cell(v)} ({_checks(v)}). "
            f"Figure: [{_fig(s, n, 'fig5_png')}]({_fig(s, n, 'fig5_png')}).")  # fmt: skip
    add("\nThe edge columns count, over the map rows of each half of the feasible z_c "
        "range, how often the constraint is violated in the first infeasible cell past "
        "the largest feasible S. 'along S / z_c': where J is least on the slice through "
        "the optimum and whether that minimum is inside the slice's feasible "
        "stretch.\n")  # fmt: skip

    add("## Claim 2: optimum against speed (Fig. 6)\n")
    add("Paper: min J is lowest near V = 1.7 m/s; S* grows and z_c* falls with V.\n")
    for n in names:
        r = s["readings"][n]
        v = r["verdicts"]["2"]
        num = v["numbers"]
        add(f"### {READING_TITLES.get(n, n)}\n")
        add(f"{_verdict_cell(v)} ({_checks(v)}): lowest min J {_f(num['min_msr'])} at "
            f"V = {_f(num['best_speed'], '.2f')} m/s; rank correlation with V of S* "
            f"{_f(num['rank_corr_S'], '+.2f')}, of z_c* {_f(num['rank_corr_z'], '+.2f')}; "
            f"net change S* {_f(num['S_change'], '+.3f')} m, z_c* {_f(num['z_change'], '+.3f')} m. "
            f"Figure: [{_fig(s, n, 'fig6_png')}]({_fig(s, n, 'fig6_png')}).\n")  # fmt: skip
        add(_optimum_table(r["fig6"], "V [m/s]", "speed", ".1f"))
    add("J shares: the contribution of each energy term to J* (heat a tau^2, mechanical "
        "b tau qdot, viscous c qdot^2, summed over the joints).\n")  # fmt: skip

    add("## Claim 3: min J against eta at V = 1.7 m/s (Fig. 7)\n")
    add("Paper: min J falls as eta grows; eta = 80 % uses about 18 % less energy than "
        "eta = 0 (the fixed ZMP).\n")  # fmt: skip
    for n in names:
        r = s["readings"][n]
        v = r["verdicts"]["3"]
        num = v["numbers"]
        add(f"### {READING_TITLES.get(n, n)}\n")
        add(f"{_verdict_cell(v)} ({_checks(v)}): J* {_f(num['msr_low'])} at eta = "
            f"{num['eta_low']}, {_f(num['msr_high'])} at eta = {num['eta_high']}: saving "
            f"{_pct(num['saving'])} (paper about 18 %); rank correlation of J* with eta "
            f"{_f(num['rank_corr'], '+.2f')}. "
            f"Figure: [{_fig(s, n, 'fig7_png')}]({_fig(s, n, 'fig7_png')}).\n")  # fmt: skip
        add(_optimum_table(r["fig7"], "eta", "eta", ".1f"))
        z = r["fig7_zero_relaxed"]
        if z is not None:
            add(f"eta = 0 has a point AZR (the sole centre; in double support the segment "
                f"between the sole centres), which the pattern's ZMP leaves in double "
                f"support, so SC rejects it. With SC relaxed: J* {_opt_cell(z)}, "
                f"ZMP out by {_f(z['zmp_worst_mm'], '.2f')} mm"
                + (" (this value is the saving's reference)."
                   if num["eta0_sc_relaxed"] else "."))  # fmt: skip
            add("")
        e7 = r["energy"].get("fig7")
        if e7:
            add(f"Where the difference J*(eta {e7['eta_high']}) - J*(eta {e7['eta_low']}) = "
                f"{e7['delta_msr']:+.4f} comes from (joint kind summed over both legs, term, "
                f"delta J): {_contrib_text(e7['largest'])}.\n")  # fmt: skip

    add("## Claim 4: proposed vs the natural-ZMP baselines (Fig. 8)\n")
    add("Paper: over V = 0.4 .. 1.7 m/s the proposed method uses less energy than "
        "method 1 (natural ZMP, lateral ZMP at the sole centre) and method 2 (lateral "
        "arc), more so at low speed. Each method at its own optimum.\n")  # fmt: skip
    for n in names:
        r = s["readings"][n]
        add(f"### {READING_TITLES.get(n, n)}\n")
        for key, label in (("4", "SC enforced"), ("4_relaxed", "SC relaxed for the baselines")):
            v = r["verdicts"][key]
            num = v["numbers"]
            add(f"- {label}: {_verdict_cell(v)} ({_checks(v)}): proposed lower at "
                f"{num['n_beaten']} of {num['n_speeds']} speeds; margin 1 - J_prop / "
                f"min(J_1, J_2) {_pct(num['margin_low_speed'])} at the lowest V, "
                f"{_pct(num['margin_high_speed'])} at the highest.")  # fmt: skip
        add(f"\nFigure: [{_fig(s, n, 'fig8_png')}]({_fig(s, n, 'fig8_png')}).\n")
        add(
            "| V [m/s] | proposed J* (S*, z_c*) | method 1 J* (S*, z_c*) | method 2 J* "
            "(S*, z_c*) | method 1, SC relaxed: J* (S*), ZMP out | method 2, SC relaxed: "
            "J* (S*), ZMP out |"
        )
        add("|---|---|---|---|---|---|")
        for row in r["fig8"]:
            add(f"| {row['speed']:.1f} | {_opt_cell(row['proposed'])} | "
                f"{_opt_cell(row['natural1/sc'])} | {_opt_cell(row['natural2/sc'])} | "
                f"{_relaxed_cell(row['natural1/sc_relaxed'])} | "
                f"{_relaxed_cell(row['natural2/sc_relaxed'])} |")  # fmt: skip
        add("\nZMP out: the followed ZMP's worst signed distance outside the allowed "
            "region at that optimum [mm]; negative = inside.\n")  # fmt: skip
        for e in r["energy"]["fig8"]:
            add(f"- V = {e['speed']:.1f} m/s ({e['variant']}): J_prop - "
                f"J_{e['baseline']} = {e['delta_msr']:+.4f}; largest parts: "
                f"{_contrib_text(e['largest'])}.")  # fmt: skip
        add("")

    add("## Energy breakdown at the optima\n")
    add("Share of J* by term and the three largest (joint kind, term) contributions, at "
        "the slowest speed, the speed of least J* and the fastest (Fig. 6 optima).\n")  # fmt: skip
    add("| reading | V [m/s] | J* | heat | mechanical | viscous | largest contributions |")
    add("|---|---|---|---|---|---|---|")
    for n in names:
        for e in s["readings"][n]["energy"]["fig6"]:
            sh = e["shares"]
            add(f"| {n} | {e['speed']:.1f} | {_f(e['msr'])} | {_f(sh['heat'])} | "
                f"{_f(sh['mechanical'])} | {_f(sh['viscous'])} | "
                f"{_contrib_text(e['largest'])} |")  # fmt: skip
    add("")
    add(_reasons(s, names))

    add("## Sensitivity: motor friction F_v and regeneration (default reading)\n")
    sv = cfg["sens_speeds"]
    add("| F_v [N m s/rad] | regeneration | "
        + " | ".join(f"V = {v}: J* (S*, z_c*)" for v in sv)
        + f" | saving eta {cfg['sens_etas'][-1]} vs {cfg['sens_etas'][0]} at "
        f"{cfg['fig7_speed']} | claim 1 | claim 2 (on these V) | claim 3 |")  # fmt: skip
    add("|---|---|" + "---|" * len(sv) + "---|---|---|---|")
    for row in s["sensitivity"]:
        v3 = row["verdicts"]["3"]
        cells = [_opt_cell(o) for o in row["optima"]]
        add(f"| {row['F_v']:g} | {'yes' if row['regeneration'] else 'no'} | "
            + " | ".join(cells)
            + f" | {_pct(v3['numbers']['saving'])} | {row['verdicts']['1']['verdict']} | "
            f"{row['verdicts']['2']['verdict']} | {v3['verdict']} |")  # fmt: skip
    add("")
    add("Largest contributions at the fastest of these speeds:\n")
    for row in s["sensitivity"]:
        add(f"- F_v = {row['F_v']:g}, regeneration {'on' if row['regeneration'] else 'off'}: "
            f"{_contrib_text(row['largest'])}")  # fmt: skip
    add("\nClaim 4 is not part of the sensitivity table (each baseline optimum costs "
        "about 1 s; see the readings above). The F_v = 0, regeneration-on row is the "
        "default reading itself.\n")  # fmt: skip
    add(DATA_BEGIN)
    add(json.dumps(s, separators=(",", ":")))
    add(DATA_END)
    return "\n".join(L) + "\n"


def _speeds(v) -> str:
    v = list(v)
    if len(v) > 4:
        return f"{v[0]:g} .. {v[-1]:g} ({len(v)} values)"
    return ", ".join(f"{x:g}" for x in v)


def _share_text(num: dict, part: str, name: str) -> str:
    rows = num["edge_rows"][part]
    k = num["edge_cuts"][part].get(name, 0)
    others = ", ".join(f"{c} {m}" for c, m in sorted(num["edge_cuts"][part].items()) if c != name)
    return f"{k} of {rows} rows" + (f" (also: {others})" if others else "")


def _slice_text(d: dict) -> str:
    if d["argmin"] is None:
        return "no feasible point"
    where = "interior" if d["interior"] else "at the end of its feasible stretch"
    return f"min at {d['argmin']:.3f} m, {where} [{d['lo']:.3f}, {d['hi']:.3f}]"


def _opt_cell(o: dict) -> str:
    if not o["feasible"]:
        return "infeasible"
    return f"{_f(o['msr'])} ({_f(o['step_length'], '.3f')}, {_f(o['com_height'], '.3f')})"


def _relaxed_cell(o: dict) -> str:
    if not o["feasible"]:
        return "infeasible"
    return f"{_f(o['msr'])} ({_f(o['step_length'], '.3f')}), {_f(o['zmp_worst_mm'], '+.2f')} mm"


def _optimum_table(rows: list[dict], label: str, key: str, fmt: str) -> str:
    out = [
        f"| {label} | S* [m] | z_c* [m] | T [s] | J* | binding | J share heat | "
        "mechanical | viscous |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for o in rows:
        if not o["feasible"]:
            out.append(f"| {o[key]:{fmt}} | infeasible | | | | | | | |")
            continue
        out.append(
            f"| {o[key]:{fmt}} | {_f(o['step_length'], '.3f')} | {_f(o['com_height'], '.3f')} | "
            f"{_f(o['step_time'], '.3f')} | {_f(o['msr'])} | {o['binding'] or '(interior)'} | "
            f"{_f(o['msr_heat'])} | {_f(o['msr_mechanical'])} | {_f(o['msr_viscous'])} |"
        )
    return "\n".join(out) + "\n"


def _reasons(s: dict, names: list[str]) -> str:
    """Generated reasons for the claims that do not hold, from the breakdown numbers."""
    out = ["### Why claims do not hold (generated from the numbers above)\n"]
    for n in names:
        r = s["readings"][n]
        v = r["verdicts"]
        lines = []
        o = r["fig5"]["optimum"]
        if v["1"]["verdict"] != st.HOLDS and o["feasible"]:
            lines.append(
                f"claim 1: at V = {s['settings']['map_speed']} m/s the optimum "
                f"(S* = {o['step_length']:.3f} m, z_c* = {o['com_height']:.3f} m) is held by "
                f"{o['binding'] or 'nothing'}; heat makes {_pct(_frac(o, 'heat'))} of J*, the "
                f"mechanical term {_pct(_frac(o, 'mechanical'))}"
            )
        if v["2"]["verdict"] != st.HOLDS and r["energy"]["fig6"]:
            e = r["energy"]["fig6"]
            lines.append(
                "claim 2: J* = "
                + ", ".join(f"{x['msr']:.4f} at {x['speed']:.1f} m/s" for x in e)
                + "; heat share of J* "
                + ", ".join(_pct(x["shares"]["heat"] / x["msr"]) for x in e)
                + f"; largest part at {e[-1]['speed']:.1f} m/s: "
                + _contrib_text(e[-1]["largest"][:1])
            )
        e7 = r["energy"].get("fig7")
        if v["3"]["verdict"] != st.HOLDS and e7:
            lines.append(
                f"claim 3: J*(eta {e7['eta_high']}) - J*(eta {e7['eta_low']}) = "
                f"{e7['delta_msr']:+.4f}, mostly {_contrib_text(e7['largest'][:2])}"
            )
        for key in ("4", "4_relaxed"):
            if v[key]["verdict"] != st.HOLDS:
                variant = "sc" if key == "4" else "sc_relaxed"
                parts = [e for e in r["energy"]["fig8"] if e["variant"] == variant]
                lines.append(
                    f"claim {key.replace('_relaxed', chr(39))}: "
                    + "; ".join(
                        f"at {e['speed']:.1f} m/s J_prop - J_{e['baseline']} = "
                        f"{e['delta_msr']:+.4f}, mostly {_contrib_text(e['largest'][:2])}"
                        for e in parts
                    )
                )
        if lines:
            out.append(f"- **{n}**:")
            out += [f"  - {x}." for x in lines]
    return "\n".join(out) + "\n"


def _frac(o: dict, term: str):
    if o["msr"] in (None, 0) or o[f"msr_{term}"] is None:
        return None
    return o[f"msr_{term}"] / o["msr"]


def extract_data(text: str) -> dict:
    """The summary embedded in a generated report."""
    i, j = text.rfind(DATA_BEGIN), text.rfind(DATA_END)
    if i < 0 or j < i:
        raise ResultFileError("report", "has no embedded reproduction data")
    return json.loads(text[i + len(DATA_BEGIN) : j])


if __name__ == "__main__":
    sys.exit(main())
