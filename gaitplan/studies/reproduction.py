"""The reproduction of the paper's section IV: every study, its files and its report.

:func:`reproduce` runs Figs. 5-8 under each model reading (READINGS) and the
sensitivity table as one :class:`~gaitplan.studies.jobs.StudyPlan` (equal jobs
run once) through the sweep runner, and writes into the output folder, as one
whole run (:class:`~gaitplan.result_folder.ResultFolder`): for each reading
the PNGs of Figs. 5-8, a CSV of every number plotted and ``optima.json``; at
the top ``sensitivity.csv`` / ``.json``, ``summary.json`` (everything the
report shows, to 6 significant digits) and the report ``reproduction.md``,
generated from the summary alone. A copy of the report can go elsewhere too
(``doc``), with its links relative to where it is.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path

from gaitplan.exceptions import ResultFileError
from gaitplan.fileio import write_text_atomic
from gaitplan.progress import ProgressBar
from gaitplan.result_folder import ResultFolder
from gaitplan.scoring.options import ModelOptions
from gaitplan.scoring.problem import Problem
from gaitplan.search.runner import make_executor, stop_executor
from gaitplan.studies.jobs import StudyPlan, plan_reading, plan_sensitivity
from gaitplan.studies.report import FORMAT, render_report
from gaitplan.studies.settings import READINGS, StudySettings
from gaitplan.studies.summary import (
    reading_summary,
    round_floats,
    sensitivity_summary,
    study_settings,
    write_reading,
    write_sensitivity,
)

#: Name of the report inside the output folder.
REPORT_NAME = "reproduction.md"


def check_report_path(doc: str | os.PathLike[str]) -> Path:
    """Refuse, before any work, a report path that cannot be written.

    Raises:
        ResultFileError: it is a folder, or its folder is missing or not writable.
    """
    path = Path(doc)
    if path.is_dir():
        raise ResultFileError(path, "is a folder, not a file")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise ResultFileError(path, "its folder does not exist or cannot be written")
    return path


def reproduce(
    out: str | os.PathLike[str],
    quick: bool = False,
    workers: int | None = None,
    doc: str | os.PathLike[str] | None = None,
    progress: bool = True,
    command: str = "",
    base: Problem | None = None,
) -> dict:
    """Run every study and write the output folder ``out`` (and the report copy ``doc``).

    Args:
        out: The output folder (replaced as a whole when the run succeeds).
        quick: The tests' reduced resolution (:meth:`StudySettings.quick`).
        workers: Worker processes (default: the number of cores; 1: this process).
        doc: Where to write a copy of the report too (links relative to it).
        progress: Show a progress bar on stderr (it counts jobs).
        command: The command line, recorded in the summary and the report.
        base: The base problem (default: the paper's robot and defaults).

    Returns:
        The summary (what ``summary.json`` holds).

    Raises:
        ResultFileError: ``out`` or ``doc`` cannot be written (checked before any work).
    """
    doc_path = check_report_path(doc) if doc is not None else None
    folder = ResultFolder(out)
    with folder:
        summary = _run(folder, quick, workers, progress, command, base)
        text = render_report(summary)
        write_text_atomic(folder.staging / REPORT_NAME, text)
        folder.commit(command)
    if doc_path is not None:
        prefix = os.path.relpath(folder.out, doc_path.absolute().parent)
        write_text_atomic(doc_path, render_report(summary, Path(prefix).as_posix()))
    return summary


def _physical_problem(plan: StudyPlan, readings: dict) -> Problem | None:
    """The problem of the physical reading's Fig. 5 (None without that reading)."""
    r = readings.get("physical")
    return plan.problems[r.fig5.problem_key] if r is not None else None


def _run(
    folder: ResultFolder,
    quick: bool,
    workers: int | None,
    progress: bool,
    command: str,
    base: Problem | None,
) -> dict:
    t0 = time.perf_counter()
    cfg = StudySettings.quick() if quick else StudySettings()
    base = base or Problem(options=ModelOptions(model="paper"))  # the paper's readings
    plan = StudyPlan(base, cfg)
    readings = {name: plan_reading(plan, name) for name in READINGS}
    sens_plans = plan_sensitivity(plan)
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    bar = ProgressBar(len(plan.jobs), "reproducing", enabled=progress)
    tick: Callable = lambda done, _n, _job, _r: bar.update(done, "optima")  # noqa: E731
    executor = make_executor("processes", n_workers, problems=plan.problems.values())
    ok = False
    try:
        results = plan.run(executor, progress=tick)
        ok = True
    finally:
        stop_executor(executor, interrupted=not ok)
    studies = {name: r.assemble(results) for name, r in readings.items()}
    rows = [p.assemble(results) for p in sens_plans]
    compute_s = time.perf_counter() - t0
    summary = {
        "format": FORMAT,
        "run_id": folder.run_id,
        "command": command,
        "quick": bool(quick),
        "workers": n_workers,
        "n_jobs": len(plan.jobs),
        "settings": study_settings(cfg, base, _physical_problem(plan, readings)),
        "readings": {},
        "sensitivity": [sensitivity_summary(r) for r in rows],
    }
    for name, study in studies.items():
        sub = folder.staging / name
        sub.mkdir()
        summary["readings"][name] = reading_summary(study, write_reading(study, sub))
    write_sensitivity(summary["sensitivity"], folder.staging)
    summary["wall_time_s"] = time.perf_counter() - t0
    summary["compute_time_s"] = compute_s
    summary = round_floats(summary)
    write_text_atomic(folder.staging / "summary.json", json.dumps(summary, indent=1) + "\n")
    return summary
