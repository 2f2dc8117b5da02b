"""Worker processes that end with their parent: the process pool under every pool of gaitplan.

Imports only the standard library, so that a program can fork its workers before it
loads numpy and the scoring pipeline (the main job's plot process,
:mod:`gaitplan.viz.drawing`). A :class:`WorkerPool`'s workers end with their parent
whatever signal the parent gets: each asks the kernel for SIGKILL when its parent dies
(``prctl(PR_SET_PDEATHSIG)``, Linux) and a watchdog thread exits when the parent's pid
changes (every platform); they ignore SIGINT, which the parent handles.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor

_PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int) -> None:
    """End this process when ``parent_pid`` ends: PR_SET_PDEATHSIG and a watchdog thread."""
    if sys.platform.startswith("linux"):
        # The process's own symbols (libc's among them): ctypes.util.find_library would run
        # `ldconfig -p` in a subprocess, a fork of this process in each worker's start.
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)

    def watch() -> None:
        while True:
            threading.Event().wait(0.5)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="gaitplan-parent-watchdog", daemon=True).start()


def _worker_init(parent_pid: int, nice: int, initializer: Callable | None, initargs: tuple):
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not a handler inherited through fork
    die_with_parent(parent_pid)
    if nice and hasattr(os, "nice"):
        os.nice(nice)
    if initializer is not None:
        initializer(*initargs)


class WorkerPool(ProcessPoolExecutor):
    """A process pool whose workers end with this process (see the module docstring).

    ``nice`` lowers the workers' scheduling priority by that much (where the platform
    has ``os.nice``); ``initializer(*initargs)`` then runs in each worker, as for
    ProcessPoolExecutor. :meth:`terminate` kills the workers at once (Ctrl-C, an
    error) instead of waiting for their running jobs.
    """

    def __init__(
        self,
        max_workers: int,
        nice: int = 0,
        initializer: Callable | None = None,
        initargs: tuple = (),
    ):
        super().__init__(
            max_workers=max_workers,
            initializer=_worker_init,
            initargs=(os.getpid(), int(nice), initializer, tuple(initargs)),
        )

    def terminate(self) -> None:
        """Kill the workers and shut the pool down without waiting for running jobs."""
        processes = list((getattr(self, "_processes", None) or {}).values())
        # The pool's manager thread reaps the workers too, and a worker it reaps stays
        # listed as a child (multiprocessing.active_children()) until it has joined them:
        # wait for it (shutdown forgets it).
        manager = getattr(self, "_executor_manager_thread", None)
        self.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            if proc.is_alive():
                proc.kill()
        for proc in processes:
            proc.join(timeout=5)
        if manager is not None:
            manager.join(timeout=5)
