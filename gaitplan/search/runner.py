"""One sweep runner: typed jobs through any executor, each problem sent to a worker once.

A *job* is a frozen dataclass with a ``problem_key`` and a ``run(problem)``
method (:class:`OptimizeJob`, :class:`FeasibilityMapJob`, the studies' jobs in
:mod:`gaitplan.studies.jobs`). :func:`run_jobs` takes the jobs, a mapping
``problem_key -> Problem`` and an executor, and returns the results in job
order; the executor never changes a result (tests: the same MSR to 1e-12
in-process, with a process pool and with a thread pool). A "problem" is
whatever picklable object the jobs' ``run`` takes: usually a
:class:`~gaitplan.scoring.problem.Problem`; a design sweep sends its small
:class:`~gaitplan.sweeps.design.SweepContext` instead, from which each worker
builds (and caches) the problems of its designs.

How each problem reaches the workers (docs/model.md, "Sweeps and result folders"):

* ``executor=None``: the jobs run in this process, nothing is pickled.
* A :class:`~concurrent.futures.ThreadPoolExecutor` (or any executor with a
  true ``shares_memory`` attribute): the threads share the problem objects,
  nothing is pickled.
* A :class:`ProblemPool` (``make_executor("processes", ..., problems=...)``):
  its initializer unpickles the problems once in each worker process and keeps
  them in a per-process registry keyed by the SHA-256 of their pickle; each
  task carries only that key and the job. A problem the pool was not given
  goes as for a generic executor.
* Any other executor (a plain ProcessPoolExecutor, a Dask
  ``Client.get_executor()``): the jobs travel in chunks (about four per
  worker), each chunk carrying each of its problems' pickle once; a worker
  unpickles a problem the first time it sees its key and keeps it (the same
  per-process registry), so a problem is unpickled at most once per worker
  process. Progress then advances a chunk at a time.

Workers of a :class:`ProblemPool` end with their parent whatever signal the
parent gets: each asks the kernel for SIGKILL when its parent dies
(``prctl(PR_SET_PDEATHSIG)``, Linux) and a watchdog thread exits when the
parent's pid changes (every platform); they ignore SIGINT, which the parent
handles. An exception raised by a job (a :class:`~gaitplan.exceptions.GaitplanError`
included, which pickles with its arguments) is re-raised by :func:`run_jobs`
after the jobs not yet started are cancelled.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import os
import pickle
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from concurrent.futures import (
    FIRST_COMPLETED,
    Executor,
    Future,
    ThreadPoolExecutor,
    wait,
)
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from gaitplan import kernels
from gaitplan.exceptions import ParameterError
from gaitplan.scoring.problem import Problem
from gaitplan.search.optimizer import Bounds, FeasibilityMap, Optimum, feasibility_map, optimize
from gaitplan.workers import WorkerPool

#: Executor kinds that :func:`make_executor` makes.
EXECUTOR_KINDS = ("processes", "threads", "none")


@runtime_checkable
class Job(Protocol):
    """What :func:`run_jobs` runs: a picklable frozen dataclass naming its problem."""

    problem_key: Hashable

    def run(self, problem: Problem) -> Any:
        """The job's result for ``problem`` (the one its ``problem_key`` names)."""


def _check_speed(speed: float) -> float:
    speed = float(speed)
    if not (math.isfinite(speed) and speed > 0):
        raise ParameterError("speed", speed, "a finite speed > 0 m/s")
    return speed


