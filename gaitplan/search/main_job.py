"""The main job: optimal (S, z_c) at each speed, its table, trajectories and plots.

``scripts/run_opt.py`` and ``gaitplan run`` call :func:`run_speed_sweep`.
All outputs are first written to a temporary folder beside the output folder
and moved into it only when everything succeeded, so a failed run leaves no
half-written files behind.
"""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
import tempfile
from collections.abc import Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from gaitplan.exceptions import ResultFileError
from gaitplan.progress import ProgressBar
from gaitplan.scoring.problem import Problem
from gaitplan.search.optimizer import Bounds, Optimum, default_bounds, feasibility_map, sweep

#: Columns of the main job's table (CSV and JSON keys).
TABLE_COLUMNS = (
    "speed",
    "step_length",
    "com_height",
    "step_time",
    "msr",
    "feasible",
    "binding",
)

#: Speed of the paper's Fig. 5 map [m/s].
MAP_SPEED = 0.4


def default_speeds() -> list[float]:
    """0.1 .. 2.0 m/s by 0.1 (the paper's range)."""
    return [round(0.1 * i, 10) for i in range(1, 21)]


@dataclass(frozen=True)
class SweepOutput:
    """What :func:`run_speed_sweep` produced."""

    optima: list[Optimum]
    out_dir: Path
    files: list[Path]


def prepare_out_dir(out_dir: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Check that ``out_dir`` can be written; returns (out_dir, a fresh staging folder).

    Raises:
        ResultFileError: the folder or its parent cannot be created or written.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ResultFileError(out, "exists and is not a folder")
    parent = out.parent if str(out.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=parent))
    except OSError as exc:
        raise ResultFileError(out, f"cannot write there ({exc.strerror})") from None
    return out, staging


def commit_out_dir(staging: Path, out: Path) -> list[Path]:
    """Move every staged file into ``out`` (created if needed); remove the staging folder."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        moved = []
        for src in sorted(staging.rglob("*")):
            if src.is_file():
                dst = out / src.relative_to(staging)
                dst.parent.mkdir(parents=True, exist_ok=True)
                os.replace(src, dst)
                moved.append(dst)
    except OSError as exc:
        raise ResultFileError(out, f"cannot write there ({exc.strerror})") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return moved


def table_rows(optima: Sequence[Optimum]) -> list[dict]:
    """The table of the main job, one dict per speed with :data:`TABLE_COLUMNS`."""
    rows = []
    for o in optima:
        d = o.summary()
        rows.append({k: d[k] for k in TABLE_COLUMNS})
    return rows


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
    """The table as fixed-width text for the terminal."""
    head = f"{'V [m/s]':>8} {'S* [m]':>8} {'z_c* [m]':>9} {'T [s]':>7} {'MSR*':>8}  binding"
    lines = [head, "-" * len(head)]
    for o in optima:
        if not o.feasible:
            lines.append(f"{o.speed:8.2f} {'-':>8} {'-':>9} {'-':>7} {'-':>8}  infeasible")
            continue
        lines.append(
            f"{o.speed:8.2f} {o.step_length:8.3f} {o.com_height:9.3f} {o.period:7.3f} "
            f"{o.msr:8.4f}  {', '.join(o.binding) or '(interior)'}"
        )
    return "\n".join(lines)


def make_executor(workers: int | None) -> Executor | None:
    """A process pool of ``workers`` (default: the number of cores); None for 1 worker."""
    n = (os.cpu_count() or 1) if workers is None else int(workers)
    if n <= 1:
        return None
    return ProcessPoolExecutor(max_workers=n)


def run_speed_sweep(
    problem: Problem,
    speeds: Sequence[float],
    out_dir: str | os.PathLike[str] = "results",
    bounds: Bounds | None = None,
    executor: Executor | None = None,
    progress: bool = True,
    map_shape: tuple[int, int] = (48, 32),
    plots: bool = True,
) -> SweepOutput:
    """Optimise at each speed and write the table, trajectories and plots.

    Writes, into ``out_dir``: ``optimal_gaits.csv`` / ``.json`` (the table),
    ``trajectories/V<speed>.npz`` (the optimal step of each feasible speed),
    ``fig6_optimum_vs_speed.png`` and ``fig5_feasibility_V0.40.png`` (with
    ``feasibility_V0.40.npz``, the map's data).
    """
    out, staging = prepare_out_dir(out_dir)
    try:
        bar = ProgressBar(len(speeds) + 1, "optimising", enabled=progress)

        def tick(done: int, total: int, opt: Optimum) -> None:
            note = f"V = {opt.speed:.2f} m/s" + ("" if opt.feasible else " infeasible")
            bar.update(done, note)

        optima = sweep(problem, speeds, executor=executor, progress=tick, bounds=bounds)
        bounds = bounds or default_bounds(problem)
        grid = feasibility_map(
            problem,
            MAP_SPEED,
            np.linspace(*bounds.step_length, map_shape[0]),
            np.linspace(*bounds.com_height, map_shape[1]),
        )
        bar.update(len(speeds) + 1, f"map at V = {MAP_SPEED} m/s")
        write_table(optima, staging)
        traj = staging / "trajectories"
        traj.mkdir()
        for o in optima:
            if o.result is not None:
                o.result.save(traj / f"V{o.speed:.2f}.npz")
        np.savez(
            staging / f"feasibility_V{MAP_SPEED:.2f}.npz",
            step_length=grid.step_length,
            com_height=grid.com_height,
            msr=grid.msr,
            feasible=grid.feasible,
            **{f"ok_{n}": v for n, v in grid.ok.items()},
        )
        (staging / "settings.json").write_text(json.dumps(settings(problem, bounds), indent=2))
        if plots:
            from gaitplan.viz.plots import plot_feasibility, plot_sweep

            plot_sweep(optima, staging / "fig6_optimum_vs_speed.png")
            map_opt = next((o for o in optima if math.isclose(o.speed, MAP_SPEED)), None)
            plot_feasibility(grid, staging / f"fig5_feasibility_V{MAP_SPEED:.2f}.png", map_opt)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    files = commit_out_dir(staging, out)
    return SweepOutput(optima=optima, out_dir=out, files=files)


def settings(problem: Problem, bounds: Bounds) -> dict:
    """The settings of a run, for the record."""
    return {
        "robot": problem.robot.model.name,
        "foot": asdict(problem.foot),
        "limits": asdict(problem.limits),
        "options": asdict(problem.options),
        "step_width": problem.step_width,
        "clearance": problem.clearance,
        "dsp_ratio": problem.dsp_ratio,
        "bounds": asdict(bounds),
    }
