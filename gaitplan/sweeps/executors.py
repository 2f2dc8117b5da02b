"""Where a sweep's tasks run: this process, a local process pool, or Dask distributed.

Each factory is a context manager giving an executor for
:func:`gaitplan.search.runner.run_jobs` (None for this process) and the number
of workers behind it:

* :func:`process_pool` (the default): the runner's
  :class:`~gaitplan.search.runner.ProblemPool`, whose workers receive the
  sweep's context once, at start, ignore SIGINT (the parent handles it) and
  end with their parent; on an error or Ctrl-C they are killed at once;
* :func:`dask_executor`: ``distributed.Client.get_executor()`` on a scheduler
  (``tcp://HOST:8786``) or on a ``distributed.LocalCluster`` started on
  127.0.0.1. The code that starts a LocalCluster must run from a real file
  under ``if __name__ == "__main__":`` (its workers are spawned).

Dask is optional (``pip install 'gaitplan[dask]'``); without it the Dask
executor fails with an error naming that command.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
from collections.abc import Iterable, Iterator
from concurrent.futures import Executor

from gaitplan.exceptions import ClusterError

EXECUTORS = ("processes", "dask")
#: Seconds to wait for a Dask scheduler to answer.
CONNECT_TIMEOUT = 10.0
#: A scheduler address: [protocol://]host:port (the host a name, IPv4 or [IPv6]).
_ADDRESS = re.compile(r"^(?:[a-z]+://)?(?:\[[0-9a-fA-F:]+\]|[^\s:/\[\]]+):\d{1,5}$")
DASK_INSTALL = "pip install 'gaitplan[dask]'  (or: pip install 'dask[distributed]')"


def default_workers() -> int:
    """The number of cores of this machine."""
    return os.cpu_count() or 1


@contextlib.contextmanager
def process_pool(
    workers: int | None = None, problems: Iterable[object] = ()
) -> Iterator[tuple[Executor | None, int]]:
    """A local process pool of ``workers`` (default: the cores) holding ``problems``;
    None (this process) for 1 worker."""
    from gaitplan.search.runner import make_executor, stop_executor

    n = default_workers() if workers is None else int(workers)
    executor = make_executor("processes", n, problems=problems)
    ok = False
    try:
        yield executor, n
        ok = True
    finally:
        stop_executor(executor, interrupted=not ok)


def _distributed():
    try:
        import distributed
    except ImportError:
        raise ClusterError(
            "dask", f"the Dask executor needs dask[distributed]: {DASK_INSTALL}"
        ) from None
    return distributed


@contextlib.contextmanager
def dask_executor(
    scheduler: str | None = None,
    workers: int | None = None,
    timeout: float = CONNECT_TIMEOUT,
    problems: Iterable[object] = (),
) -> Iterator[tuple[Executor, int]]:
    """A Dask distributed executor and its number of worker threads.

    Args:
        scheduler: Address of a running scheduler (``tcp://HOST:8786``); None
            starts a LocalCluster of ``workers`` single-threaded worker processes
            on 127.0.0.1 (default: the cores), closed on exit.
        workers: LocalCluster size (not with ``scheduler``).
        timeout: Seconds to wait for the scheduler to answer [s].
        problems: Unused (the runner sends each problem with the chunks that need it,
            once per chunk, and a worker unpickles it once); for a uniform signature.

    Raises:
        ClusterError: dask is not installed, or no scheduler answered in time.
    """
    distributed = _distributed()
    logging.getLogger("distributed").setLevel(logging.ERROR)
    cluster = None
    if scheduler is not None:
        if not _ADDRESS.match(scheduler):
            raise ClusterError(scheduler, "not a scheduler address: give tcp://HOST:PORT")
        try:
            client = distributed.Client(scheduler, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ClusterError(
                scheduler, f"no Dask scheduler answered within {timeout:g} s ({reason})"
            ) from None
    else:
        n = default_workers() if workers is None else int(workers)
        cluster = distributed.LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
        client = distributed.Client(cluster, set_as_default=False)
    try:
        n_threads = sum(client.nthreads().values())
        # pure=False: every submission runs (Dask's default keys a task by its function and
        # arguments, so a task submitted again while its result is still held on the cluster
        # would return that result: a timed rerun measured nothing)
        yield client.get_executor(pure=False), max(1, n_threads)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def lost_worker_errors() -> tuple[type[BaseException], ...]:
    """Exceptions a future raises when its worker died (the task may be resubmitted)."""
    from concurrent.futures.process import BrokenProcessPool

    errors: list[type[BaseException]] = [BrokenProcessPool]
    try:
        from distributed import KilledWorker
    except ImportError:
        pass
    else:
        errors.append(KilledWorker)
    return tuple(errors)
