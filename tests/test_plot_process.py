"""The main job's plot process and the light imports that let it start first."""

from __future__ import annotations

import subprocess
import sys

import pytest

_LIGHT = """
import sys
import gaitplan, gaitplan.cli.run, gaitplan.viz.drawing, gaitplan.workers
light = not any(m in sys.modules for m in ("numpy", "pinocchio", "scipy"))
import gaitplan.search.results, gaitplan.viz.plots
lean = not any(m in sys.modules for m in ("pinocchio", "scipy", "gaitplan.scoring.problem"))
from gaitplan.scoring.problem import Problem
same = gaitplan.Problem is Problem
resolved = all(getattr(gaitplan, name) is not None for name in gaitplan.__all__)
listed = set(gaitplan.__all__) <= set(dir(gaitplan))
try:
    gaitplan.no_such_name
    unknown = False
except AttributeError as exc:
    unknown = "no_such_name" in str(exc)
print(light, lean, same, resolved, listed, unknown)
"""


def test_gaitplan_imports_its_exports_on_first_use():
    """``import gaitplan`` and the command line's modules load neither numpy nor Pinocchio
    (the main job forks its plot process before they do); the results and the plotting need
    no scoring pipeline; every export resolves, to the object of its own module, and is
    listed by dir(); an unknown name is an AttributeError that names it."""
    out = subprocess.run([sys.executable, "-c", _LIGHT], capture_output=True, text=True,
                         check=True, timeout=120).stdout.split()  # fmt: skip
    assert out == ["True"] * 6


_DRAW = """
import sys

def heavy_modules():  # run in the plot process
    prefixes = ("pinocchio", "scipy", "numba", "gaitplan.scoring", "gaitplan.robot",
                "gaitplan.model", "gaitplan.search.optimizer", "gaitplan.search.main_job")
    return sorted(m for m in sys.modules if m.startswith(prefixes))

from gaitplan.viz import drawing
pool = drawing.start()  # forked before this process loads anything heavy

from dataclasses import replace
from pathlib import Path
from gaitplan import Problem, optimize
from gaitplan.search.main_job import _bare
from gaitplan.viz.plots import cut_styles, plot_feasibility, plot_sweep

out = Path(sys.argv[1])
optimum = optimize(Problem(), 0.4, grid_shape=(10, 8))
grid = optimum.grid
assert grid.constraints
# As the main job sends them: the map without its constraints, their styles made here.
pool.submit(drawing.draw, "fig5", out / "fig5_process.png", replace(grid, constraints=()),
            _bare(optimum), cut_styles(grid)).result()
pool.submit(drawing.draw, "fig6", out / "fig6_process.png", [_bare(optimum)]).result()
print(" ".join(pool.submit(heavy_modules).result()) or "none")
plot_feasibility(grid, out / "fig5_here.png", optimum)
plot_sweep([optimum], out / "fig6_here.png")
pool.shutdown()
"""


def test_the_plot_process_draws_the_figures_without_the_scoring_pipeline(tmp_path):
    """The plot process, started before its parent imports the scoring pipeline, draws Figs. 5
    and 6 from what the main job sends it without importing that pipeline (nor Pinocchio,
    SciPy or numba), and they are the same to the pixel as the figures drawn from the full
    map (its constraints' own styles) in the parent."""
    from matplotlib.image import imread

    out = subprocess.run([sys.executable, "-c", _DRAW, str(tmp_path)], capture_output=True,
                         text=True, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["none"]
    for fig in ("fig5", "fig6"):
        drawn, here = (imread(tmp_path / f"{fig}_{where}.png") for where in ("process", "here"))
        assert drawn.shape == here.shape and (drawn == here).all(), fig


@pytest.mark.parametrize("argv", [["--no-plots"], ["--workers", "1"]])
def test_run_main_ends_the_plot_process_a_run_does_not_draw_in(capsys, tmp_path, argv):
    """run_main forks its plot process first; a run that draws in none (no plots, or one
    worker: no pool) kills it before the sweep, and none outlives the run."""
    import multiprocessing

    from gaitplan.cli.run import run_main
    from gaitplan.search import main_job

    seen = []
    original = main_job.run_speed_sweep

    def spy(*args, **kwargs):
        seen.append(kwargs.get("plot_process"))
        seen.append(len(multiprocessing.active_children()))
        return original(*args, **kwargs)

    main_job.run_speed_sweep = spy
    try:
        code = run_main(["--speeds", "0.4", "--out", str(tmp_path / "r"), "--quiet",
                         "--model", "paper", *argv])  # fmt: skip
    finally:
        main_job.run_speed_sweep = original
    assert code == 0, capsys.readouterr().err
    assert seen[0] is None
    if argv == ["--workers", "1"]:
        assert seen[1] == 0  # nothing else forked: the plot process is already gone
    assert multiprocessing.active_children() == []


def test_run_main_help_leaves_no_plot_process(capsys):
    import multiprocessing

    from gaitplan.cli.run import run_main

    for _ in range(10):
        with pytest.raises(SystemExit) as exc:
            run_main(["--help"])
        assert exc.value.code == 0 and "--speeds" in capsys.readouterr().out
        assert multiprocessing.active_children() == []


def test_a_terminated_pool_leaves_no_child_listed():
    """terminate() kills a busy worker and returns once it is reaped and no longer listed
    as a child, by its own join or by the pool's manager thread, which reaps it too (a race
    that left it listed about one time in thirty)."""
    import multiprocessing
    import time

    from gaitplan.workers import WorkerPool

    for _ in range(60):
        pool = WorkerPool(1)
        pool.submit(time.sleep, 10)
        pool.terminate()
        assert multiprocessing.active_children() == []


_BLAS = """
import os, sys
from gaitplan.cli.run import run_main
try:
    run_main(["--speeds", "-1"])  # refused by the parser: the job's set-up only
except SystemExit as exc:
    code = exc.code
from threadpoolctl import threadpool_info
threads = sorted({p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"})
print(code, os.environ.get("OPENBLAS_NUM_THREADS"), threads)
"""


@pytest.mark.parametrize("user", [None, "OMP_NUM_THREADS"])
def test_the_main_job_runs_blas_on_one_thread_unless_told_otherwise(user):
    """The main job (numpy not yet imported) runs BLAS on one thread a process, where the
    user sets no BLAS thread count; one the user sets is left alone."""
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS",
           "MKL_NUM_THREADS", "OMP_NUM_THREADS")}  # fmt: skip
    if user:
        env[user] = "2"
    out = subprocess.run([sys.executable, "-c", _BLAS], capture_output=True, text=True,
                         env=env, timeout=120)  # fmt: skip
    code, variable, threads = out.stdout.strip().split(maxsplit=2)
    assert code == "2", out.stderr
    if user:
        assert variable == "None" and threads == "[2]"
    else:
        assert variable == "1" and threads == "[1]"


