"""The sweep runner (gaitplan.search.runner): executors, problems sent once, errors, progress."""

from __future__ import annotations

import os
import pickle
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np
import pytest

from gaitplan.exceptions import ParameterError, ResultFileError, UnreachablePoseError
from gaitplan.scoring.options import ModelOptions
from gaitplan.scoring.problem import Problem
from gaitplan.search.runner import (
    FeasibilityMapJob,
    OptimizeJob,
    ProblemPool,
    make_executor,
    run_jobs,
)

#: Problems unpickled in this process (counted by CountingProblem; 0 in the test process).
UNPICKLED = 0


class CountingProblem(Problem):
    """A problem that counts how often it is unpickled, in the process that unpickles it."""

    def __setstate__(self, state: dict) -> None:
        global UNPICKLED
        UNPICKLED += 1
        self.__dict__.update(state)


@dataclass(frozen=True)
class WhoJob:
    """Which process ran the job, and how many problems that process had unpickled by then."""

    problem_key: str
    index: int

    def run(self, problem: Problem) -> tuple[int, int, int]:
        return os.getpid(), UNPICKLED, self.index


@pytest.fixture(scope="module")
def problems(paper_robot) -> dict[str, Problem]:
    base = Problem(robot=paper_robot, options=ModelOptions(model="paper"))
    return {"eta60": base, "eta40": base.replace(foot=replace(base.foot, eta=0.4))}


def _jobs() -> list:
    jobs: list = [
        OptimizeJob(key, v, grid_shape=(10, 8), keep_result=False)
        for key in ("eta60", "eta40")
        for v in (0.3, 0.9, 1.5)
    ]
    jobs.insert(2, FeasibilityMapJob("eta60", 0.4, (0.1, 0.3, 0.5), (0.6, 0.7, 0.8)))
    return jobs


def _summary(results) -> list:
    out = []
    for r in results:
        if hasattr(r, "binding"):
            out.append((r.speed, r.step_length, r.com_height, r.msr, r.binding))
        else:
            out.append((r.speed, np.nan_to_num(r.msr, nan=-1.0).tolist(), r.feasible.tolist()))
    return out


@pytest.mark.parametrize("kind", ["problem_pool", "plain_process_pool", "threads"])
def test_results_do_not_depend_on_the_executor(problems, kind):
    """Two problems, optima at three speeds each and a map give the same numbers (MSR to 1e-12,
    the same S*, z_c* and binding constraints) in this process and through each executor kind,
    in job order."""
    serial = run_jobs(_jobs(), problems)
    if kind == "problem_pool":
        ex = make_executor("processes", 2, problems=problems.values())
        assert isinstance(ex, ProblemPool)
    elif kind == "plain_process_pool":
        ex = ProcessPoolExecutor(2)
    else:
        ex = make_executor("threads", 2)
        assert isinstance(ex, ThreadPoolExecutor)
    with ex:
        pooled = run_jobs(_jobs(), problems, ex)
    a, b = _summary(serial), _summary(pooled)
    assert len(a) == len(b) == len(_jobs())
    for x, y in zip(a, b, strict=True):
        assert x[0] == y[0]
        if len(x) == 5:
            assert abs(x[3] - y[3]) <= 1e-12 * x[3] and x[4] == y[4]
            assert x[1:3] == pytest.approx(y[1:3], abs=1e-12)
        else:
            assert x == y


@pytest.mark.parametrize("kind", ["problem_pool", "plain_process_pool"])
def test_a_problem_is_unpickled_once_per_worker(paper_robot, kind):
    """Twelve jobs on one problem, through two worker processes: each worker unpickles the
    problem once (a pool that installs it at start: exactly once; a plain pool, sent in chunks:
    at most once), never once per job; in this process it is never unpickled."""
    problem = CountingProblem(robot=paper_robot)
    jobs = [WhoJob("p", i) for i in range(12)]
    if kind == "problem_pool":
        ex = make_executor("processes", 2, problems=[problem])
    else:
        ex = ProcessPoolExecutor(2)
    with ex:
        results = run_jobs(jobs, {"p": problem}, ex)
    assert [r[2] for r in results] == list(range(12))
    per_worker: dict[int, int] = {}
    for pid, count, _ in results:
        per_worker[pid] = max(per_worker.get(pid, 0), count)
    assert os.getpid() not in per_worker and UNPICKLED == 0
    if kind == "problem_pool":
        assert set(per_worker.values()) == {1}
    else:
        assert all(c <= 1 for c in per_worker.values()) and max(per_worker.values()) == 1


