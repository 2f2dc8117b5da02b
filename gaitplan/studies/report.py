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
from gaitplan.studies.records import TERMS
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
    "3_map": "3 at the map speed (readings whose robot does not walk at 1.7 m/s)",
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


def _verdict_cell(v: dict | None) -> str:
    return "-" if v is None else f"**{v['verdict']}**"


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
        cells = [_verdict_cell(s["readings"][n]["verdicts"].get(k)) for n in names]
        if k == "3_map":
            if not any(c != "-" for c in cells):
                continue
            label = f"3 at V = {cfg['map_speed']:g} m/s (readings whose robot does not walk at 1.7)"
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
        "physical_body": _physical(s),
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
        f"{cfg['grid_shape'][0]} x {cfg['grid_shape'][1]}, then a pattern search |",
        f"| Fig. 5 | V = {cfg['map_speed']} m/s, map {cfg['map_shape'][0]} x "
        f"{cfg['map_shape'][1]} (S x z_c), slices of {cfg['slice_points']} points |",
        f"| Fig. 6 | V = {_speeds(cfg['fig6_speeds'])} m/s |",
        f"| Fig. 7 | V = {cfg['fig7_speed']} m/s, eta = {_speeds(cfg['fig7_etas'])} |",
        f"| Fig. 8 | V = {_speeds(cfg['fig8_speeds'])} m/s |",
        *_physical_settings_rows(cfg),
        f"| sensitivity | F_v in {cfg['sens_F_v']} N m s/rad x regeneration in "
        f"{cfg['sens_regeneration']}; V = {_speeds(cfg['sens_speeds'])} m/s, eta "
        f"{_speeds(cfg['sens_etas'])} at {cfg['fig7_speed']} m/s; map "
        f"{cfg['sens_map_shape'][0]} x {cfg['sens_map_shape'][1]} |",
    ]
    return "\n".join(rows)


def _physical_settings_rows(cfg: dict) -> list[str]:
    """The physical reading's drive, bus and added constraints (none without that reading)."""
    phys = cfg.get("physical")
    if not phys:
        return []
    m, bus = phys["motors"][0], phys["bus"]

    def lim(x, unit, scale=1.0):
        return "none" if x is None else f"{x * scale:g} {unit}"

    return [
        f"| physical reading: drive ({m['joint']}; every joint the same unless summary.json "
        f"says otherwise) | eta_g = {m['eta_g']}, J_m = {m['J_m']} kg m^2, tau_c = {m['tau_c']} "
        f"N m, F_v = {m['F_v']} N m s/rad; U_supply {lim(m['U_supply'], 'V')}, omega_max "
        f"{lim(m['omega_max'], 'rpm', 60 / (2 * 3.141592653589793))}, I_peak "
        f"{lim(m['I_peak'], 'A')}, I_cont {lim(m['I_cont'], 'A')}; bus eps = "
        f"{bus['regeneration_efficiency']} |",
        f"| physical reading: constraints | {', '.join(phys['constraints'])} |",
    ]


