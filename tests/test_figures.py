"""Figs. 5 and 6 say what the data say (issue 12, item 7): a constant looks constant, a
minimum at the end of the range is not called the lowest point, contours have a colourbar,
the legend lists only the cuts that occur and the optimum, which is drawn unclipped."""

from __future__ import annotations

import numpy as np
import pytest

from gaitplan.scoring.constraints import CONSTRAINT_NAMES
from gaitplan.search.optimizer import FeasibilityMap, Optimum
from gaitplan.viz.plots import feasibility_figure, sweep_figure

pytest.importorskip("matplotlib")


def _optimum(v: float, msr: float, s: float = 0.05, z: float = 0.843) -> Optimum:
    """An optimum as the optimiser reports it (its map is not drawn by Fig. 6)."""
    return Optimum(speed=v, feasible=True, step_length=s, com_height=z, msr=msr,
                   binding=("geometry",), grid=None)  # fmt: skip


@pytest.fixture
def falling():
    """MSR falling like 1/V over 0.1..2.0 m/s with constant S* and z_c* (the main job's)."""
    return [_optimum(v, 0.32 / v) for v in np.round(np.arange(0.1, 2.01, 0.1), 2)]


def _close(fig):
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_a_constant_optimum_is_drawn_on_an_axis_from_zero_and_said_to_be_constant(falling):
    fig = sweep_figure(falling)
    try:
        _, ax_s, ax_z = fig.axes
        for ax, value in ((ax_s, 0.05), (ax_z, 0.843)):
            lo, hi = ax.get_ylim()
            assert lo <= 0 and hi >= value and (hi - lo) > 0.5 * value  # not a 0.0496-0.0504 axis
            assert any("constant" in t.get_text() for t in ax.texts)
    finally:
        _close(fig)


def test_the_constant_label_stands_clear_of_the_curve(falling):
    """The label of a constant curve covers none of its points (markers included)."""
    fig = sweep_figure(falling)
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        for ax in fig.axes[1:]:
            (label,) = [t for t in ax.texts if "constant" in t.get_text()]
            box = label.get_window_extent(renderer)
            (line,) = ax.get_lines()
            points = ax.transData.transform(np.column_stack(line.get_data()))
            radius = line.get_markersize() / 72 * fig.dpi  # the marker's diameter, in pixels
            near = (points[:, 0] > box.x0 - radius) & (points[:, 0] < box.x1 + radius)
            assert near.any()  # the label stands over the curve's span
            gaps = np.maximum(box.y0 - points[near, 1], points[near, 1] - box.y1)
            assert (gaps > radius).all(), gaps
    finally:
        _close(fig)


def test_a_minimum_at_the_end_of_the_range_is_called_so(falling):
    fig = sweep_figure(falling)
    try:
        labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
        assert len(labels) == 1
        assert "fastest speed of the range" in labels[0] and "no minimum inside" in labels[0]
    finally:
        _close(fig)


def test_an_interior_minimum_is_marked_at_its_speed():
    optima = [_optimum(v, (v - 1.7) ** 2 + 0.1) for v in np.round(np.arange(0.1, 2.01, 0.1), 2)]
    fig = sweep_figure(optima)
    try:
        (label,) = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
        assert label == "lowest at V = 1.70 m/s"
        assert not any("constant" in t.get_text() for t in fig.axes[0].texts)
    finally:
        _close(fig)


@pytest.mark.parametrize("ticks", [0, 3, 12])
def test_fig6_in_a_frame_made_ahead_is_the_same_figure(tmp_path, falling, ticks):
    """Fig. 6 drawn in a frame made before the data (the main job's plot process makes it
    while it waits for the sweep, its ticks made too: fewer, as many or more than a panel
    shows) is the same to the pixel as Fig. 6 drawn at once; the frame is then used up."""
    from matplotlib.image import imread

    from gaitplan.viz import drawing
    from gaitplan.viz.plots import plot_sweep

    optima = [*falling[:7], _optimum(0.8, 0.5, s=0.3, z=0.7), *falling[8:]]  # not constant
    plot_sweep(optima, tmp_path / "at_once.png")
    drawing.make_fig6_frame()
    drawing.make_fig6_frame()  # one frame at most
    assert len(drawing._FIG6_FRAMES) == 1
    if ticks != drawing._FRAME_TICKS:
        from gaitplan.viz.plots import sweep_frame

        drawing._FIG6_FRAMES[0] = sweep_frame(ticks=ticks)
    drawing.draw("fig6", tmp_path / "ahead.png", optima)
    assert drawing._FIG6_FRAMES == []
    at_once, ahead = imread(tmp_path / "at_once.png"), imread(tmp_path / "ahead.png")
    assert at_once.shape == ahead.shape and (at_once == ahead).all()


def _map() -> FeasibilityMap:
    """A 20 x 15 map: feasible below a diagonal, cut by geometry above it; zmp, friction and
    yaw never cut. MSR = S + z_c (any smooth function will do)."""
    S = np.linspace(0.05, 0.6, 20)
    Z = np.linspace(0.4, 0.85, 15)
    SS, ZZ = np.meshgrid(S, Z)
    geometry = SS + ZZ < 1.0
    ok = {n: np.ones_like(SS, dtype=bool) for n in CONSTRAINT_NAMES}
    ok["geometry"] = geometry
    return FeasibilityMap(speed=0.4, step_length=S, com_height=Z, msr=SS + ZZ,
                          feasible=geometry, ok=ok)  # fmt: skip


