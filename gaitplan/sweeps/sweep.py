"""Run a design sweep: the rows not yet in the store, in batches, on any executor.

:func:`run_sweep` reads the store, batches the missing rows (consecutive rows
of the grid share a design point, so a worker's cached problem serves the
whole batch), submits the batches, and commits each batch's rows as it
finishes. A batch whose worker died is resubmitted (on a new pool when a
process pool broke), at most :data:`RETRIES` times. The results do not depend
on the executor: each row is the same deterministic optimisation.

At the end it exports ``sweep.csv`` (and ``sweep.parquet``), and writes the
summary plots; interrupted, it leaves the store with every finished batch.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path

from gaitplan.exceptions import ClusterError
from gaitplan.progress import ProgressBar
from gaitplan.sweeps.design import Design, Row, RowResult, compute_rows
from gaitplan.sweeps.executors import lost_worker_errors
from gaitplan.sweeps.store import SweepStore, table, write_csv, write_parquet

#: How many times a batch is resubmitted after its worker died.
RETRIES = 3
#: Most rows in one task by default (about 2-10 s of work, against ~2 ms of Dask overhead).
MAX_BATCH = 16
#: Tasks per worker the default batching aims at (for load balance).
TASKS_PER_WORKER = 4


def default_batch(n_rows: int, workers: int) -> int:
    """Rows per task: about TASKS_PER_WORKER tasks a worker, at most MAX_BATCH rows each."""
    return max(1, min(MAX_BATCH, math.ceil(n_rows / (TASKS_PER_WORKER * max(1, workers)))))


def batches(rows: Sequence[Row], size: int) -> list[tuple[Row, ...]]:
    """Consecutive chunks of ``size`` rows (grid order: a chunk mostly shares a design)."""
    return [tuple(rows[i : i + size]) for i in range(0, len(rows), size)]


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


ExecutorFactory = Callable[[], AbstractContextManager[tuple[Executor | None, int]]]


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
    commit: Callable[[tuple[Row, ...], list[RowResult]], None],
) -> None:
    """Run ``todo`` in batches, calling ``commit`` as each batch finishes."""
    attempts: dict[str, int] = {}
    pending: list[tuple[Row, ...]] | None = None
    while pending is None or pending:
        with executor_factory() as (executor, workers):
            if pending is None:
                pending = batches(todo, batch or default_batch(len(todo), workers))
            if executor is None:
                for b in pending:
                    commit(b, compute_rows(design.context, b))
                return
            pending = _submit_all(executor, design, pending, attempts, commit)


def _submit_all(
    executor: Executor,
    design: Design,
    pending: list[tuple[Row, ...]],
    attempts: dict[str, int],
    commit: Callable[[tuple[Row, ...], list[RowResult]], None],
) -> list[tuple[Row, ...]]:
    """Submit every batch; commit as they finish. Returns the batches whose worker died
    when the executor broke (to resubmit on a new one); resubmits at once otherwise."""
    from concurrent.futures import BrokenExecutor

    lost = lost_worker_errors()
    futures: dict[Future, tuple[Row, ...]] = {
        executor.submit(compute_rows, design.context, b): b for b in pending
    }
    broken: list[tuple[Row, ...]] = []
    while futures:
        finished, _ = wait(futures, return_when=FIRST_COMPLETED)
        for fut in finished:
            b = futures.pop(fut)
            try:
                results = fut.result()
            except lost as exc:
                key = b[0].key
                attempts[key] = attempts.get(key, 0) + 1
                if attempts[key] > RETRIES:
                    raise ClusterError(
                        "sweep", f"a batch lost its worker {attempts[key]} times ({exc})"
                    ) from None
                if isinstance(exc, BrokenExecutor):
                    broken.append(b)
                else:
                    futures[executor.submit(compute_rows, design.context, b)] = b
                continue
            commit(b, results)
    return broken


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

        def commit(b: tuple[Row, ...], results: list[RowResult]) -> None:
            nonlocal computed
            computed += store.add(b, results)
            bar.add(len(results))

        if todo:
            _compute(executor_factory, design, todo, batch, commit)
        seconds = time.perf_counter() - t0
        results = store.results(r.key for r in rows)
        path = store.path
    out = Path(out_dir)
    data = table(design, results)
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