@dataclass(frozen=True)
class OptimizeJob:
    """The optimum of one problem at one speed (:func:`~gaitplan.search.optimizer.optimize`).

    Attributes:
        problem_key: Key of the problem in the mapping given to :func:`run_jobs`.
        speed: V [m/s].
        bounds: Search box (None: the problem's default box).
        grid_shape: The optimiser's coarse grid (n_S, n_z).
        starts: How many of the best grid points the pattern search starts from.
        keep_result: Evaluate the optimum once more with its trajectories.
    """

    problem_key: Hashable
    speed: float
    bounds: Bounds | None = None
    grid_shape: tuple[int, int] = (24, 16)
    starts: int = 1
    keep_result: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", _check_speed(self.speed))
        shape = tuple(int(n) for n in self.grid_shape)
        if len(shape) != 2 or min(shape) < 2:
            raise ParameterError("grid_shape", self.grid_shape, "(n_S, n_z), both >= 2")
        object.__setattr__(self, "grid_shape", shape)
        if int(self.starts) < 1:
            raise ParameterError("starts", self.starts, ">= 1")

    def run(self, problem: Problem) -> Optimum:
        """The optimum (an infeasible :class:`Optimum` when nothing in the box is feasible)."""
        return optimize(
            problem,
            self.speed,
            bounds=self.bounds,
            grid_shape=self.grid_shape,
            starts=int(self.starts),
            keep_result=self.keep_result,
        )


@dataclass(frozen=True)
class FeasibilityMapJob:
    """Scores of a grid over (S, z_c) at one speed (the paper's Fig. 5 map).

    Attributes:
        problem_key: Key of the problem in the mapping given to :func:`run_jobs`.
        speed: V [m/s].
        step_lengths: S axis [m].
        com_heights: z_c axis [m].
    """

    problem_key: Hashable
    speed: float
    step_lengths: tuple[float, ...]
    com_heights: tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", _check_speed(self.speed))
        for name in ("step_lengths", "com_heights"):
            axis = tuple(float(v) for v in getattr(self, name))
            if not axis or not all(math.isfinite(v) and v > 0 for v in axis):
                raise ParameterError(name, axis, "a non-empty list of lengths > 0 m")
            object.__setattr__(self, name, axis)

    @classmethod
    def on_box(
        cls, problem_key: Hashable, speed: float, bounds: Bounds, shape: tuple[int, int]
    ) -> FeasibilityMapJob:
        """The map of ``shape`` = (n_S, n_z) points spanning ``bounds``."""
        return cls(
            problem_key,
            speed,
            tuple(np.linspace(*bounds.step_length, int(shape[0]))),
            tuple(np.linspace(*bounds.com_height, int(shape[1]))),
        )

    def run(self, problem: Problem) -> FeasibilityMap:
        """The map."""
        return feasibility_map(problem, self.speed, self.step_lengths, self.com_heights)


#: progress(done, total, job, result), called as each job ends (``done`` counts jobs).
Progress = Callable[[int, int, Any, Any], None]


# ----------------------------------------------------------------- worker side

#: Problems met in chunks that a worker keeps (least recently used dropped first).
_CACHE_SIZE = 64
_installed: dict[str, Problem] = {}  # by a ProblemPool initializer, kept for the pool's life
_cache: OrderedDict[str, Problem] = OrderedDict()
_lock = threading.Lock()


def _registered(digest: str, data: bytes | None) -> Problem:
    """The problem of ``digest`` in this process, unpickled from ``data`` the first time."""
    with _lock:
        problem = _installed.get(digest) or _cache.get(digest)
        if problem is not None:
            if digest in _cache:
                _cache.move_to_end(digest)
            return problem
    if data is None:
        raise RuntimeError(f"problem {digest[:12]} is not installed in worker {os.getpid()}")
    problem = pickle.loads(data)
    with _lock:
        _cache[digest] = problem
        while len(_cache) > _CACHE_SIZE:
            _cache.popitem(last=False)
    return problem


def install_problems(payloads: Mapping[str, bytes]) -> None:
    """Unpickle ``{digest: pickle}`` into this process's registry, for good (pool initializer)."""
    for digest, data in payloads.items():
        if digest not in _installed:
            _installed[digest] = pickle.loads(data)


# A job on an executor's worker scores on one thread: the executor gives every core a
# worker of its own (kernels.limit_threads).