def test_a_main_job_that_can_fork_no_plot_process_draws_its_plots_itself(capsys, tmp_path):
    """Where no plot process can be had (fork refused, EAGAIN), the main job still runs, and
    draws both figures in its own process after the sweep (whole PNGs, in the manifest)."""
    import json

    from gaitplan.cli.run import run_main
    from gaitplan.viz import drawing

    def refused():
        raise BlockingIOError(11, "Resource temporarily unavailable")

    original = drawing.start
    drawing.start = refused
    try:
        code = run_main(["--speeds", "0.4", "--out", str(tmp_path / "r"), "--quiet",
                         "--model", "paper", "--workers", "2"])  # fmt: skip
    finally:
        drawing.start = original
    assert code == 0, capsys.readouterr().err
    files = json.loads((tmp_path / "r" / "manifest.json").read_text())["files"]
    for name in ("fig5_feasibility_V0.40.png", "fig6_optimum_vs_speed.png"):
        data = (tmp_path / "r" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and name in files


def test_ctrl_c_while_the_main_job_imports_is_one_line_and_130(capsys, monkeypatch):
    """Ctrl-C while the main job's parser loads its imports (the plot process already
    forked) ends the job as Ctrl-C does later: one line on stderr, no traceback, exit status
    130, and no child process left."""
    import multiprocessing

    from gaitplan.cli import run

    def interrupted_import(parser):
        raise KeyboardInterrupt

    monkeypatch.setattr(run, "configure_run_parser", interrupted_import)
    assert run.run_main(["--speeds", "0.4"]) == 130
    assert capsys.readouterr().err == "run_opt.py: interrupted (SIGINT)\n"
    assert multiprocessing.active_children() == []


#: In a child of the test below: the subprocesses this process started (audit hook).
SPAWNED: list = []


def _pdeathsig_and_spawned() -> tuple[int, list]:
    import ctypes

    sig = ctypes.c_int()
    ctypes.CDLL(None).prctl(2, ctypes.byref(sig), 0, 0, 0)  # PR_GET_PDEATHSIG
    return sig.value, list(SPAWNED)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl is Linux's")
def test_a_pools_worker_is_killed_with_its_parent_and_runs_no_ldconfig():
    """A WorkerPool's worker asks the kernel for SIGKILL when its parent dies (prctl), from
    the process's own libc symbols: no subprocess in its start (ctypes.util.find_library
    runs ldconfig)."""
    import signal
    from pathlib import Path

    code = (
        "import sys\n"
        "sys.path.insert(0, sys.argv[1])\n"
        "import test_plot_process as t\n"
        "from gaitplan.workers import WorkerPool\n"
        "sys.addaudithook(lambda e, a: t.SPAWNED.append(a) if e == 'subprocess.Popen' else None)\n"
        "pool = WorkerPool(1)\n"
        "sig, spawned = pool.submit(t._pdeathsig_and_spawned).result()\n"
        "print(sig, spawned == [], spawned)\n"
        "pool.terminate()\n"
    )
    p = subprocess.run([sys.executable, "-c", code, str(Path(__file__).parent)],
                       capture_output=True, text=True, timeout=60)  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert p.stdout.split()[:2] == [str(int(signal.SIGKILL)), "True"], p.stdout
