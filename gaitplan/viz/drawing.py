"""The main job's plot process: one worker process that only draws figures.

:func:`start` forks it at once and has it import matplotlib (Agg, without the help texts
of its artists: :func:`gaitplan.viz.plots.import_for_drawing`). This module imports only
the standard library (and gaitplan's :mod:`~gaitplan.workers`), so a program can start the
process before it loads numpy and the scoring pipeline: ``scripts/run_opt.py`` does, and
the process imports matplotlib on the core the program leaves idle while it imports, not
during the sweep. What it is sent to draw unpickles without the scoring pipeline either
(:mod:`gaitplan.search.results`, and the maps sent without their constraints).
"""

from __future__ import annotations

from pathlib import Path

from gaitplan.workers import WorkerPool


def start() -> WorkerPool:
    """A one-process pool, forked now, importing matplotlib for drawing; it ends with this
    process. Shut it down (``terminate()`` where its work is not needed) when done."""
    pool = WorkerPool(1)
    pool.submit(_prepare)  # forks the process now
    return pool


def _prepare() -> None:
    from gaitplan.viz.plots import import_for_drawing

    import_for_drawing()


#: In the plot process: Fig. 6's frame made ahead (:func:`make_fig6_frame`), at most one.
_FIG6_FRAMES: list = []

#: Ticks made ahead on each axis of that frame (more than a panel of Fig. 6 shows).
_FRAME_TICKS = 12


def make_fig6_frame() -> None:
    """Make Fig. 6 without its data (:func:`gaitplan.viz.plots.sweep_frame`, its ticks made)
    for the next :func:`draw` of Fig. 6: the plot process does it while it waits for the
    sweep, so that the figure, when the last speed is back, costs only its drawing."""
    from gaitplan.viz.plots import sweep_frame

    if not _FIG6_FRAMES:
        _FIG6_FRAMES.append(sweep_frame(ticks=_FRAME_TICKS))


def draw(kind: str, path: Path, data, optimum=None, styles=None) -> None:
    """Fig. 5 (``kind`` "fig5") of the map ``data``, with ``optimum`` and the cuts' ``styles``
    (:func:`gaitplan.viz.plots.plot_feasibility`), or Fig. 6 of the optima ``data``
    (:func:`gaitplan.viz.plots.plot_sweep`, in the frame made ahead if there is one), to the
    PNG ``path``. What the plot process runs: defined here, so that unpickling it imports
    no more than this module."""
    from gaitplan.viz.plots import plot_feasibility, plot_sweep

    if kind == "fig5":
        plot_feasibility(data, path, optimum, styles=styles)
    else:
        plot_sweep(data, path, frame=_FIG6_FRAMES.pop() if _FIG6_FRAMES else None)
