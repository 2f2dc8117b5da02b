"""The main job's own contracts: file names of speeds, the progress bar's count."""

from __future__ import annotations

import re

import pytest

from gaitplan.cli import main
from gaitplan.search.main_job import format_table, speed_label
from gaitplan.search.results import Optimum


def test_speed_labels_are_unique_and_keep_two_decimals():
    """Two decimals where they suffice (V0.40, V1.25), more where they do not; distinct speeds
    of the default range and of close pairs get distinct labels that read back as the speed."""
    assert speed_label(0.4) == "0.40" and speed_label(1.25) == "1.25" and speed_label(2.0) == "2.00"
    assert speed_label(0.401) == "0.401" and speed_label(0.404) == "0.404"
    speeds = [round(0.1 * i, 10) for i in range(1, 21)] + [0.401, 0.404, 0.4005, 1.23456]
    labels = [speed_label(v) for v in speeds]
    assert len(set(labels)) == len(labels)
    for lab, v in zip(labels, speeds, strict=True):
        assert float(lab) == pytest.approx(v, abs=1e-12)


def test_the_terminal_table_stays_aligned_with_values_wider_than_its_columns():
    """Every column ends where its header does, whatever the values' widths (a speed of
    12345.6789 m/s, an MSR of a million)."""
    optima = [
        Optimum(12345.6789, False, float("nan"), float("nan"), float("nan"), (), None),
        Optimum(0.4, True, 0.118, 0.84, 1.4402, ("geometry",), None),
        Optimum(0.5, True, 0.2, 0.8, 1234567.0, (), None),
    ]
    head, rule, *rows = format_table(optima).splitlines()
    assert len(rule) == len(head) and set(rule) == {"-"}
    ends = [m.end() for m in re.finditer(r"\S+(?: \S+)*(?= |$)", head)][:6]  # header cells
    assert len(ends) == 6
    for row in rows:
        assert len(row) >= ends[-1]
        for end in ends:
            assert row[end - 1] != " " and (end == len(row) or row[end] == " "), (row, end)
    assert rows[0].endswith("infeasible") and rows[2].endswith("(interior)")