def _run_installed(digest: str, job: Job) -> Any:
    with kernels.limit_threads(1):
        return job.run(_registered(digest, None))


def _run_shared(problem: Problem, job: Job) -> Any:
    with kernels.limit_threads(1):
        return job.run(problem)


def _run_chunk(payloads: Mapping[str, bytes], items: Sequence[tuple[str, Job]]) -> list:
    with kernels.limit_threads(1):
        return [job.run(_registered(digest, payloads[digest])) for digest, job in items]


# ----------------------------------------------------------------- executors


class ProblemPool(WorkerPool):
    """A process pool whose workers hold the given problems from their start.

    Each worker unpickles every problem once, in its initializer, and ends with
    the parent (see the module docstring; :class:`~gaitplan.workers.WorkerPool`).
    :meth:`terminate` kills the workers at once (Ctrl-C, an error) instead of waiting
    for their running jobs. ``nice`` lowers the workers' scheduling priority by that
    much (where the platform has ``os.nice``), so that another process of the job (the
    main job's plots) runs first when they share the cores.
    """

    def __init__(self, max_workers: int, problems: Iterable[Problem] = (), nice: int = 0):
        payloads = dict(_pickled(p) for p in problems)
        #: SHA-256 digests of the problems every worker holds.
        self.installed = frozenset(payloads)
        super().__init__(max_workers, nice=nice, initializer=install_problems, initargs=(payloads,))


def make_executor(
    kind: str | None = "processes",
    workers: int | None = None,
    problems: Iterable[Problem] = (),
    nice: int = 0,
) -> Executor | None:
    """An executor for :func:`run_jobs`.

    Args:
        kind: "processes" (a :class:`ProblemPool`), "threads" (a
            ThreadPoolExecutor) or "none"/None (run in this process).
        workers: Number of workers (default: the number of cores); 1 means None.
        problems: Problems the process pool's workers install at start.
        nice: How much lower the process pool's workers run (:class:`ProblemPool`).

    Returns:
        The executor, or None (run in-process). Shut it down after use.
    """
    kind = "none" if kind is None else kind
    if kind not in EXECUTOR_KINDS:
        raise ParameterError("executor kind", kind, f"one of {', '.join(EXECUTOR_KINDS)}")
    n = (os.cpu_count() or 1) if workers is None else int(workers)
    if n < 1:
        raise ParameterError("workers", workers, ">= 1")
    if kind == "none" or n == 1:
        return None
    if kind == "threads":
        return ThreadPoolExecutor(max_workers=n)
    return ProblemPool(n, problems, nice=nice)


def stop_executor(executor: Executor | None, interrupted: bool = False) -> None:
    """Shut ``executor`` down; after an interruption or error, without waiting for running jobs.

    A :class:`~gaitplan.workers.WorkerPool` (a :class:`ProblemPool`, the plot process)
    then kills its workers; other executors cancel the jobs not yet started.
    """
    if executor is None:
        return
    if interrupted and isinstance(executor, WorkerPool):
        executor.terminate()
    else:
        executor.shutdown(wait=not interrupted, cancel_futures=True)


# ----------------------------------------------------------------- warming up


def warm_up(problem: Problem, speed: float, step_length: float, com_height: float) -> None:
    """Load in this process what scoring ``problem`` and optimising need, before a pool forks.

    Scores one candidate and its reach margin (importing numba and loading the compiled
    kernel from numba's cache, or compiling it on the first run, which the kernel's first
    call says on stderr), so that the workers of a :class:`ProblemPool`, forked afterwards,
    inherit it instead of each loading it again.
    """
    S, z = np.array([step_length]), np.array([com_height])
    problem.score(speed, S, z)
    problem.reach_margin(speed, S, z)


# ----------------------------------------------------------------- the runner


def _pickled(problem: Problem) -> tuple[str, bytes]:
    data = pickle.dumps(problem, protocol=pickle.HIGHEST_PROTOCOL)
    return hashlib.sha256(data).hexdigest(), data


