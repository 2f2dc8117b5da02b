"""The main job: optimal (S, z_c) at each speed, its table, trajectories and plots.

``scripts/run_opt.py`` and ``gaitplan run`` call :func:`run_speed_sweep`. The
optima and the Fig. 5 map are jobs of the sweep runner
(:mod:`gaitplan.search.runner`); the outputs are written into a
:class:`~gaitplan.result_folder.ResultFolder`, so that the output folder
always holds one whole run (docs/model.md, "Sweeps and result folders").
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from gaitplan.exceptions import ParameterError, ResultFileError
from gaitplan.progress import ProgressBar
from gaitplan.result_folder import ResultFolder, checkpoint
from gaitplan.scoring.limits import LIMIT_NAMES
from gaitplan.scoring.problem import Problem
from gaitplan.search.optimizer import Bounds, FeasibilityMap, Optimum, default_bounds
from gaitplan.search.runner import (
    FeasibilityMapJob,
    OptimizeJob,
    run_jobs,
    stop_executor,
    warm_up,
)
from gaitplan.viz import drawing
from gaitplan.viz.plots import cut_styles
from gaitplan.workers import WorkerPool

#: Columns of the main job's table (CSV and JSON keys).
TABLE_COLUMNS = (
    "speed",
    "step_length",
    "com_height",
    "step_time",
    "msr",
    "feasible",
    "binding",
    "step_rate",
    "binding_limit",
)

#: Speed of the paper's Fig. 5 map [m/s].
MAP_SPEED = 0.4
#: File names of the plots.
FIG5 = f"fig5_feasibility_V{MAP_SPEED:.2f}.png"
FIG6 = "fig6_optimum_vs_speed.png"


def default_speeds() -> list[float]:
    """0.1 .. 2.0 m/s by 0.1 (the paper's range)."""
    return [round(0.1 * i, 10) for i in range(1, 21)]


@dataclass(frozen=True)
class SweepOutput:
    """What :func:`run_speed_sweep` produced."""

    optima: list[Optimum]
    out_dir: Path
    files: list[Path]


def speed_label(speed: float) -> str:
    """The speed as it appears in file names: 2 decimals, more only where needed [m/s].

    0.4 -> "0.40", 0.401 -> "0.401", 1.25 -> "1.25"; distinct speeds (to 1e-10 m/s)
    get distinct labels.
    """
    for digits in range(2, 11):
        if abs(round(speed, digits) - speed) < 1e-12:
            return f"{speed:.{digits}f}"
    return f"{speed:.10f}"


def table_rows(optima: Sequence[Optimum]) -> list[dict]:
    """The table of the main job, one dict per speed with :data:`TABLE_COLUMNS`.

    ``step_rate`` is V / S* [steps/s]; ``binding_limit`` the first joint or actuator
    limit (docs/model.md, "Physical model") among the binding constraints, None when
    none binds.
    """
    rows = []
    for o in optima:
        d = o.summary()
        d["step_rate"] = o.speed / o.step_length if o.feasible else None
        d["binding_limit"] = next((b for b in o.binding if b in LIMIT_NAMES), None)
        rows.append({k: d[k] for k in TABLE_COLUMNS})
    return rows


def top_speed(optima: Sequence[Optimum]) -> dict:
    """The top feasible speed of a sweep and what stops the robot there.

    Keys: ``top_speed`` [m/s] (None when no speed is feasible), ``binding_at_top``
    (the constraints binding at its optimum), ``next_speed`` (the first swept speed
    above it, infeasible; None when it is the fastest swept) and ``stopped_by``: what
    rules out every grid point of the next speed that the legs reach
    (:meth:`~gaitplan.search.optimizer.FeasibilityMap.stopped_by`).
    """
    feasible = [o for o in optima if o.feasible]
    if not feasible:
        return {"top_speed": None, "binding_at_top": [], "next_speed": None, "stopped_by": []}
    top = max(feasible, key=lambda o: o.speed)
    above = [o for o in optima if o.speed > top.speed]
    nxt = min(above, key=lambda o: o.speed) if above else None
    stopped = list(nxt.grid.stopped_by()) if nxt is not None and nxt.grid is not None else []
    return {
        "top_speed": top.speed,
        "binding_at_top": list(top.binding),
        "next_speed": None if nxt is None else nxt.speed,
        "stopped_by": stopped,
    }


def format_top_speed(summary: dict) -> str:
    """One line: the top feasible speed, what binds there, and what stops a faster gait."""
    if summary["top_speed"] is None:
        return "no speed is feasible"
    text = (
        f"top feasible speed {speed_label(summary['top_speed'])} m/s "
        f"(binding there: {', '.join(summary['binding_at_top']) or 'none'})"
    )
    if summary["next_speed"] is None:
        return text + "; it is the fastest speed swept"
    return (
        text + f"; at {speed_label(summary['next_speed'])} m/s no gait: stopped by "
        f"{', '.join(summary['stopped_by']) or 'nothing on the grid'}"
    )


def write_table(optima: Sequence[Optimum], folder: Path, stem: str = "optimal_gaits") -> list[Path]:
    """``<stem>.csv`` and ``<stem>.json`` of the optima."""
    rows = table_rows(optima)
    csv_path = folder / f"{stem}.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(TABLE_COLUMNS)
        for r in rows:
            w.writerow(
                [
                    ";".join(r[k]) if k == "binding" else ("" if r[k] is None else r[k])
                    for k in TABLE_COLUMNS
                ]
            )
    json_path = folder / f"{stem}.json"
    json_path.write_text(json.dumps(rows, indent=2) + "\n")
    return [csv_path, json_path]


def format_table(optima: Sequence[Optimum]) -> str:
    """The table as fixed-width text for the terminal (a column wider than its default
    width where a value needs it, so that the columns stay aligned)."""
    names = ("V [m/s]", "S* [m]", "z_c* [m]", "T [s]", "steps/s", "MSR*")
    rows = []
    for o in optima:
        if not o.feasible:
            rows.append(([speed_label(o.speed), *"-----"], "infeasible"))
            continue
        cells = [speed_label(o.speed), f"{o.step_length:.3f}", f"{o.com_height:.3f}",
                 f"{o.period:.3f}", f"{1.0 / o.period:.3f}", f"{o.msr:.4f}"]  # fmt: skip
        rows.append((cells, ", ".join(o.binding) or "(interior)"))
    widths = [max(width, *(len(cells[i]) for cells, _ in rows))
              for i, width in enumerate((8, 8, 9, 7, 8, 8))]  # fmt: skip

    def line(cells, last: str) -> str:
        return " ".join(f"{c:>{w}}" for c, w in zip(cells, widths, strict=True)) + f"  {last}"

    head = line(names, "binding")
    return "\n".join([head, "-" * len(head), *(line(cells, last) for cells, last in rows)])


def run_speed_sweep(
    problem: Problem,
    speeds: Sequence[float],
    out_dir: str | os.PathLike[str] = "results",
    bounds: Bounds | None = None,
    executor: Executor | None = None,
    progress: bool = True,
    map_shape: tuple[int, int] = (48, 32),
    plots: bool = True,
    folder: ResultFolder | None = None,
    command: str = "",
    plot_process: WorkerPool | None = None,
) -> SweepOutput:
    """Optimise at each speed and write the table, trajectories and plots.

    Writes, into ``out_dir`` (replacing its previous run as a whole):
    ``optimal_gaits.csv`` / ``.json`` (the table), ``top_speed.json``
    (:func:`top_speed`), ``trajectories/V<speed>.npz``
    (the optimal step of each feasible speed, named by :func:`speed_label`),
    ``feasibility_V0.40.npz`` (the Fig. 5 map's data), ``settings.json``,
    ``manifest.json`` and, with ``plots``, ``fig6_optimum_vs_speed.png`` and
    ``fig5_feasibility_V0.40.png``.

    Args:
        folder: An already opened result folder for ``out_dir`` (the CLI opens it
            before building the problem, to refuse a bad folder before any work).
        command: The command line, for the manifest.
        plot_process: A plot process already started (:func:`gaitplan.viz.drawing.start`,
            as ``scripts/run_opt.py`` does before its imports) to draw the plots in; the
            caller shuts it down. By default one is started here (with an executor).

    Raises:
        ParameterError: an empty speed list, or two speeds with the same file label.
        ResultFileError: the folder cannot be written (nothing of the run is then left).
    """
    speeds = [float(v) for v in speeds]
    if not speeds:
        raise ParameterError("speeds", speeds, "at least one speed")
    labels = [speed_label(v) for v in speeds]
    if len(set(labels)) != len(labels):
        dup = sorted({x for x in labels if labels.count(x) > 1})
        raise ParameterError("speeds", speeds, f"distinct speeds (repeated: {', '.join(dup)})")
    bounds = bounds or default_bounds(problem)
    map_job = FeasibilityMapJob.on_box("main", MAP_SPEED, bounds, map_shape)
    # The map and the map's speed first, so that Fig. 5 is drawn while the others run.
    order = sorted(range(len(speeds)), key=lambda i: not math.isclose(speeds[i], MAP_SPEED))
    jobs: list = [map_job, *(OptimizeJob("main", speeds[i], bounds=bounds) for i in order)]
    folder = folder or ResultFolder(out_dir)
    with folder:
        stage = folder.staging
        (stage / "trajectories").mkdir()
        # The plots in a process of their own, forked now: it imports matplotlib on the
        # core this process leaves idle while it loads the kernel, draws Fig. 5 while the
        # sweep runs and Fig. 6 while this process writes the other files.
        plotter = _Plotter.start(plot_process) if plots and executor is not None else None
        ok = False
        try:
            # Before the pool's workers fork: they inherit the loaded kernel and SciPy.
            warm_up(problem, MAP_SPEED, *_box_centre(bounds))
            grid, optima = _sweep(folder, problem, jobs, order, speeds, executor, progress, plotter)
            _write_outputs(folder, problem, bounds, grid, optima, plots, plotter)
            ok = True
        finally:
            if plotter is not None and plot_process is None:
                stop_executor(plotter.pool, interrupted=not ok)
        files = folder.commit(command)
    return SweepOutput(optima=optima, out_dir=folder.out, files=files)


def _sweep(folder, problem, jobs, order, speeds, executor, progress, plotter):
    """Run the jobs; write each optimum's trajectory as it arrives and have Fig. 5 drawn
    once the map and its speed's optimum are back, Fig. 6 once every speed still running is
    faster than one found infeasible (:meth:`_Plotter.draw_fig6_ahead`). Returns (map,
    optima in speed order)."""
    bar = ProgressBar(len(speeds), "optimising", enabled=progress)
    n_optima = 0
    has_map_speed = any(math.isclose(v, MAP_SPEED) for v in speeds)
    fig5: dict[str, object] = {}
    back: dict[int, Optimum] = {}  # by position in speeds
    position = {v: i for i, v in enumerate(speeds)}

    def tick(n_done: int, _total: int, job, result) -> None:
        nonlocal n_optima
        if isinstance(job, OptimizeJob):  # the bar counts speeds; the map runs first
            n_optima += 1
            note = f"V = {speed_label(job.speed)} m/s" + ("" if result.feasible else " infeasible")
            bar.update(n_optima, note)
            _write_trajectory(folder, result)
            back[position[job.speed]] = result
            if math.isclose(job.speed, MAP_SPEED):
                fig5["optimum"] = result
        else:
            fig5["grid"] = result
        checkpoint(f"job:{n_done}")
        ready = "grid" in fig5 and ("optimum" in fig5 or not has_map_speed)
        if plotter is not None and plotter.fig5 is None and ready:
            plotter.draw_fig5(folder, fig5["grid"], fig5.get("optimum"))
        if plotter is not None and plotter.fig6_ahead is None:
            plotter.draw_fig6_ahead(folder, speeds, back)

    results = run_jobs(jobs, {"main": problem}, executor, progress=tick)
    optima = [None] * len(speeds)
    for i, o in zip(order, results[1:], strict=True):
        optima[i] = o
    return results[0], optima


def _box_centre(bounds: Bounds) -> tuple[float, float]:
    """The centre (S, z_c) of the search box [m]."""
    return (sum(bounds.step_length) / 2, sum(bounds.com_height) / 2)


def _bare(optimum: Optimum | None) -> Optimum | None:
    """The optimum without its trajectories and map (what a plot needs, cheap to send)."""
    return None if optimum is None else replace(optimum, result=None, grid=None)


class _Plotter:
    """Draws the main job's plots in a process of their own (``pool``, else one started
    here: :func:`gaitplan.viz.drawing.start`)."""

    def __init__(self, pool: WorkerPool | None = None):
        self.pool = drawing.start() if pool is None else pool
        self.fig5: Future | None = None
        #: Fig. 6 drawn ahead: (its future, the positions of the speeds it took as infeasible).
        self.fig6_ahead: tuple[Future, list[int]] | None = None

    @classmethod
    def start(cls, pool: WorkerPool | None = None) -> _Plotter | None:
        """A plotter in ``pool``, else in a process started now; None where no process can
        be had (EAGAIN): the plots are then drawn in this process, after the sweep."""
        try:
            return cls(pool)
        except OSError:
            return None

    def draw_fig5(self, folder: ResultFolder, grid: FeasibilityMap, optimum: Optimum | None):
        # The map without its constraints, their styles made here: the plot process then
        # unpickles it without importing the scoring pipeline.
        bare, styles = replace(grid, constraints=()), cut_styles(grid)
        path = folder.staging / FIG5
        self.fig5 = self.pool.submit(drawing.draw, "fig5", path, bare, _bare(optimum), styles)
        # Then Fig. 6's frame, while the plot process would wait for the sweep.
        self.pool.submit(drawing.make_fig6_frame)

    def draw_fig6_ahead(
        self, folder: ResultFolder, speeds: Sequence[float], back: dict[int, Optimum]
    ) -> None:
        """Draw Fig. 6 before the sweep ends, taking the speeds still running as infeasible,
        once each of them is faster than a speed found infeasible (the slowest speeds walk,
        the fastest do not: the last jobs are then the fast infeasible ones, and Fig. 6 no
        longer waits for them). :meth:`draw_fig6` keeps it when they are infeasible indeed
        (the figure is then the same), else draws it again."""
        pending = [i for i in range(len(speeds)) if i not in back]
        slowest_stop = min((speeds[i] for i, o in back.items() if not o.feasible), default=None)
        if not pending or slowest_stop is None:
            return
        if not all(speeds[i] > slowest_stop for i in pending):
            return
        optima = [back.get(i) or _infeasible(speeds[i]) for i in range(len(speeds))]
        path = folder.staging / FIG6
        future = self.pool.submit(drawing.draw, "fig6", path, [_bare(o) for o in optima])
        self.fig6_ahead = (future, pending)

    def draw_fig6(self, folder: ResultFolder, optima: Sequence[Optimum]) -> Future:
        """Fig. 6 of the whole sweep: the one drawn ahead where it took the speeds then
        running as infeasible rightly, else drawn now (after it, in the one plot process)."""
        if self.fig6_ahead is not None:
            future, guessed = self.fig6_ahead
            if all(_no_gait(optima[i]) for i in guessed):
                return future
        path = folder.staging / FIG6
        return self.pool.submit(drawing.draw, "fig6", path, [_bare(o) for o in optima])


def _no_gait(optimum: Optimum) -> bool:
    """True where Fig. 6 draws no point: J*, S* and z_c* all NaN (sweep_figure reads those)."""
    return all(math.isnan(v) for v in (optimum.msr, optimum.step_length, optimum.com_height))


def _infeasible(speed: float) -> Optimum:
    """An infeasible optimum at ``speed`` as Fig. 6 sees one (no gait: NaN S*, z_c* and J*)."""
    return Optimum(speed=float(speed), feasible=False, step_length=math.nan,
                   com_height=math.nan, msr=math.nan, binding=(), grid=None)  # fmt: skip


def _write_trajectory(folder: ResultFolder, optimum: Optimum) -> None:
    """``trajectories/V<speed>.npz`` of a feasible optimum, into the staging folder."""
    if optimum.result is None:
        return
    path = folder.staging / "trajectories" / f"V{speed_label(optimum.speed)}.npz"
    staged_write(folder, f"trajectories/{path.name}", lambda: optimum.result.save(path))


def _write_outputs(
    folder: ResultFolder,
    problem: Problem,
    bounds: Bounds,
    grid: FeasibilityMap,
    optima: list[Optimum],
    plots: bool,
    plotter: _Plotter | None,
) -> None:
    """What is left to write once every job is back (the trajectories are written already)."""
    stage = folder.staging
    fig6 = plotter.draw_fig6(folder, optima) if plotter is not None else None
    staged_write(folder, "the table", lambda: write_table(optima, stage))
    top = json.dumps(top_speed(optima), indent=2) + "\n"
    staged_write(folder, "top_speed.json", lambda: (stage / "top_speed.json").write_text(top))
    staged_write(folder, "the map", lambda: _save_map(grid, folder.run_id, stage))
    record = {"run_id": folder.run_id, **settings(problem, bounds)}
    text = json.dumps(record, indent=2) + "\n"
    staged_write(folder, "settings.json", lambda: (stage / "settings.json").write_text(text))
    if not plots:
        return
    map_opt = next((o for o in optima if math.isclose(o.speed, MAP_SPEED)), None)
    if plotter is None:
        staged_write(folder, FIG6, lambda: drawing.draw("fig6", stage / FIG6, optima))
        staged_write(folder, FIG5, lambda: drawing.draw("fig5", stage / FIG5, grid, map_opt))
        return
    if plotter.fig5 is None:  # the map's speed never came back (not swept)
        plotter.draw_fig5(folder, grid, map_opt)
    folder.digest_staged()  # while the plot process draws
    staged_write(folder, FIG6, fig6.result)
    staged_write(folder, FIG5, plotter.fig5.result)


def staged_write(folder: ResultFolder, what: str, write: Callable[[], object]) -> None:
    """Run one write into the staging folder; an OSError becomes a one-line ResultFileError.

    The error names the output folder and ``what`` was being written (the staging
    folder is removed when the error leaves the ``with folder`` block).
    """
    try:
        write()
    except ResultFileError as exc:
        raise ResultFileError(folder.out, f"cannot write {what} ({exc.reason})") from None
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise ResultFileError(folder.out, f"cannot write {what} ({reason})") from None
    checkpoint(f"wrote:{what}")


def _save_map(grid: FeasibilityMap, run_id: str, stage: Path) -> None:
    np.savez(
        stage / f"feasibility_V{MAP_SPEED:.2f}.npz",
        run_id=np.array(run_id),
        step_length=grid.step_length,
        com_height=grid.com_height,
        msr=grid.msr,
        feasible=grid.feasible,
        **{f"ok_{n}": v for n, v in grid.ok.items()},
    )


def settings(problem: Problem, bounds: Bounds) -> dict:
    """The settings of a run, for the record; ``problem`` holds everything needed to rebuild
    its problem (:func:`gaitplan.scoring.provenance.problem_settings`, docs/model.md section 11)."""
    return {
        "robot": problem.robot.model.name,
        "foot": asdict(problem.foot),
        "limits": asdict(problem.limits),
        "options": asdict(problem.options),
        "step_width": problem.step_width,
        "clearance": problem.clearance,
        "dsp_ratio": problem.dsp_ratio,
        "bounds": asdict(bounds),
        "problem": problem.settings(),
    }