def test_threads_and_in_process_never_unpickle(paper_robot):
    """Threads share the problem object: nothing is unpickled anywhere."""
    problem = CountingProblem(robot=paper_robot)
    jobs = [WhoJob("p", i) for i in range(4)]
    with make_executor("threads", 2) as ex:
        assert {r[1] for r in run_jobs(jobs, {"p": problem}, ex)} == {0}
    assert {r[1] for r in run_jobs(jobs, {"p": problem})} == {0}


@pytest.mark.parametrize("kind", ["problem_pool", "plain_process_pool", "none"])
def test_a_worker_error_comes_back_as_itself(problems, kind):
    """A speed the model refuses (1e-6 m/s overflows cosh) raised in a worker reaches the caller
    as the same ParameterError naming the speed, not as a broken pool."""
    jobs = [OptimizeJob("eta60", 1e-6, grid_shape=(4, 3), keep_result=False)]
    ex = {
        "problem_pool": lambda: make_executor("processes", 2, problems=problems.values()),
        "plain_process_pool": lambda: ProcessPoolExecutor(2),
        "none": lambda: None,
    }[kind]()
    try:
        with pytest.raises(ParameterError, match="speed = 1e-06"):
            run_jobs(jobs, problems, ex)
    finally:
        if ex is not None:
            ex.shutdown()


@pytest.mark.parametrize(
    "exc",
    [
        ParameterError("speed", 1e-6, "> 0"),
        UnreachablePoseError("left", 0.1, lacking=0.002, residual=None),
        ResultFileError("out/x.npz", "cannot write there"),
    ],
)
def test_gaitplan_errors_pickle_with_their_data(exc):
    """Every project error survives a pickle round trip with its message and attributes."""
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is type(exc) and str(back) == str(exc)
    assert {k: v for k, v in vars(back).items()} == vars(exc)


@pytest.mark.parametrize("kind", ["none", "plain_process_pool"])
def test_progress_counts_every_job_once(problems, kind):
    """progress(done, total, job, result) is called once per job, done running 1..total, with
    the job and its result (also when the jobs travel in chunks)."""
    jobs = [WhoJob("eta60", i) for i in range(7)]
    calls = []
    ex = ProcessPoolExecutor(2) if kind != "none" else None
    try:
        results = run_jobs(jobs, problems, ex, progress=lambda *a: calls.append(a))
    finally:
        if ex is not None:
            ex.shutdown()
    assert [c[0] for c in calls] == list(range(1, 8)) and {c[1] for c in calls} == {7}
    assert sorted(c[2].index for c in calls) == list(range(7))
    assert all(results[c[2].index] == c[3] for c in calls)


def test_bad_jobs_are_refused_before_work(problems):
    """A job naming a missing problem, or a non-positive speed, is refused with the name."""
    with pytest.raises(ParameterError, match="problem_key"):
        run_jobs([OptimizeJob("nope", 0.4)], problems)
    with pytest.raises(ParameterError, match="speed"):
        OptimizeJob("eta60", -0.4)
    with pytest.raises(ParameterError, match="executor kind"):
        make_executor("gpu", 2)


def test_dask_executor_runs_the_same_jobs(problems):
    """A Dask client's executor (a generic executor: jobs in chunks) gives the same optima."""
    distributed = pytest.importorskip("distributed")
    jobs = _jobs()[:3]
    serial = run_jobs(jobs, problems)
    with distributed.Client(
        processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None
    ) as client:  # (no dashboard: it would bind port 8787, which a concurrent run may hold)
        via_dask = run_jobs(jobs, problems, client.get_executor())
    assert _summary(serial) == _summary(via_dask)
