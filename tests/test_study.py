"""Tests of the paper's studies (gaitplan.studies) and scripts/reproduce_paper.py."""

from __future__ import annotations

import csv
import importlib.util
import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from gaitplan.scoring.constraints import CONSTRAINT_NAMES
from gaitplan.scoring.problem import ModelOptions, Problem
from gaitplan.studies.jobs import SCRelaxedProblem, StudyPlan, plan_reading, plan_sensitivity
from gaitplan.studies.records import Fig5Study, OptimumRecord
from gaitplan.studies.report import extract_data, render_report
from gaitplan.studies.reproduction import REPORT_NAME
from gaitplan.studies.settings import READINGS, StudySettings
from gaitplan.studies.summary import round_floats
from gaitplan.studies.verdicts import (
    FAILS,
    HOLDS,
    PARTLY,
    claim1_verdict,
    claim2_verdict,
    claim3_verdict,
    claim4_verdict,
    fig5_numbers,
    single_interior_minimum,
)

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "reproduce_paper.py"
DOC = ROOT / "docs" / "reproduction.md"


def _load_script():
    spec = importlib.util.spec_from_file_location("reproduce_paper", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def script():
    return _load_script()


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory, script):
    """One reduced run of the whole script (2 worker processes)."""
    tmp = tmp_path_factory.mktemp("repro")
    out, doc = tmp / "out", tmp / "doc" / "reproduction.md"
    doc.parent.mkdir()
    argv = ["--quick", "--out", str(out), "--doc", str(doc), "--workers", "2", "--no-progress"]
    rc = script.main(argv)
    return rc, out, doc


# ------------------------------------------------------------------ the script


def test_quick_run_writes_every_promised_file(quick_run):
    """The reduced study ends with code 0 and writes, per reading, the four figures, a CSV of
    every plotted number and the optima; plus the sensitivity table, the summary and the report,
    and no staging folder is left behind."""
    rc, out, doc = quick_run
    assert rc == 0
    per_reading = [
        "fig5_feasibility.png",
        "fig5_map.csv",
        "fig5_slices.csv",
        "fig6_optimum_vs_speed.png",
        "fig6_optimum_vs_speed.csv",
        "fig7_eta.png",
        "fig7_eta.csv",
        "fig7_eta0_sc_relaxed.csv",
        "fig8_methods.png",
        "fig8_methods.csv",
        "optima.json",
    ]
    for reading in READINGS:
        for name in per_reading:
            f = out / reading / name
            assert f.is_file() and f.stat().st_size > 0, f
    for name in ("sensitivity.csv", "sensitivity.json", "summary.json", REPORT_NAME):
        assert (out / name).is_file(), name
    assert doc.is_file()
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".out.")]
    manifest = json.loads((out / "manifest.json").read_text())
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert on_disk == set(manifest["files"]) | {"manifest.json"}
    summary = json.loads((out / "summary.json").read_text())
    for reading, r in summary["readings"].items():
        for name in r["files"].values():
            assert (out / reading / name).is_file(), name


@pytest.mark.parametrize("where", ["in_out", "doc"])
def test_report_is_what_the_generator_makes_from_the_data(quick_run, where):
    """Both reports (the one in the output folder and the --doc copy in another folder) are
    render_report of the summary.json the run wrote, with the figures' path relative to where
    each report is; the embedded data is that summary, and every linked figure exists."""
    _, out, doc = quick_run
    report = out / REPORT_NAME if where == "in_out" else doc
    text = report.read_text()
    summary = json.loads((out / "summary.json").read_text())
    prefix = "." if where == "in_out" else "../out"
    assert render_report(summary, prefix) == text
    data = extract_data(text)
    assert data.pop("fig_prefix") == prefix and data == summary
    links = [line.split("](")[1].split(")")[0] for line in text.splitlines() if "](" in line]
    assert links
    for link in links:
        assert (report.parent / link).is_file(), link