def _claim1(s: dict, names: list[str]) -> dict[str, str]:
    table = [
        "| reading | optimum S*, z_c*, J* | binding | GC at large-S edge, upper half | "
        "YML at large-S edge, lower half | FFL cells on boundary | along S | along z_c | "
        "along the reach |",
        "|---|---|---|---|---|---|---|---|---|",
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
            f"{_slice_text(num['slice_S'])} | {_slice_text(num['slice_z'])} | "
            f"{_reach_text(num.get('slice_reach'))} |"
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
        if "fig7_map" in r:
            v = r["verdicts"]["3_map"]
            num = v["numbers"]
            fig = _fig(s, n, "fig7_map_png")
            out.append(
                f"The same study at V = {r['fig7_map_speed']:g} m/s (the map speed, where this "
                f"reading's robot walks): {_verdict_cell(v)} ({_checks(v)}): J* "
                f"{_f(num['msr_low'])} at eta = {num['eta_low']}, {_f(num['msr_high'])} at eta = "
                f"{num['eta_high']}: saving {_pct(num['saving'])}; least J* at eta = "
                f"{_f(num['eta_best'], '.1f')}. Figure: [{fig}]({fig}).\n"
            )
            out.append(_optimum_table(r["fig7_map"], "eta", "eta", ".1f"))
            z = r["fig7_map_zero_relaxed"]
            if z is not None:
                out.append(f"eta = 0 with SC relaxed: J* {_opt_cell(z)}.\n")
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
                f"{num['n_beaten']} of {num['n_speeds']} speeds"
                + _no_gait_text(num)
                + "; margin 1 - J_prop / "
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
        "| reading | V [m/s] | J* | heat | mechanical | viscous | gear | rotor | Coulomb | "
        "largest contributions |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n in names:
        for e in s["readings"][n]["energy"]["fig6"]:
            sh = e["shares"]
            out.append(
                f"| {n} | {e['speed']:.1f} | {_f(e['msr'])} | {_f(sh['heat'])} | "
                f"{_f(sh['mechanical'])} | {_f(sh['viscous'])} | {_f(sh['gear'])} | "
                f"{_f(sh['rotor'])} | {_f(sh['coulomb'])} | {_contrib_text(e['largest'])} |"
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


def _reach_text(r: dict | None) -> str:
    if not r:
        return "-"
    a = r["all"]
    if a["argmin"] is None:
        return "no reachable S"
    where = "interior" if a["interior"] else "at an end"
    return (
        f"least J at S = {a['argmin']:.3f} m ({where} of [{a['lo']:.3f}, {a['hi']:.3f}], "
        f"constraints aside); feasible: {_slice_text(r['feasible'])}"
    )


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
        f"| {label} | S* [m] | z_c* [m] | T [s] | steps/s | J* | binding | J share heat | "
        "mechanical | viscous | gear, rotor, Coulomb |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for o in rows:
        if not o["feasible"]:
            why = f" (no gait: {o['stopped_by']})" if o.get("stopped_by") else ""
            out.append(f"| {o[key]:{fmt}} | infeasible{why} | | | | | | | | | |")
            continue
        out.append(
            f"| {o[key]:{fmt}} | {_f(o['step_length'], '.3f')} | {_f(o['com_height'], '.3f')} | "
            f"{_f(o['step_time'], '.3f')} | {_f(o['step_rate'], '.2f')} | {_f(o['msr'])} | "
            f"{o['binding'] or '(interior)'} | {_f(o['msr_heat'])} | "
            f"{_f(o['msr_mechanical'])} | {_f(o['msr_viscous'])} | {_f(_losses(o))} |"
        )
    return "\n".join(out) + "\n"


def _losses(o: dict):
    """The drive's gear, rotor and Coulomb parts of J* together (physical model)."""
    parts = [o.get(f"msr_{t}") for t in ("gear", "rotor", "coulomb")]
    return None if any(x is None for x in parts) else sum(parts)


def _no_gait_text(num: dict) -> str:
    n = num.get("n_no_gait")
    return f" (left out: {n} speeds where no method walks)" if n else ""


def _walking(rows: list[dict]) -> list[dict]:
    return [o for o in rows if o["feasible"]]


def _physical(s: dict) -> str:
    """What the physical reading changes against the default one, with its numbers."""
    rd = s["readings"]
    if "physical" not in rd or "default" not in rd:
        return ""
    p, d = rd["physical"], rd["default"]
    out = ["## What the physical model changes\n"]
    # 1. the optimum at the map speed
    po, do = p["fig5"]["optimum"], d["fig5"]["optimum"]
    rp = p["verdicts"]["1"]["numbers"].get("slice_reach") or {}
    rd_ = d["verdicts"]["1"]["numbers"].get("slice_reach") or {}
    if po["feasible"]:
        reach = ""
        if rp and rp["all"]["argmin"] is not None:
            a = rp["all"]
            reach = (
                f" Along the reach (at each S the highest z_c the legs reach, where the "
                f"optimum lies) J has its least value at S = {a['argmin']:.3f} m, "
                f"{'inside' if a['interior'] else 'at an end of'} [{a['lo']:.3f}, "
                f"{a['hi']:.3f}] m, constraints aside; at S = {rp['S_first']:.3f} m it is "
                f"{rp['msr_first']:.4f}"
            )
            if rd_ and rd_["all"]["argmin"] is not None:
                reach += (
                    f" (default reading: least at S = {rd_['all']['argmin']:.3f} m, "
                    f"{'inside' if rd_['all']['interior'] else 'the end'} of its range)"
                )
            reach += "."
        out.append(
            f"- **An interior optimum in S at V = {s['settings']['map_speed']:g} m/s.** "
            f"Default reading: S* = {_f(do['step_length'], '.3f')} m, z_c* = "
            f"{_f(do['com_height'], '.3f')} m, {_f(do['step_rate'], '.1f')} steps/s, held by "
            f"{do['binding'] or 'nothing'}. Physical: S* = {po['step_length']:.3f} m, z_c* = "
            f"{po['com_height']:.3f} m, {po['step_rate']:.2f} steps/s, J* = {po['msr']:.4f}, "
            f"held by {po['binding'] or 'nothing (interior)'}." + reach + " Short steps now "
            "cost: the drive's losses that grow with joint speed (gear, Coulomb, viscous) and "
            "the current and voltage of fast stepping."
        )
    else:
        out.append(f"- **The optimum at V = {s['settings']['map_speed']:g} m/s:** no gait.")
    # 2. top speed
    f6 = p["fig6"]
    walk = _walking(f6)
    if walk:
        top = max(walk, key=lambda o: o["speed"])
        above = [o for o in f6 if o["speed"] > top["speed"]]
        nxt = min(above, key=lambda o: o["speed"]) if above else None
        stop = (
            f"at {nxt['speed']:g} m/s no gait: every reachable point of the optimiser's grid "
            f"is ruled out by {nxt['stopped_by'] or 'the constraints together'}"
            if nxt is not None
            else "it walks at every speed of the study"
        )
        best = min(walk, key=lambda o: o["msr"])
        out.append(
            f"- **A top speed.** The default reading walks at all {len(d['fig6'])} speeds, J* "
            f"falling like 1/V to the fastest. Physical: feasible at {len(walk)} of {len(f6)} "
            f"speeds, up to **{top['speed']:g} m/s** (S* = {top['step_length']:.3f} m, z_c* = "
            f"{top['com_height']:.3f} m, {top['step_rate']:.2f} steps/s, held by "
            f"{top['binding'] or 'nothing'}; largest limit use there: {top['top_limit'] or '-'} "
            f"{_f(top['top_limit_use'], '.3f')}); {stop}. The least J* of the feasible "
            f"speeds is {best['msr']:.4f} at {best['speed']:g} m/s; S* goes from "
            f"{walk[0]['step_length']:.3f} m at {walk[0]['speed']:g} m/s to "
            f"{walk[-1]['step_length']:.3f} m at {walk[-1]['speed']:g} m/s and the step rate "
            f"from {walk[0]['step_rate']:.2f} to {walk[-1]['step_rate']:.2f} steps/s."
        )
    else:
        out.append("- **Top speed:** no feasible gait at any speed of the study.")
    # 3. the eta study
    v3 = p["verdicts"]["3"]
    line = f"- **The eta study.** At {s['settings']['fig7_speed']:g} m/s (the paper's speed): "
    if v3["verdict"] == "no gait":
        stops = sorted({o["stopped_by"] for o in p["fig7"] if o["stopped_by"]})
        line += f"no gait at any eta (ruled out by {', '.join(stops) or 'the constraints'})."
    else:
        line += f"{v3['verdict']}, saving {_pct(v3['numbers']['saving'])}."
    if "fig7_map" in p:
        vm = p["verdicts"]["3_map"]["numbers"]
        w7 = _walking(p["fig7_map"])
        line += (
            f" At {p['fig7_map_speed']:g} m/s: J* "
            + ", ".join(f"{o['msr']:.4f} (eta {o['eta']:g})" for o in w7)
            + f"; eta {vm['eta_high']:g} against {vm['eta_low']:g}: saving "
            f"{_pct(vm['saving'])}"
            + (" (eta 0 with SC relaxed)" if vm["eta0_sc_relaxed"] else "")
            + f"; least J* at eta {_f(vm['eta_best'], '.1f')}."
        )
    out.append(line)
    # 4. the baselines
    rows = [r for r in p["fig8"] if r["proposed"]["feasible"]
            or r["natural1/sc"]["feasible"] or r["natural2/sc"]["feasible"]]  # fmt: skip
    if rows:
        cells = []
        for r in rows:
            j = [r[k]["msr"] if r[k]["feasible"] else None
                 for k in ("proposed", "natural1/sc", "natural2/sc")]  # fmt: skip
            text = " / ".join("infeasible" if x is None else f"{x:.4f}" for x in j)
            cells.append(f"{r['speed']:g} m/s: {text}")
        v4 = p["verdicts"]["4"]
        out.append(
            "- **The natural-ZMP baselines** (J* proposed / method 1 / method 2, SC enforced, "
            "where some method walks): " + "; ".join(cells) + f". Claim 4: {v4['verdict']} "
            f"(proposed lower at {v4['numbers']['n_beaten']} of {v4['numbers']['n_speeds']})."
        )
    # 5. where the energy goes
    if po["feasible"]:
        parts = ", ".join(
            f"{t} {_pct(_frac(po, t))}"
            for t in ("heat", "mechanical", "gear", "coulomb", "viscous", "rotor")
        )
        lost = 1.0 - sum(_frac(po, t) or 0.0 for t in TERMS)
        out.append(
            f"- **Where the energy goes** at the V = {s['settings']['map_speed']:g} m/s "
            f"optimum (each part of the joints' electrical energy over m g S, as a share of "
            f"J* = {po['msr']:.4f}): {parts}; braking energy the bus does not return "
            f"{_pct(lost)}."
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