def test_progress_bar_counts_speeds(capsys, tmp_path):
    """With three speeds the bar (one line per update off a terminal) counts 1/3, 2/3, 3/3, each
    once, and never more than the number of speeds (the Fig. 5 map is not a speed)."""
    code = main(["run", "--speeds", "0.4,0.8,1.2", "--out", str(tmp_path / "r"),
                 "--workers", "1", "--no-plots"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 0, err
    counts = re.findall(r"\] (\d+)/(\d+) ", err)
    assert sorted(counts) == [("1", "3"), ("2", "3"), ("3", "3")]


def test_repeated_speeds_are_refused(capsys, tmp_path):
    """Two speeds with the same file label are refused with one line naming them."""
    code = main(["run", "--speeds", "0.4,0.4", "--out", str(tmp_path / "r"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "0.40" in err
    assert not (tmp_path / "r").exists()


def test_settings_json_reruns_the_run(capsys, tmp_path):
    """settings.json holds what it takes to rerun: the problem it rebuilds (F_v included,
    which the run was given on the command line) gives the table's optimum again, the same
    S*, z_c* and MSR to 1e-12, in the same search box."""
    import json

    from gaitplan.scoring.provenance import problem_from_settings
    from gaitplan.search.optimizer import Bounds, optimize

    out = tmp_path / "r"
    code = main(["run", "--speeds", "0.7", "--out", str(out), "--workers", "1", "--no-plots",
                 "--viscous-friction", "1e-4", "--quiet"])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    record = json.loads((out / "settings.json").read_text())
    assert {m["F_v"] for m in record["problem"]["motors"]} == {1e-4}
    (row,) = json.loads((out / "optimal_gaits.json").read_text())
    b = record["bounds"]
    bounds = Bounds(tuple(b["step_length"]), tuple(b["com_height"]))
    again = optimize(
        problem_from_settings(record["problem"]), 0.7, bounds=bounds, keep_result=False
    )
    assert again.msr == pytest.approx(row["msr"], rel=1e-12)
    assert (again.step_length, again.com_height) == pytest.approx(
        (row["step_length"], row["com_height"]), abs=1e-12
    )


@pytest.mark.parametrize(("model", "speeds"), [("paper", (0.4, 1.2)), ("physical", (0.4,))])
def test_main_job_optimum_beats_a_brute_force_grid(capsys, tmp_path, model, speeds):
    """The main job's optimum at each speed is feasible and no feasible point of an
    independent brute-force grid over the whole search box (1 cm in S, 5 mm in z_c; 1.25 cm
    by 1 cm under the physical model) has a lower MSR; the paper model's MSR at 0.4 m/s is the
    paper's 0.805."""
    import json

    import numpy as np

    from gaitplan.scoring.problem import ModelOptions, Problem
    from gaitplan.search.optimizer import default_bounds

    out = tmp_path / "r"
    code = main(["run", "--speeds", ",".join(map(str, speeds)), "--out", str(out),
                 "--workers", "1", "--no-plots", "--quiet", "--model", model])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    rows = json.loads((out / "optimal_gaits.json").read_text())
    problem = Problem(options=ModelOptions(model=model))
    (s_lo, s_hi), (z_lo, z_hi) = (b := default_bounds(problem)).step_length, b.com_height
    step = (0.01, 0.005) if model == "paper" else (0.0125, 0.01)
    S, Z = np.meshgrid(np.arange(s_lo, s_hi + 1e-12, step[0]), np.arange(z_lo, z_hi, step[1]))
    for row in rows:
        V = row["speed"]
        at = problem.score(V, [row["step_length"]], [row["com_height"]])
        assert at.feasible[0] and at.msr[0] == pytest.approx(row["msr"], rel=1e-12)
        grid = problem.score(V, S.ravel(), Z.ravel())
        assert grid.feasible.any()
        assert row["msr"] <= grid.msr[grid.feasible].min() * (1 + 1e-9)
        if model == "paper" and V == 0.4:
            assert round(row["msr"], 3) == 0.805


@pytest.mark.parametrize("speeds", ["0.4,0.8", "0.8"])
def test_plots_drawn_by_the_plot_process_are_whole_pngs(capsys, tmp_path, speeds):
    """With worker processes the plots come from a plot process of their own (Fig. 5 while the
    sweep runs, or after it when the map's speed is not swept): both figures are whole PNG
    files listed in the manifest with their digests, and no child process outlives the run."""
    import hashlib
    import json
    import multiprocessing

    out = tmp_path / "r"
    code = main(["run", "--speeds", speeds, "--out", str(out), "--workers", "2", "--quiet",
                 "--model", "paper"])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    files = json.loads((out / "manifest.json").read_text())["files"]
    for name in ("fig5_feasibility_V0.40.png", "fig6_optimum_vs_speed.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[-8:-4] == b"IEND"
        assert files[name] == hashlib.sha256(data).hexdigest()
    assert multiprocessing.active_children() == []


def _figure_of(optima, path):
    from gaitplan.viz.plots import plot_sweep

    plot_sweep(optima, path)
    return path.read_bytes()


def test_fig6_is_the_figure_of_the_tables_optima(capsys, tmp_path):
    """Fig. 6 of a physical run whose fast speeds have no gait (Fig. 6 may then be drawn before
    the last of them are back) is, byte for byte, the figure drawn from the table's optima."""
    import json

    from gaitplan.search.optimizer import Optimum

    out = tmp_path / "r"
    code = main(["run", "--speeds", "0.6,0.7,0.8,0.9,1.0", "--out", str(out), "--workers", "2",
                 "--quiet"])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    rows = json.loads((out / "optimal_gaits.json").read_text())
    assert [r["feasible"] for r in rows] == [True, True, False, False, False]
    nan = float("nan")
    optima = [Optimum(speed=r["speed"], feasible=r["feasible"], msr=nan if r["msr"] is None
                      else r["msr"], step_length=nan if r["step_length"] is None
                      else r["step_length"], com_height=nan if r["com_height"] is None
                      else r["com_height"], binding=(), grid=None) for r in rows]  # fmt: skip
    drawn = (out / "fig6_optimum_vs_speed.png").read_bytes()
    assert drawn == _figure_of(optima, tmp_path / "again.png")


@pytest.mark.parametrize("guess_holds", [True, False])
def test_fig6_drawn_ahead_is_kept_only_where_its_guess_holds(tmp_path, guess_holds):
    """Fig. 6 drawn while faster speeds still run takes them as infeasible: kept where they
    are, drawn again (the file then the whole sweep's figure) where one walks."""
    import math
    from types import SimpleNamespace

    from gaitplan.search.main_job import FIG6, _infeasible, _Plotter
    from gaitplan.search.optimizer import Optimum
    from gaitplan.search.runner import stop_executor

    speeds = [0.5, 0.6, 0.7]
    folder = SimpleNamespace(staging=tmp_path)
    plotter = _Plotter()
    try:
        walks = Optimum(speed=0.6, feasible=True, step_length=0.1, com_height=0.8, msr=1.0,
                        binding=(), grid=None)  # fmt: skip
        plotter.draw_fig6(folder, [walks, walks, walks]).result()  # matplotlib warm
        plotter.draw_fig6_ahead(folder, speeds, {0: _infeasible(0.5)})
        assert plotter.fig6_ahead is not None and plotter.fig6_ahead[1] == [1, 2]
        final = [_infeasible(0.5), _infeasible(0.6) if guess_holds else walks, _infeasible(0.7)]
        future = plotter.draw_fig6(folder, final)
        assert (future is plotter.fig6_ahead[0]) is guess_holds
        future.result()
        expected = _figure_of(final, tmp_path / "expected.png")
        assert (tmp_path / FIG6).read_bytes() == expected
        assert math.isnan(final[0].msr)
    finally:
        stop_executor(plotter.pool)
