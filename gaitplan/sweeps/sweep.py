"""Run a design sweep: the rows not yet in the store, through the one sweep runner.

:func:`run_sweep` reads the store and runs the missing rows as jobs of
:func:`gaitplan.search.runner.run_jobs`, committing each row as it ends. The
jobs share one "problem", the sweep's small context, which a process pool's
workers receive once at start and a Dask worker once per chunk of rows
(consecutive rows of the grid share a design point, so a worker's cached
Problem serves the chunk). When a worker dies, the rows not yet stored run
again on a fresh executor, at most :data:`RETRIES` times. The results do not
depend on the executor: each row is the same deterministic optimisation.

At the end it exports ``sweep.csv`` (and ``sweep.parquet``), and writes the
summary plots; interrupted, it leaves the store with every finished batch.
"""

from __future__ import annotations

import itertools
import math
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path

from gaitplan.exceptions import ClusterError
from gaitplan.fileio import write_together
from gaitplan.progress import ProgressBar
from gaitplan.sweeps.design import Design, Row, RowResult, SweepContext, compute_row
from gaitplan.sweeps.executors import lost_worker_errors
from gaitplan.sweeps.store import SweepStore, table, write_csv, write_parquet

#: How many times a batch is resubmitted after its worker died.
RETRIES = 3
#: Most rows in one Dask task by default (seconds of work, against ~2 ms of overhead a task).
MAX_BATCH = 16
#: Tasks per worker the default batching aims at (for load balance).
TASKS_PER_WORKER = 4


def default_batch(n_rows: int, workers: int) -> int:
    """Rows per chunk for Dask: about TASKS_PER_WORKER chunks a worker, at most MAX_BATCH rows.

    A process pool holds the context from its start and takes one row a task.
    """
    return max(1, min(MAX_BATCH, math.ceil(n_rows / (TASKS_PER_WORKER * max(1, workers)))))


@dataclass(frozen=True)
class SweepOutput:
    """What :func:`run_sweep` did.

    Attributes:
        out_dir: The output folder.
        total: Rows of the design.
        skipped: Rows already in the store when it started.
        computed: Rows computed by this run.
        seconds: Wall time of the computation [s].
        rows: The design's table (dicts of the CSV columns), grid order.
        files: The files written (store, CSV, Parquet, plots).
    """

    out_dir: Path
    total: int
    skipped: int
    computed: int
    seconds: float
    rows: list[dict]
    files: list[Path]


#: executor_factory(problems) -> a context manager giving (executor or None, workers).
ExecutorFactory = Callable[..., AbstractContextManager[tuple[Executor | None, int]]]
#: The key of the sweep's context among the runner's problems.
CONTEXT_KEY = "sweep"


@dataclass(frozen=True)
class RowJob:
    """One row as a :func:`~gaitplan.search.runner.run_jobs` job.

    Its "problem" is the sweep's :class:`~gaitplan.sweeps.design.SweepContext`
    (sent once per worker or chunk); the worker builds the row's Problem from
    it, caching robots and problems across the rows it runs.
    """

    problem_key: str
    row: Row

    def run(self, context: SweepContext) -> RowResult:
        """The row's optimum."""
        return compute_row(context, self.row)


class _Progress:
    """done / total, rate and time left on a :class:`ProgressBar`."""

    def __init__(self, total: int, skipped: int, enabled: bool):
        self.bar = ProgressBar(total, "sweep", enabled=enabled)
        self.total, self.done, self.skipped = total, skipped, skipped
        self.start = time.perf_counter()
        if skipped:
            self.bar.update(self.done, f"rows ({skipped} already in the store)")

    def add(self, n: int) -> None:
        self.done += n
        elapsed = time.perf_counter() - self.start
        rate = (self.done - self.skipped) / elapsed if elapsed > 0 else math.inf
        left = (self.total - self.done) / rate if rate > 0 else math.inf
        self.bar.update(self.done, f"rows, {rate:.2f} rows/s, {left:.0f} s left")


def _compute(
    executor_factory: ExecutorFactory,
    design: Design,
    todo: Sequence[Row],
    batch: int | None,
    commit: Callable[[Row, RowResult], None],
) -> None:
    """Run ``todo`` through the runner, committing each row as it ends.

    When a worker dies (a broken process pool, a Dask KilledWorker), the rows
    not yet committed run again on a fresh executor, at most RETRIES times.
    """
    from gaitplan.search.runner import run_jobs

    lost = lost_worker_errors()
    done: set[str] = set()

    def progress(_n: int, _total: int, job: RowJob, result: RowResult) -> None:
        commit(job.row, result)
        done.add(job.row.key)

    for attempt in itertools.count(1):
        remaining = [r for r in todo if r.key not in done]
        with executor_factory(problems=[design.context]) as (executor, workers):
            try:
                run_jobs(
                    [RowJob(CONTEXT_KEY, r) for r in remaining],
                    {CONTEXT_KEY: design.context},
                    executor,
                    progress=progress,
                    chunk_size=batch or default_batch(len(remaining), workers),
                )
                return
            except lost as exc:
                if attempt > RETRIES:
                    raise ClusterError(
                        "sweep", f"workers kept dying ({attempt} times; last: {exc!r})"
                    ) from None


def run_sweep(
    design: Design,
    out_dir: str | os.PathLike[str],
    executor_factory: ExecutorFactory,
    batch: int | None = None,
    progress: bool = True,
    plots: bool = True,
) -> SweepOutput:
    """Compute the design's rows missing from ``out_dir``'s store, then export and plot.

    Args:
        design: The parsed design file (:func:`~gaitplan.sweeps.design.load_design`).
        out_dir: The output folder (``sweep.sqlite``, ``sweep.csv``, plots).
        executor_factory: A context manager factory giving (executor or None, workers)
            (:func:`~gaitplan.sweeps.executors.process_pool`,
            :func:`~gaitplan.sweeps.executors.dask_executor`).
        batch: Rows per task (default :func:`default_batch`).
        progress: Show done / total, rate and time left on stderr.
        plots: Write the summary plots.

    Raises:
        DesignError: ``out_dir`` holds a store of another design.
        ClusterError: the executor cannot be used, or a batch kept losing its worker.
    """
    rows = design.rows()
    with SweepStore(out_dir, design) as store:
        done = store.done_keys()
        todo = [r for r in rows if r.key not in done]
        bar = _Progress(len(rows), len(rows) - len(todo), progress)
        computed = 0
        t0 = time.perf_counter()

        def commit(row: Row, result: RowResult) -> None:
            nonlocal computed
            computed += store.add([row], [result])
            bar.add(1)

        if todo:
            _compute(executor_factory, design, todo, batch, commit)
        seconds = time.perf_counter() - t0
        results = store.results(r.key for r in rows)
        path = store.path
    out = Path(out_dir)
    data = table(design, results)
    with write_together():  # the two tables together or neither
        files = [path, write_csv(design, data, out / "sweep.csv")]
        parquet = write_parquet(design, data, out / "sweep.parquet")
    if parquet is not None:
        files.append(parquet)
    if plots:
        from gaitplan.sweeps.summary import summarize
        from gaitplan.viz.sweep_plots import plot_sweep_summary

        files += plot_sweep_summary(summarize(design, data), out)
    return SweepOutput(
        out_dir=out,
        total=len(rows),
        skipped=len(rows) - len(todo),
        computed=computed,
        seconds=seconds,
        rows=data,
        files=files,
    )
