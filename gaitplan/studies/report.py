"""The reproduction report: markdown generated from the summary data alone.

:func:`render_report` is a pure function of the summary (what
``summary.json`` holds, :mod:`gaitplan.studies.summary`) and of where the
figures are relative to the report; its prose is the template
``report_template.md`` shipped with the package, its tables and numbers are
generated. The summary is embedded at the end of the report
(:func:`extract_data`), so a report can be checked against its data.
"""

from __future__ import annotations

import json
import posixpath
from importlib.resources import files
from string import Template

from gaitplan.exceptions import ResultFileError
from gaitplan.studies.summary import READING_TITLES
from gaitplan.studies.verdicts import HOLDS

#: Format tag of the summary.
FORMAT = "gaitplan.reproduction/1"
DATA_BEGIN = "<!-- reproduction-data"
DATA_END = "reproduction-data -->"
#: Labels of the claims in the verdict table.
CLAIM_LABELS = {
    "1": "1. V = 0.4: GC cuts at large S, z_c; YML at large S, small z_c; FFL never "
    "binds; one minimum in S and z_c",
    "2": "2. min J lowest near 1.7 m/s; S* grows, z_c* falls with V",
    "3": "3. at 1.7 m/s min J falls with eta; eta 0.8 saves ~18 %",
    "4": "4. proposed beats both baselines at every V, more at low V (SC enforced)",
    "4_relaxed": "4'. the same, SC relaxed for the baselines",
}


def template() -> Template:
    """The report's template (package data)."""
    return Template(files("gaitplan.studies").joinpath("report_template.md").read_text())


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
    return posixpath.normpath(posixpath.join(summary["fig_prefix"], reading, name))


def render_report(summary: dict, fig_prefix: str = ".") -> str:
    """The markdown report of ``summary``, its figures at ``fig_prefix`` (relative to the report).

    Raises:
        ResultFileError: ``summary`` is not of :data:`FORMAT`.
    """
    if summary.get("format") != FORMAT:
        raise ResultFileError("summary.json", f"format is not {FORMAT!r}")
    s = {**summary, "fig_prefix": fig_prefix}
    cfg = s["settings"]
    names = list(s["readings"])
    where = posixpath.join(fig_prefix, "<reading>")
    run_line = (
        f"Run: {'reduced (--quick)' if s['quick'] else 'default'} resolution, "
        f"{s['n_jobs']} optimisation jobs on {s['workers']} worker process(es), "
        f"wall time {s['wall_time_s']:.1f} s (studies {s['compute_time_s']:.1f} s). "
        f"Figures and data files: `{where}/` (written by the command above)."
    )
    head = "| claim (the paper's section IV) | " + " | ".join(names) + " |"
    verdicts = [head, "|---|" + "---|" * len(names)]
    for k, label in CLAIM_LABELS.items():
        cells = [_verdict_cell(s["readings"][n]["verdicts"][k]) for n in names]
        verdicts.append(f"| {label} | " + " | ".join(cells) + " |")
    fields = {
        "command": s["command"],
        "run_line": run_line,
        "settings_rows": _settings_rows(cfg),
        "verdict_table": "\n".join(verdicts),
        "map_speed": f"{cfg['map_speed']:g}",
        "fig7_speed": f"{cfg['fig7_speed']:g}",
        **_claim1(s, names),
        "claim2_body": _claim2(s, names),
        "claim3_body": _claim3(s, names),
        "claim4_body": _claim4(s, names),
        "energy_table": _energy_table(s, names),
        "reasons": _reasons(s, names),
        **_sensitivity(s),
        "data": "\n".join([DATA_BEGIN, json.dumps(s, separators=(",", ":")), DATA_END]),
    }
    return template().substitute(fields)


