"""A batch scored on several threads (gaitplan/kernels/__init__.py, ``in_chunks``): the
same output to the bit as on one, the compiled loops running without the GIL, the
thread count's sources, and one thread in the workers of the job pools."""

from __future__ import annotations

import itertools
import threading
import time

import numpy as np
import pytest

from gaitplan import kernels
from gaitplan.exceptions import UsageError
from gaitplan.kernels import paper_layout, physical_layout
from gaitplan.scoring import fused
from gaitplan.scoring.problem import ModelOptions, Problem
from gaitplan.search.optimizer import default_bounds

needs_numba = pytest.mark.skipif(not kernels.available(), reason="numba is not installed")


@pytest.fixture(scope="module")
def problems(kernel_problems) -> dict[str, Problem]:
    return {
        "paper": kernel_problems["paper/paper"],
        "physical": kernel_problems["paper/physical"],
        "talos": kernel_problems["talos/physical"],
    }


def _call(problem: Problem, speed: float, k: int, seed: int):
    """(layout, score_batch's arguments without out) for k candidates over the search box."""
    bounds = default_bounds(problem)
    rng = np.random.default_rng(seed)
    S = rng.uniform(*bounds.step_length, k)
    bottom, top = problem.com_height_range()
    z = rng.uniform(max(bounds.com_height[0], bottom), top + 0.05, k)
    inputs = fused.fused_inputs(problem)
    if isinstance(inputs, fused.PhysicalInputs):
        rest = (*inputs.arrays, inputs.never_stop, inputs.regeneration, inputs.n_samples, False)
        return physical_layout, "physical", (speed, S, z, *rest)
    args = (speed, S, z, inputs.params, inputs.regeneration, inputs.n_samples, False)
    return paper_layout, "paper", args


@needs_numba
@pytest.mark.parametrize("name", ["paper", "physical", "talos"])
@pytest.mark.parametrize("n", [2, 3, 7])
def test_a_batch_on_several_threads_is_scored_as_on_one_to_the_bit(problems, name, n):
    """Every output column of a batch split into n chunks on n threads (chunk edges inside
    the batch, uneven chunks) equals the batch scored on one thread exactly."""
    layout, model, args = _call(problems[name], 0.6, 45, seed=n)
    one = np.full((45, layout.N_OUT), -7.0)
    many = np.full((45, layout.N_OUT), -7.0)
    with kernels.limit_threads(1):
        kernels.scorer(model)(*args, one)
    seen = set()
    original = kernels.in_chunks

    def spy(call, k, min_chunk):
        def recorded(lo, hi):
            seen.add((lo, hi, threading.get_ident()))
            call(lo, hi)

        original(recorded, k, 1)  # chunks of any size: n of them

    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(kernels.ENV_THREADS, str(n))
        mp.setattr(kernels, "in_chunks", spy)
        mp.setattr(layout, "MIN_CHUNK", 1)  # (a batch this small is otherwise one call)
        kernels.scorer(model)(*args, many)
    assert len(seen) == n and len({t for _, _, t in seen}) == n  # n chunks, n threads
    assert sorted((lo, hi) for lo, hi, _ in seen)[0][0] == 0
    np.testing.assert_array_equal(one, many)


@needs_numba
@pytest.mark.parametrize("name", ["paper", "physical"])
def test_the_compiled_loop_runs_without_the_gil(problems, name):
    """While one thread is inside the compiled loop (one chunk, 0.1 s or more), another runs
    Python throughout: had the loop held the GIL, it could not, and its longest pause would
    be most of the loop's time (here 83 %, against 0.5 % without the GIL)."""
    layout, model, args = _call(problems[name], 0.6, 8, seed=3)
    score = kernels.scorer(model)
    out = np.empty((8, layout.N_OUT))
    score(*args, out)  # compiled or loaded before the timing
    k, span = 8, 0.0
    while span < 0.1:  # a batch long enough (the machine's speed varies)
        k *= 2
        layout, model, args = _call(problems[name], 0.6, k, seed=3)
        out = np.empty((k, layout.N_OUT))
        t0 = time.perf_counter()
        with kernels.limit_threads(1):
            score(*args, out)
        span = time.perf_counter() - t0
    inside = {}

    def worker():
        with kernels.limit_threads(1):
            inside["start"] = time.perf_counter()
            score(*args, out)
            inside["end"] = time.perf_counter()

    t = threading.Thread(target=worker)
    ticks = []
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
    t.join()
    start, end = inside["start"], inside["end"]
    pauses = np.diff([start, *(x for x in ticks if start < x < end), end])
    assert pauses.max() < 0.5 * (end - start), (pauses.max(), end - start)