def test_report_tables_agree_with_the_csv_files(quick_run):
    """The Fig. 6 optima in the summary (hence in the report) are those of the Fig. 6 CSV, to
    the summary's 6 significant digits."""
    _, out, _ = quick_run
    summary = json.loads((out / "summary.json").read_text())
    for reading, r in summary["readings"].items():
        with open(out / reading / "fig6_optimum_vs_speed.csv") as f:
            rows = list(csv.DictReader(f))
        assert len(rows) == len(r["fig6"])
        for row, s in zip(rows, r["fig6"], strict=True):
            for key in ("speed", "step_length", "com_height", "msr"):
                if s[key] is None:
                    assert row[key] == ""
                else:
                    assert float(row[key]) == pytest.approx(s[key], rel=1e-5)


def test_committed_report_is_generated_by_a_full_default_run(script):
    """docs/reproduction.md is exactly what the generator makes from the data embedded in it,
    and that data comes from a default-resolution run (the settings of StudySettings())."""
    text = DOC.read_text()
    data = extract_data(text)
    assert render_report(data, data["fig_prefix"]) == text
    assert data["fig_prefix"] == "reproduction"
    assert data["quick"] is False
    defaults = round_floats(asdict(StudySettings()))
    for key in ("fig6_speeds", "fig7_etas", "fig8_speeds", "map_shape", "grid_shape", "sens_F_v"):
        assert data["settings"][key] == defaults[key], key
    assert "--quick" not in data["command"]
    assert set(data["readings"]) == set(READINGS)