def test_fig5_has_a_labelled_colourbar_only_occurring_cuts_and_the_optimum_in_the_legend():
    grid = _map()
    opt = _optimum(0.4, 0.45, s=0.05, z=0.4)  # a corner of the map: the star must not clip
    fig = feasibility_figure(grid, opt)
    try:
        ax = fig.axes[0]
        colourbars = [a for a in fig.axes[1:] if "MSR" in a.get_ylabel()]
        assert len(colourbars) == 1
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels[0] == "cut by geometry (GC)" and len(labels) == 2
        assert labels[1].startswith("optimum")
        stars = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
        assert stars and not stars[0].get_clip_on()
        assert "feasible region" not in ax.get_title().lower()  # said once, in the suptitle
    finally:
        _close(fig)


def test_fig5_styles_given_are_the_legend_and_must_cover_every_constraint():
    """Styles given to Fig. 5 (as the main job's plot process gets them) label its cuts; a
    list that does not give one style per constraint of the map is refused, naming both."""
    grid = _map()
    styles = [(f"cut {k}", "#123456") for k in range(len(grid.ok))]
    fig = feasibility_figure(grid, styles=styles)
    try:
        labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
        assert labels == [f"cut {list(grid.ok).index('geometry')}"]
    finally:
        _close(fig)
    with pytest.raises(ValueError, match=f"2 styles for the map's {len(grid.ok)} constraints"):
        feasibility_figure(grid, styles=styles[:2])


def test_the_viewer_legend_names_every_colour_the_scene_uses(tmp_path):
    """The standalone HTML shows a legend: for each scene object drawn in a colour, the legend
    has that colour with what it is; the terminal legend says the same."""
    import meshcat
    import umsgpack

    from gaitplan.model.params import FootParams, GaitParams
    from gaitplan.viz.html_export import RecordingWindow
    from gaitplan.viz.viewer import (
        LEGEND,
        RobotVisual,
        draw_walk,
        export_html,
        gait_walk,
        legend_text,
    )

    walk = gait_walk(GaitParams(0.4, 0.3, 0.65), FootParams(), "proposed", n_steps=2)
    visual = RobotVisual.load()
    window = RecordingWindow()
    draw_walk(meshcat.Visualizer(window=window), walk, visual, 1.0)
    colours = {}
    for command in window.commands:
        d = umsgpack.unpackb(command)
        if d.get("type") == "set_object":
            name = d["path"].removeprefix("/meshcat/gaitplan/")
            for m in d["object"].get("materials", []):
                colours[name] = m.get("color")
    legend = dict((c, what) for what, c in LEGEND)
    for node, word in (("com_path", "COM"), ("zmp_path", "ZMP"), ("com_marker", "COM"),
                       ("zmp_marker", "ZMP"), ("footprints/0/sole", "footprint"),
                       ("footprints/0/azr", "allowable ZMP region")):  # fmt: skip
        assert word in legend[colours[node]], node
    path, _ = export_html(tmp_path / "w.html", walk, visual)
    html = path.read_text(encoding="utf-8")
    assert 'id="gaitplan-legend"' in html
    for what, colour in LEGEND:
        assert f"background:#{colour:06x}" in html and what in html
    assert all(word in legend_text() for word in ("red", "blue", "grey", "green", "AZR"))


def test_every_cut_of_a_map_has_a_colour_of_its_own():
    """A map rebuilt from data (no constraint objects) with the physical model's limits
    among its cuts: the legend gives each cut a distinct colour (voltage once shared the
    geometry's grey, current the ZMP's orange)."""
    from types import SimpleNamespace

    from gaitplan.scoring.constraints import CONSTRAINT_NAMES, LIMIT_CONSTRAINTS
    from gaitplan.viz.plots import cut_styles

    names = [*CONSTRAINT_NAMES, *LIMIT_CONSTRAINTS, "a_constraint_of_the_user"]
    grid = SimpleNamespace(ok=dict.fromkeys(names), constraints=())
    colours = [colour for _, colour in cut_styles(grid)]
    assert len(set(colours)) == len(names)


_DRAW = """
import sys
import numpy as np
from gaitplan.search.optimizer import Optimum
from gaitplan.viz import plots
if sys.argv[1] == "lean":
    plots.import_for_drawing()
import matplotlib.artist
from matplotlib.lines import Line2D
optima = [Optimum(speed=v, feasible=True, step_length=0.05 + 0.1 * v, com_height=0.84,
                  msr=0.3 / v, binding=("geometry",), grid=None) for v in (0.1, 0.4, 0.7, 1.0)]
plots.plot_sweep(optima, sys.argv[2])
print(hasattr(matplotlib.artist, "kwdoc"), "markersize" in (Line2D.set.__doc__ or ""))
"""


def test_the_plot_process_draws_the_same_figure_without_the_artists_help_texts(tmp_path):
    """The main job's plot process imports matplotlib without building its artists' ``set``
    help texts (0.3 s of its import): its Fig. 6 is the same to the pixel as one drawn by a
    process that imports matplotlib plainly, and the help texts are indeed not built."""
    import subprocess
    import sys

    from matplotlib.image import imread

    seen = {}
    for how in ("plain", "lean"):
        out = subprocess.run(
            [sys.executable, "-c", _DRAW, how, str(tmp_path / f"{how}.png")],
            capture_output=True, text=True, check=True, timeout=120,
        ).stdout.split()  # fmt: skip
        seen[how] = (out[0] == "True", out[1] == "True")
    if not seen["plain"][0]:
        pytest.skip("this matplotlib has no artist.kwdoc: the lean import changes nothing")
    assert seen["plain"][1] and not seen["lean"][1]  # Line2D.set's property list
    assert np.array_equal(imread(tmp_path / "lean.png"), imread(tmp_path / "plain.png"))