def test_chunks_cover_the_batch_once_with_at_least_min_chunk_each(monkeypatch):
    monkeypatch.setenv(kernels.ENV_THREADS, "4")
    for k, min_chunk, n in ((100, 16, 4), (40, 16, 2), (15, 16, 1), (3, 1, 3), (0, 2, 1)):
        got = []
        lock = threading.Lock()

        def call(lo, hi, got=got, lock=lock):
            with lock:
                got.append((lo, hi))

        kernels.in_chunks(call, k, min_chunk)
        got.sort()
        assert len(got) == n
        assert got[0][0] == 0 and got[-1][1] == k
        assert all(a[1] == b[0] for a, b in itertools.pairwise(got))
        assert n == 1 or min(hi - lo for lo, hi in got) >= min_chunk


def test_an_error_in_a_chunk_is_raised_once_every_chunk_has_ended(monkeypatch):
    monkeypatch.setenv(kernels.ENV_THREADS, "3")
    ended = []

    def call(lo, hi):
        time.sleep(0.05 if lo else 0.0)
        ended.append(lo)
        if lo == 0:
            raise RuntimeError("first chunk")

    with pytest.raises(RuntimeError, match="first chunk"):
        kernels.in_chunks(call, 30, 1)
    assert sorted(ended) == [0, 10, 20]


def test_the_thread_count_comes_from_the_block_the_variable_omp_or_the_cores(monkeypatch):
    monkeypatch.delenv(kernels.ENV_THREADS, raising=False)
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    assert kernels.threads() >= 1
    monkeypatch.setenv("OMP_NUM_THREADS", "3,2")
    assert kernels.threads() == 3
    monkeypatch.setenv(kernels.ENV_THREADS, "5")
    assert kernels.threads() == 5
    with kernels.limit_threads(2):
        assert kernels.threads() == 2
        with kernels.limit_threads(4):  # nested: never more than the block around
            assert kernels.threads() == 2
        with kernels.limit_threads(1):
            assert kernels.threads() == 1
        assert kernels.threads() == 2
    assert kernels.threads() == 5
    seen = []
    with kernels.limit_threads(1):  # per thread: another thread is not limited
        t = threading.Thread(target=lambda: seen.append(kernels.threads()))
        t.start()
        t.join()
    assert seen == [5]


@pytest.mark.parametrize("value", ["0", "-2", "two", "1.5"])
def test_a_bad_thread_count_is_refused_naming_the_variable(monkeypatch, value):
    monkeypatch.setenv(kernels.ENV_THREADS, value)
    with pytest.raises(UsageError, match=rf"{kernels.ENV_THREADS}=.*whole number"):
        kernels.threads()
    with pytest.raises(ValueError, match="whole number"):
        with kernels.limit_threads(0):
            pass


class _ThreadsJob:
    """A job that reports the kernels' thread count where it runs."""

    problem_key = "p"

    def run(self, problem):
        return kernels.threads()


def test_jobs_on_a_pool_score_on_one_thread(monkeypatch):
    """A pool's workers each take a core: its jobs score on one thread each (in this
    process, without an executor, they get every thread)."""
    from gaitplan.search.runner import make_executor, run_jobs, stop_executor

    monkeypatch.setenv(kernels.ENV_THREADS, "4")
    problem = Problem(options=ModelOptions(model="paper"))
    assert run_jobs([_ThreadsJob()], {"p": problem}, executor=None) == [4]
    for kind in ("threads", "processes"):
        executor = make_executor(kind, 2, problems=[problem])
        try:
            assert run_jobs([_ThreadsJob(), _ThreadsJob()], {"p": problem}, executor) == [1, 1]
        finally:
            stop_executor(executor)
