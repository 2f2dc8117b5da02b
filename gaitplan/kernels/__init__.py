"""Compiled kernels (numba) of the scoring pipeline; optional (extra ``fast``).

:func:`available` says whether numba can be imported. Where it cannot, the
scorer uses the numpy pipeline (same numbers, slower) and says so once with a
:class:`FastPathWarning`. :func:`scorer` gives a kernel's ``score_batch``: the
kernel is compiled on first use, ahead of time into an extension module that
later processes load without importing numba (:mod:`gaitplan.kernels.aot`), or,
where that build fails or ``GAITPLAN_AOT=0``, by numba's JIT with its disk cache
(``cache=True``, in ``__pycache__`` beside the module, or numba's fallback cache
folder where that is not writable). The constants of each kernel's interface are
in ``paper_layout`` and ``physical_layout``, which do not import numba;
``gaitplan.scoring.fused.compile_seconds`` tells how long the first compile or
load took in this process.

A batch is scored on several threads (:func:`threads`; the compiled loops release the
GIL): :func:`in_chunks` splits its candidates into contiguous chunks, each scored with
scratch of its own into its own rows of the output, so the results are those of one
call to the bit. Where something else already gives every core a process or a thread
(the job pools of :mod:`gaitplan.search.runner`, the design sweeps' workers),
:func:`limit_threads` holds the kernels to one thread.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import functools
import importlib
import importlib.util
import os
import queue
import threading
import warnings
from collections.abc import Callable, Iterator

from gaitplan.exceptions import UsageError


class FastPathWarning(UserWarning):
    """The compiled path is unavailable; scoring uses the (slower) numpy pipeline."""


_NOTED = False


@functools.cache
def available() -> bool:
    """True when numba can be imported (the compiled kernels can run); looked up once."""
    return importlib.util.find_spec("numba") is not None


def note_unavailable() -> None:
    """Warn once per process that numba is missing and the numpy path is used."""
    global _NOTED
    if not _NOTED:
        _NOTED = True
        warnings.warn(
            "numba is not installed: gaitplan scores with its numpy pipeline (same results, "
            "slower); `pip install 'gaitplan[fast]'` installs the compiled path",
            FastPathWarning,
            stacklevel=3,
        )


#: The models that have a kernel.
MODELS = ("paper", "physical")


@functools.cache
def scorer(model: str) -> Callable[..., None]:
    """``score_batch(*args, out)`` of ``model``'s kernel ("paper" or "physical"; the
    arguments of :func:`gaitplan.kernels.paper_layout.score_batch` or
    :func:`gaitplan.kernels.physical_layout.score_batch`): the ahead-of-time compiled loop
    where it can be had (built on this first call where it is missing), else numba's JIT.
    Needs numba (:func:`available`)."""
    from gaitplan.kernels import aot

    if model not in MODELS:
        raise ValueError(f"no kernel for model {model!r}")
    layout = importlib.import_module(f"gaitplan.kernels.{model}_layout")
    score_all = aot.entry(model)
    if score_all is None:
        score_all = importlib.import_module(f"gaitplan.kernels.{model}")._score_all
    return functools.partial(layout.score_batch, score_all)


#: Environment variable: how many threads a batch is scored on (default: the
#: ``OMP_NUM_THREADS`` convention where that is set, else every core this process may use).
ENV_THREADS = "GAITPLAN_THREADS"

_LOCAL = threading.local()  # .threads: limit_threads's value in this thread
_LANES: list = []  # this process's helper threads (none after a fork)
_LANES_LOCK = threading.Lock()


class _Lane:
    """A helper thread of its own with its own queue, so that the chunks handed to n lanes
    run on n threads at once (a thread pool's shared queue may give two to one thread)."""

    def __init__(self, number: int):
        self._tasks: queue.SimpleQueue = queue.SimpleQueue()
        name = f"gaitplan-kernel-{number}"
        threading.Thread(target=self._loop, name=name, daemon=True).start()

    def _loop(self) -> None:
        while True:
            call, future = self._tasks.get()
            if future.set_running_or_notify_cancel():
                try:
                    call()
                except BaseException as exc:  # handed to the caller
                    future.set_exception(exc)
                else:
                    future.set_result(None)

    def submit(self, call: Callable[[], None]) -> concurrent.futures.Future:
        future: concurrent.futures.Future = concurrent.futures.Future()
        self._tasks.put((call, future))
        return future


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def threads() -> int:
    """How many threads a batch is scored on: :func:`limit_threads`'s value in this thread,
    else ``GAITPLAN_THREADS``, else ``OMP_NUM_THREADS`` (its first number; the variable that
    Dask's workers and many job schedulers set to the cores a process is given), else the
    number of cores this process may run on.

    Raises:
        UsageError: ``GAITPLAN_THREADS`` is set but not a whole number >= 1.
    """
    limit = getattr(_LOCAL, "threads", None)
    if limit is not None:
        return limit
    value = os.environ.get(ENV_THREADS, "").strip()
    if value:
        if not (value.isdigit() and int(value) >= 1):
            raise UsageError(f"{ENV_THREADS}={value!r}: give a whole number of threads >= 1")
        return int(value)
    omp = os.environ.get("OMP_NUM_THREADS", "").split(",")[0].strip()
    if omp.isdigit() and int(omp) >= 1:
        return int(omp)
    return _cores()


@contextlib.contextmanager
def limit_threads(n: int) -> Iterator[None]:
    """Score batches on at most ``n`` threads in this thread while the block runs (where the
    caller's own workers already use every core)."""
    if not (isinstance(n, int) and n >= 1):
        raise ValueError(f"limit_threads: n must be a whole number >= 1, not {n!r}")
    before = getattr(_LOCAL, "threads", None)
    _LOCAL.threads = n if before is None else min(n, before)
    try:
        yield
    finally:
        _LOCAL.threads = before


def _forget_lanes() -> None:  # in a forked child: the parent's threads are not there
    global _LANES_LOCK
    _LANES.clear()
    _LANES_LOCK = threading.Lock()  # (another thread may have held it at the fork)


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_lanes)