def _settings_rows(cfg: dict) -> str:
    prob, b, motors = cfg["problem"], cfg["bounds"], cfg["problem"]["motors"]
    m = motors[0]
    same = all({k: v for k, v in x.items() if k != "joint"} ==
               {k: v for k, v in m.items() if k != "joint"} for x in motors)  # fmt: skip
    which = f"all {len(motors)} joints" if same else f"{m['joint']} (others in summary.json)"
    rows = [
        f"| robot | {prob['robot']['name']} ({prob['robot']['mass']:g} kg), "
        f"foot a = {prob['foot']['half_length']} m, b = {prob['foot']['half_width']} m, "
        f"eta = {prob['foot']['eta']} |",
        f"| code | gaitplan {prob['gaitplan_version']}, commit {prob['git_commit'] or 'unknown'} |",
        f"| gait | W = {prob['step_width']} m, C = {prob['clearance']} m, "
        f"T_ds / T = {prob['dsp_ratio']}, g = {prob['gravity']} m/s^2 |",
        f"| limits | mu = {prob['limits']['mu']}, Y_max = {prob['limits']['yaw_max']} N m, "
        f"leg margin {prob['limits']['leg_margin']} |",
        f"| motors ({which}) | R_a = {m['R_a']} Ohm, K_t = {m['K_t']} N m/A, "
        f"K_b = {m['K_b']} V s/rad, n = {m['n']}, F_v = {m['F_v']} N m s/rad |",
        f"| samples per step | {prob['options']['n_samples']} ({prob['options']['kinematics']} "
        "kinematics) |",
        f"| search box | S in [{b['step_length'][0]}, {b['step_length'][1]}] m, "
        f"z_c in [{b['com_height'][0]}, {b['com_height'][1]}] m; coarse grid "
        f"{cfg['grid_shape'][0]} x {cfg['grid_shape'][1]}, then SLSQP and a pattern search |",
        f"| Fig. 5 | V = {cfg['map_speed']} m/s, map {cfg['map_shape'][0]} x "
        f"{cfg['map_shape'][1]} (S x z_c), slices of {cfg['slice_points']} points |",
        f"| Fig. 6 | V = {_speeds(cfg['fig6_speeds'])} m/s |",
        f"| Fig. 7 | V = {cfg['fig7_speed']} m/s, eta = {_speeds(cfg['fig7_etas'])} |",
        f"| Fig. 8 | V = {_speeds(cfg['fig8_speeds'])} m/s |",
        f"| sensitivity | F_v in {cfg['sens_F_v']} N m s/rad x regeneration in "
        f"{cfg['sens_regeneration']}; V = {_speeds(cfg['sens_speeds'])} m/s, eta "
        f"{_speeds(cfg['sens_etas'])} at {cfg['fig7_speed']} m/s; map "
        f"{cfg['sens_map_shape'][0]} x {cfg['sens_map_shape'][1]} |",
    ]
    return "\n".join(rows)