def _worker_count(executor: Executor) -> int:
    n = getattr(executor, "_max_workers", None)
    return int(n) if isinstance(n, int) and n > 0 else (os.cpu_count() or 1)


def run_jobs(
    jobs: Sequence[Job],
    problems: Mapping[Hashable, Problem],
    executor: Executor | None = None,
    progress: Progress | None = None,
    chunks_per_worker: int = 4,
    chunk_size: int | None = None,
) -> list:
    """Run every job on its problem; the results in job order.

    Args:
        jobs: Typed jobs (:class:`Job`), each naming its problem by ``problem_key``.
        problems: ``problem_key -> Problem``.
        executor: Any :class:`concurrent.futures.Executor`, or None (this process).
            How the problems reach the workers depends on its kind (module docstring).
        progress: Called as ``progress(done, total, job, result)`` as jobs end.
        chunks_per_worker: Chunks per worker for a generic executor.
        chunk_size: Jobs per chunk for a generic executor instead (e.g. for a Dask
            cluster, whose size the executor does not tell).

    Raises:
        ParameterError: a job names a problem that ``problems`` lacks.
        Exception: the first exception a job raised (the others are cancelled).
    """
    jobs = list(jobs)
    missing = {j.problem_key for j in jobs} - set(problems)
    if missing:
        raise ParameterError("problem_key", sorted(map(repr, missing)), "a key of problems")
    total = len(jobs)
    results: list = [None] * total
    if executor is None:
        for i, job in enumerate(jobs):
            results[i] = job.run(problems[job.problem_key])
            if progress is not None:
                progress(i + 1, total, job, results[i])
        return results
    if isinstance(executor, ThreadPoolExecutor) or getattr(executor, "shares_memory", False):
        tasks = {
            executor.submit(_run_shared, problems[job.problem_key], job): [i]
            for i, job in enumerate(jobs)
        }
        return _collect(tasks, jobs, results, progress, chunked=False)
    digests = {key: _pickled(problems[key]) for key in {j.problem_key for j in jobs}}
    installed = getattr(executor, "installed", frozenset())
    if isinstance(executor, ProblemPool) and all(d in installed for d, _ in digests.values()):
        tasks = {
            executor.submit(_run_installed, digests[job.problem_key][0], job): [i]
            for i, job in enumerate(jobs)
        }
        return _collect(tasks, jobs, results, progress, chunked=False)
    if chunk_size is not None:
        n_chunks = max(1, math.ceil(total / max(1, int(chunk_size))))
    else:
        n_chunks = max(1, min(total, chunks_per_worker * _worker_count(executor)))
    bounds = np.linspace(0, total, n_chunks + 1).round().astype(int)
    tasks = {}
    for lo, hi in itertools.pairwise(bounds):
        if hi <= lo:
            continue
        idx = list(range(lo, hi))
        keys = {jobs[i].problem_key for i in idx}
        payloads = {digests[k][0]: digests[k][1] for k in keys}
        items = [(digests[jobs[i].problem_key][0], jobs[i]) for i in idx]
        tasks[executor.submit(_run_chunk, payloads, items)] = idx
    return _collect(tasks, jobs, results, progress, chunked=True)


def _collect(
    tasks: dict[Future, list[int]],
    jobs: list,
    results: list,
    progress: Progress | None,
    chunked: bool,
) -> list:
    """Wait for the tasks; fill ``results``; on any exception cancel the rest and raise."""
    done_count, total = 0, len(jobs)
    pending = set(tasks)
    try:
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in sorted(finished, key=lambda f: tasks[f][0]):
                value = fut.result()
                idx = tasks[fut]
                values = value if chunked else [value]
                for i, v in zip(idx, values, strict=True):
                    results[i] = v
                    done_count += 1
                    if progress is not None:
                        progress(done_count, total, jobs[i], v)
    except BaseException:
        for fut in pending:
            fut.cancel()
        raise
    return results