def _lanes(n: int) -> list[_Lane]:
    with _LANES_LOCK:
        while len(_LANES) < n:
            _LANES.append(_Lane(len(_LANES) + 1))
        return _LANES[:n]


def in_chunks(call: Callable[[int, int], None], k: int, min_chunk: int) -> None:
    """``call(lo, hi)`` for contiguous chunks [lo, hi) covering range(k), of at least
    ``min_chunk`` candidates each and at most :func:`threads` of them, on that many threads
    at once (this one runs the first chunk, helper thread i the i-th after it; ``call(0, k)``
    alone where there is one chunk).
    Every chunk has ended when this returns or raises (the first chunk's error first)."""
    min_chunk = max(min_chunk, 1)
    if k < 2 * min_chunk:  # one chunk, without reading the thread count (about 10 us)
        call(0, k)
        return
    n = min(threads(), k // min_chunk)
    if n <= 1:
        call(0, k)
        return
    ends = [k * i // n for i in range(n + 1)]
    futures = [
        lane.submit(functools.partial(call, ends[i], ends[i + 1]))
        for i, lane in enumerate(_lanes(n - 1), start=1)
    ]
    try:
        call(ends[0], ends[1])
    finally:
        concurrent.futures.wait(futures)
    for f in futures:
        f.result()


def score_in_chunks(score_all, args: tuple, sizes: tuple[int, int], min_chunk: int) -> None:
    """``score_all(*args, work, iwork)`` for a kernel's loop whose arguments ``args`` hold
    the candidates' S and z_c at positions 1 and 2 and the output rows last: over
    :func:`in_chunks` of them, each chunk with scratch of ``sizes`` (floats, integers) of
    its own; a batch too small to split in one call, without the chunks' closure."""
    import numpy as np

    S, zc, out = args[1], args[2], args[-1]
    k = len(S) if hasattr(S, "__len__") else 1  # (the kernel's entry refuses a non-array)
    if k < 2 * max(min_chunk, 1):
        score_all(*args, np.zeros(sizes[0]), np.zeros(sizes[1], dtype=np.int64))
        return

    def call(lo: int, hi: int) -> None:
        work, iwork = np.zeros(sizes[0]), np.zeros(sizes[1], dtype=np.int64)
        score_all(args[0], S[lo:hi], zc[lo:hi], *args[3:-1], out[lo:hi], work, iwork)

    in_chunks(call, k, min_chunk)