def _claim1(s: dict, names: list[str]) -> dict[str, str]:
    table = [
        "| reading | optimum S*, z_c*, J* | binding | GC at large-S edge, upper half | "
        "YML at large-S edge, lower half | FFL cells on boundary | along S | along z_c |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for n in names:
        r = s["readings"][n]
        num = r["verdicts"]["1"]["numbers"]
        o = r["fig5"]["optimum"]
        table.append(
            f"| {n} | {_f(o['step_length'], '.3f')} m, {_f(o['com_height'], '.3f')} m, "
            f"{_f(o['msr'])} | {o['binding'] or '(interior)'} | "
            f"{_share_text(num, 'large_z', 'geometry')} | {_share_text(num, 'small_z', 'yaw')} | "
            f"{num['friction_on_boundary']} of {num['boundary_cells']} | "
            f"{_slice_text(num['slice_S'])} | {_slice_text(num['slice_z'])} |"
        )
    lines = []
    for n in names:
        v = s["readings"][n]["verdicts"]["1"]
        fig = _fig(s, n, "fig5_png")
        lines.append(f"- {n}: {_verdict_cell(v)} ({_checks(v)}). Figure: [{fig}]({fig}).")
    return {"claim1_table": "\n".join(table), "claim1_verdicts": "\n".join(lines)}


def _claim2(s: dict, names: list[str]) -> str:
    out = []
    for n in names:
        r = s["readings"][n]
        v = r["verdicts"]["2"]
        num = v["numbers"]
        fig = _fig(s, n, "fig6_png")
        out.append(f"### {READING_TITLES.get(n, n)}\n")
        out.append(
            f"{_verdict_cell(v)} ({_checks(v)}): lowest min J {_f(num['min_msr'])} at "
            f"V = {_f(num['best_speed'], '.2f')} m/s; rank correlation with V of S* "
            f"{_f(num['rank_corr_S'], '+.2f')}, of z_c* {_f(num['rank_corr_z'], '+.2f')}; "
            f"net change S* {_f(num['S_change'], '+.3f')} m, z_c* {_f(num['z_change'], '+.3f')} m. "
            f"Figure: [{fig}]({fig}).\n"
        )
        out.append(_optimum_table(r["fig6"], "V [m/s]", "speed", ".1f"))
    return "\n".join(out)


def _claim3(s: dict, names: list[str]) -> str:
    out = []
    for n in names:
        r = s["readings"][n]
        v = r["verdicts"]["3"]
        num = v["numbers"]
        fig = _fig(s, n, "fig7_png")
        out.append(f"### {READING_TITLES.get(n, n)}\n")
        out.append(
            f"{_verdict_cell(v)} ({_checks(v)}): J* {_f(num['msr_low'])} at eta = "
            f"{num['eta_low']}, {_f(num['msr_high'])} at eta = {num['eta_high']}: saving "
            f"{_pct(num['saving'])} (paper about 18 %); rank correlation of J* with eta "
            f"{_f(num['rank_corr'], '+.2f')}. Figure: [{fig}]({fig}).\n"
        )
        out.append(_optimum_table(r["fig7"], "eta", "eta", ".1f"))
        z = r["fig7_zero_relaxed"]
        if z is not None:
            ref = " (this value is the saving's reference)." if num["eta0_sc_relaxed"] else "."
            out.append(
                "eta = 0 has a point AZR (the sole centre; in double support the segment "
                "between the sole centres), which the pattern's ZMP leaves in double "
                f"support, so SC rejects it. With SC relaxed: J* {_opt_cell(z)}, "
                f"ZMP out by {_f(z['zmp_worst_mm'], '.2f')} mm{ref}\n"
            )
        e7 = r["energy"].get("fig7")
        if e7:
            out.append(
                f"Where the difference J*(eta {e7['eta_high']}) - J*(eta {e7['eta_low']}) = "
                f"{e7['delta_msr']:+.4f} comes from (joint kind summed over both legs, term, "
                f"delta J): {_contrib_text(e7['largest'])}.\n"
            )
    return "\n".join(out)


def _claim4(s: dict, names: list[str]) -> str:
    out = []
    for n in names:
        r = s["readings"][n]
        out.append(f"### {READING_TITLES.get(n, n)}\n")
        for key, label in (("4", "SC enforced"), ("4_relaxed", "SC relaxed for the baselines")):
            v = r["verdicts"][key]
            num = v["numbers"]
            out.append(
                f"- {label}: {_verdict_cell(v)} ({_checks(v)}): proposed lower at "
                f"{num['n_beaten']} of {num['n_speeds']} speeds; margin 1 - J_prop / "
                f"min(J_1, J_2) {_pct(num['margin_low_speed'])} at the lowest V, "
                f"{_pct(num['margin_high_speed'])} at the highest."
            )
        fig = _fig(s, n, "fig8_png")
        out.append(f"\nFigure: [{fig}]({fig}).\n")
        out.append(
            "| V [m/s] | proposed J* (S*, z_c*) | method 1 J* (S*, z_c*) | method 2 J* "
            "(S*, z_c*) | method 1, SC relaxed: J* (S*), ZMP out | method 2, SC relaxed: "
            "J* (S*), ZMP out |"
        )
        out.append("|---|---|---|---|---|---|")
        for row in r["fig8"]:
            out.append(
                f"| {row['speed']:.1f} | {_opt_cell(row['proposed'])} | "
                f"{_opt_cell(row['natural1/sc'])} | {_opt_cell(row['natural2/sc'])} | "
                f"{_relaxed_cell(row['natural1/sc_relaxed'])} | "
                f"{_relaxed_cell(row['natural2/sc_relaxed'])} |"
            )
        out.append("")
        for e in r["energy"]["fig8"]:
            out.append(
                f"- V = {e['speed']:.1f} m/s ({e['variant']}): J_prop - "
                f"J_{e['baseline']} = {e['delta_msr']:+.4f}; largest parts: "
                f"{_contrib_text(e['largest'])}."
            )
        out.append("")
    return "\n".join(out)


def _energy_table(s: dict, names: list[str]) -> str:
    out = [
        "| reading | V [m/s] | J* | heat | mechanical | viscous | largest contributions |",
        "|---|---|---|---|---|---|---|",
    ]
    for n in names:
        for e in s["readings"][n]["energy"]["fig6"]:
            sh = e["shares"]
            out.append(
                f"| {n} | {e['speed']:.1f} | {_f(e['msr'])} | {_f(sh['heat'])} | "
                f"{_f(sh['mechanical'])} | {_f(sh['viscous'])} | {_contrib_text(e['largest'])} |"
            )
    return "\n".join(out)


def _sensitivity(s: dict) -> dict[str, str]:
    cfg = s["settings"]
    sv = cfg["sens_speeds"]
    out = [
        "| F_v [N m s/rad] | regeneration | "
        + " | ".join(f"V = {v}: J* (S*, z_c*)" for v in sv)
        + f" | saving eta {cfg['sens_etas'][-1]} vs {cfg['sens_etas'][0]} at "
        f"{cfg['fig7_speed']} | claim 1 | claim 2 (on these V) | claim 3 |",
        "|---|---|" + "---|" * len(sv) + "---|---|---|---|",
    ]
    for row in s["sensitivity"]:
        v3 = row["verdicts"]["3"]
        cells = [_opt_cell(o) for o in row["optima"]]
        out.append(
            f"| {row['F_v']:g} | {'yes' if row['regeneration'] else 'no'} | "
            + " | ".join(cells)
            + f" | {_pct(v3['numbers']['saving'])} | {row['verdicts']['1']['verdict']} | "
            f"{row['verdicts']['2']['verdict']} | {v3['verdict']} |"
        )
    largest = [
        f"- F_v = {row['F_v']:g}, regeneration {'on' if row['regeneration'] else 'off'}: "
        f"{_contrib_text(row['largest'])}"
        for row in s["sensitivity"]
    ]
    return {"sensitivity_table": "\n".join(out), "sensitivity_largest": "\n".join(largest)}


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
        if v["1"]["verdict"] != HOLDS and o["feasible"]:
            lines.append(
                f"claim 1: at V = {s['settings']['map_speed']} m/s the optimum "
                f"(S* = {o['step_length']:.3f} m, z_c* = {o['com_height']:.3f} m) is held by "
                f"{o['binding'] or 'nothing'}; heat makes {_pct(_frac(o, 'heat'))} of J*, the "
                f"mechanical term {_pct(_frac(o, 'mechanical'))}"
            )
        if v["2"]["verdict"] != HOLDS and r["energy"]["fig6"]:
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
        if v["3"]["verdict"] != HOLDS and e7:
            lines.append(
                f"claim 3: J*(eta {e7['eta_high']}) - J*(eta {e7['eta_low']}) = "
                f"{e7['delta_msr']:+.4f}, mostly {_contrib_text(e7['largest'][:2])}"
            )
        for key in ("4", "4_relaxed"):
            if v[key]["verdict"] != HOLDS:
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