@pytest.mark.parametrize("kind", ["file_as_parent", "out_is_file"])
def test_unwritable_out_exits_2_with_one_line_and_no_files(tmp_path, capsys, script, kind):
    """An output folder that cannot be created gives exit code 2, one line on stderr, and
    leaves nothing behind (no output, no staging folder, no report)."""
    blocker = tmp_path / "blocker"
    blocker.write_text("x")
    out = blocker / "sub" if kind == "file_as_parent" else blocker
    doc = tmp_path / "doc.md"
    before = sorted(p.name for p in tmp_path.iterdir())
    rc = script.main(["--quick", "--out", str(out), "--doc", str(doc), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and str(blocker) in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert blocker.read_text() == "x"


def test_unwritable_doc_exits_2_before_any_work(tmp_path, capsys, script):
    """A report path in a folder that does not exist is rejected (exit 2, one line naming it)
    before the output folder is touched."""
    out = tmp_path / "out"
    doc = tmp_path / "missing" / "doc.md"
    rc = script.main(["--quick", "--out", str(out), "--doc", str(doc), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "doc.md" in err
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------- SC relaxed


def test_sc_relaxed_problem_only_drops_sc(paper_robot):
    """Relaxing SC keeps every other constraint and the true ZMP excursion, marks SC as held,
    and so can only enlarge the feasible set; a natural-ZMP step longer than 0.15 m breaks SC
    (its smoothed ZMP leaves the AZR at touch-down) but passes when SC is relaxed."""
    p = Problem(robot=paper_robot, options=ModelOptions(method="natural1", model="paper"))
    relaxed = SCRelaxedProblem.of(p)
    S = np.array([0.1, 0.25, 0.3, 0.6])
    z = np.array([0.8, 0.75, 0.7, 0.6])
    a, b = p.score(1.0, S, z), relaxed.score(1.0, S, z)
    assert b.ok["zmp"].all() and (b.margin["zmp"] > 0).all()
    np.testing.assert_array_equal(a.worst["zmp"], b.worst["zmp"])
    for n in CONSTRAINT_NAMES:
        if n != "zmp":
            np.testing.assert_array_equal(a.ok[n], b.ok[n])
    assert (b.feasible | ~a.feasible).all()
    assert not a.ok["zmp"][1] and a.worst["zmp"][1] > 0
    assert b.feasible[1] == (a.ok["geometry"][1] and a.ok["friction"][1] and a.ok["yaw"][1])


def test_sc_relaxed_keeps_the_physical_models_limits(paper_robot):
    """Under the physical model relaxing SC keeps the motors' limits: a candidate that only a
    limit rules out (a supply voltage made small) stays infeasible with SC relaxed."""
    from dataclasses import replace

    p = Problem(robot=paper_robot, options=ModelOptions(method="natural1", model="physical"))
    S, z = np.array([0.12, 0.3]), np.array([0.83, 0.7])
    weak = p.replace(motors=replace(p.motors, U_supply=1.0))
    a, b = weak.score(0.4, S, z), SCRelaxedProblem.of(weak).score(0.4, S, z)
    assert not a.ok["voltage"].any()
    assert not b.feasible.any() and b.ok["zmp"].all()
    np.testing.assert_array_equal(a.ok["voltage"], b.ok["voltage"])


# ------------------------------------------------------------------- verdicts


def _rec(S: float, z: float, msr: float, binding=()) -> OptimumRecord:
    nan = np.full(12, np.nan)
    return OptimumRecord("proposed", "sc", 0.4, 0.6, True, S, z, msr, 1.0, tuple(binding),
                            -0.01, (), nan, nan, nan, nan)  # fmt: skip


def _paper_like_map(friction_cut: bool = False) -> Fig5Study:
    """A map shaped as the paper describes: reach (GC) limits S at large z_c, YML at small z_c,
    J a bowl with its minimum at (0.3, 0.5) inside the region."""
    S = np.linspace(0.05, 1.0, 40)
    Z = np.linspace(0.35, 0.85, 30)
    zz, ss = np.meshgrid(Z, S, indexing="ij")
    gc = ss <= 0.9 - 0.9 * (zz - 0.35)  # reach shrinks with height
    yaw = ss <= 0.4 + 1.5 * (zz - 0.35)  # YML allows longer steps higher up
    fr = ss <= 2.0 if not friction_cut else ss <= 0.3
    ok = {"geometry": gc, "zmp": np.ones_like(gc), "friction": fr, "yaw": yaw}
    feas = gc & yaw & fr
    msr = (ss - 0.3) ** 2 + (zz - 0.5) ** 2 + 0.1
    xs = np.linspace(0.05, 1.0, 61)
    xz = np.linspace(0.35, 0.85, 61)
    mS = np.where(xs <= 0.63, (xs - 0.3) ** 2 + 0.1, np.nan)
    mz = np.where(xz <= 0.80, (xz - 0.5) ** 2 + 0.1, np.nan)
    return Fig5Study(0.4, S, Z, msr, feas, ok, _rec(0.3, 0.5, 0.1), xs, mS, xz, mz)


def test_claim1_verdict_on_a_paper_like_map():
    """A region cut by GC at large S and z_c and by YML at large S and small z_c, FFL slack,
    and J with one interior minimum along both slices, satisfies claim 1; the same map with
    FFL cutting the region or with J falling to the edge of its slice satisfies it only partly."""
    good = claim1_verdict(fig5_numbers(_paper_like_map()))
    assert good.verdict == HOLDS, good.checks
    ffl = claim1_verdict(fig5_numbers(_paper_like_map(friction_cut=True)))
    assert ffl.verdict == PARTLY and not ffl.checks["FFL never binds"]
    f = _paper_like_map()
    edge = Fig5Study(**{**f.__dict__, "slice_S_msr": np.where(np.isfinite(f.slice_S_msr),
                                                                  -f.slice_S, np.nan)})  # fmt: skip
    v = claim1_verdict(fig5_numbers(edge))
    assert v.verdict == PARTLY and not v.checks["single interior minimum along S"]


def test_single_interior_minimum():
    """A parabola has one interior minimum; a monotone curve has its minimum at the end; a
    curve with two dips has two minima; only the feasible stretch around the optimum counts."""
    x = np.linspace(0, 1, 21)
    assert single_interior_minimum(x, (x - 0.4) ** 2, 0.4)["interior"]
    mono = single_interior_minimum(x, x, 0.0)
    assert mono["single"] and not mono["interior"] and mono["argmin"] == 0.0
    two = single_interior_minimum(x, np.cos(4 * np.pi * x), 0.5)
    assert not two["single"]
    y = (x - 0.4) ** 2
    y[12] = np.nan  # an infeasible gap: the part beyond it is another stretch
    d = single_interior_minimum(x, y, 0.4)
    assert d["hi"] == pytest.approx(x[11]) and d["interior"]


def test_claim2_verdict():
    """J* lowest at 1.7 m/s with S* rising and z_c* falling holds; J* falling to the fastest
    speed with a constant optimum does not hold; only the trend of S* wrong is 'partly'."""
    V = np.round(np.arange(0.1, 2.01, 0.1), 10)
    J = (V - 1.7) ** 2 + 0.2
    S, z = 0.2 + 0.2 * V, 0.8 - 0.1 * V
    assert claim2_verdict(V, J, S, z).verdict == HOLDS
    flat = claim2_verdict(V, 1 / V, np.full(V.size, 0.05), np.full(V.size, 0.84))
    assert flat.verdict == FAILS and flat.numbers["best_speed"] == pytest.approx(2.0)
    part = claim2_verdict(V, J, S[::-1], z)
    assert part.verdict == PARTLY and not part.checks["S* grows with V"]


def test_claim3_verdict():
    """A J* falling steadily with eta, 20 % lower at 0.8 than at 0, holds; rising J* does not;
    falling by 40 % is only 'partly' (not about 18 %); an infeasible eta = 0 takes the SC-relaxed
    value as the reference of the saving."""
    eta = np.round(np.arange(0, 0.81, 0.1), 10)
    v = claim3_verdict(eta, 1 - 0.25 * eta)
    assert v.verdict == HOLDS and v.numbers["saving"] == pytest.approx(0.2)
    assert claim3_verdict(eta, 1 + eta).verdict == FAILS
    assert claim3_verdict(eta, 1 - 0.5 * eta).verdict == PARTLY
    J = 1 - 0.25 * eta
    J[0] = np.nan
    w = claim3_verdict(eta, J, 1.0)
    assert w.numbers["eta0_sc_relaxed"] and w.numbers["saving"] == pytest.approx(0.2)


def test_claim4_verdict():
    """Proposed below both baselines everywhere with a margin shrinking with speed holds; above
    them everywhere does not hold; below with a margin growing with speed is 'partly'; an
    infeasible baseline counts as beaten."""
    V = np.round(np.arange(0.4, 1.71, 0.1), 10)
    base = 1 / V
    prop = base * (0.7 + 0.1 * V)  # margin 0.3 - 0.1 V: larger at low speed
    assert claim4_verdict(V, prop, base, 1.1 * base).verdict == HOLDS
    assert claim4_verdict(V, 1.2 * base, base, base).verdict == FAILS
    grow = base * (0.95 - 0.1 * V)
    g = claim4_verdict(V, grow, base, base)
    assert g.verdict == PARTLY and not g.checks["margin larger at low speed"]
    b2 = base.copy()
    b2[0] = np.nan
    n = claim4_verdict(V, prop, b2, b2)
    assert n.checks["beats both baselines at every V"] and math.isnan(n.numbers["margin"][0])


# ------------------------------------------------------------------- the plan


def test_plan_runs_equal_work_once_and_builds_each_problem_from_its_key(paper_robot):
    """Planning both readings and the sensitivity table keeps each distinct job once; the
    sensitivity row of the base F_v and regeneration shares every job of the default reading
    (its map included), so it adds none; each problem is the base with its key's changes."""
    cfg = StudySettings.quick()
    base = Problem(robot=paper_robot, options=ModelOptions(model="paper"))  # the paper's readings
    alone = StudyPlan(base, cfg)
    plan_reading(alone, "default")
    n_default = len(alone.jobs)
    plan = StudyPlan(base, cfg)
    readings = {name: plan_reading(plan, name) for name in READINGS}
    n_readings = len(plan.jobs)
    rows = plan_sensitivity(plan)
    same = next(r for r in rows if r.F_v == 0.0 and r.regeneration)
    assert same.fig5 == readings["default"].fig5
    jobs_of_row = {same.fig5} | {p.job for p in (*same.optima, *same.eta_optima)}
    assert jobs_of_row <= set(alone.jobs)
    # the physical reading adds its eta study at the map speed (the map's own eta is the map's)
    extra = len([e for e in cfg.fig7_etas if e != base.foot.eta])
    assert n_readings == 3 * n_default + extra
    assert len(plan.jobs) == len(set(plan.jobs))
    for key, problem in plan.problems.items():
        assert problem.options.method == key.method and problem.foot.eta == key.eta
        assert problem.options.regeneration == key.regeneration
        assert problem.options.force_convention == key.force_convention
        assert problem.options.model == key.model
        if key.model == "paper":
            assert problem.motors.F_v == (key.F_v if key.F_v is not None else base.motors.F_v)
        else:  # the paper robot's physical profile, with its limits as constraints
            assert problem.motors.I_peak is not None and "current" in problem.constraint_names
