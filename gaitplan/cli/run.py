"""``gaitplan run`` and ``scripts/run_opt.py``: the main job."""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence

from gaitplan.cli.common import (
    Parser,
    add_bounds_arguments,
    add_model_arguments,
    bounds_from_args,
    dispatch,
    emit_json,
    interrupted,
    problem_from_args,
)
from gaitplan.cli.types import positive_int, speed_list


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("run", help=_RUN_HELP, description=_RUN_DESCRIPTION)
    configure_run_parser(p)


_RUN_HELP = "the main job: optimal gait at every speed, table, trajectories and plots"


_RUN_DESCRIPTION = (
    "Optimise (S, z_c) at each speed (default 0.1 to 2.0 m/s by 0.1), print the table and "
    "write it (CSV, JSON), the optimal step of each speed (.npz) and the plots of the "
    "paper's Figs. 5 and 6 to the output folder."
)


def configure_run_parser(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The main job's options (``gaitplan run`` and ``scripts/run_opt.py``)."""
    from gaitplan.search.main_job import default_speeds

    p.add_argument(
        "--speeds",
        type=speed_list,
        default=default_speeds(),
        metavar="LIST",
        help="speeds [m/s]: 0.4, 0.2,0.4,1.0 or START:STOP:STEP (default 0.1:2.0:0.1)",
    )
    p.add_argument(
        "--out", default="results", metavar="DIR", help="output folder (default results)"
    )
    p.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        metavar="N",
        help="worker processes (default: the number of cores)",
    )
    p.add_argument("--no-plots", dest="plots", action="store_false", help="skip the PNG plots")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the table as JSON on stdout")
    add_model_arguments(p)
    add_bounds_arguments(p)
    p.set_defaults(handler=_run_run)
    return p


#: How much lower the main job's sweep workers run than its plot process (os.nice).
SWEEP_NICE = 10

#: The variables that set BLAS's threads; where none is set, the main job sets the first
#: two to 1 (:func:`run_main`).
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


def run_main(argv: Sequence[str] | None = None, prog: str = "run_opt.py") -> int:
    """The main job as a program of its own (``python scripts/run_opt.py``).

    Its plot process is forked first (:func:`gaitplan.viz.drawing.start`), before the
    parser's imports load numpy and Pinocchio: it imports matplotlib on the core this
    process leaves idle while importing, instead of during the sweep. It is killed as soon
    as the job turns out not to need it (``--no-plots``, one worker, ``--help``, an error).

    Where numpy is not imported yet and no variable of :data:`BLAS_THREAD_VARIABLES` is
    set, BLAS runs on one thread in each of the job's processes: their arrays are small
    and the processes one a core, so a BLAS thread pool only spins (about 0.2 s of CPU of
    the main process's imports here), on the cores the other processes need.
    """
    import sys

    from gaitplan.viz import drawing

    if "numpy" not in sys.modules and not any(v in os.environ for v in BLAS_THREAD_VARIABLES):
        for name in BLAS_THREAD_VARIABLES[:2]:
            os.environ[name] = "1"
    try:
        plot_process = drawing.start()
    except OSError:  # no process to be had now (EAGAIN): the sweep starts one if it can
        plot_process = None
    try:
        try:
            parser = configure_run_parser(Parser(prog=prog, description=_RUN_DESCRIPTION))
        except KeyboardInterrupt as exc:  # Ctrl-C while the parser's imports load
            return interrupted(prog, exc)
        parser.set_defaults(plot_process=plot_process)
        return dispatch(parser, argv)
    finally:
        if plot_process is not None:
            plot_process.terminate()


def _run_run(args: argparse.Namespace) -> int:
    import shlex
    import sys

    from gaitplan.interrupts import signals_raise
    from gaitplan.result_folder import ResultFolder
    from gaitplan.search.main_job import (
        format_table,
        format_top_speed,
        run_speed_sweep,
        table_rows,
        top_speed,
    )
    from gaitplan.search.runner import make_executor, stop_executor

    workers = min(args.workers or (os.cpu_count() or 1), len(args.speeds) + 1)
    # The plot process run_main started, where this job draws in one (plots, with workers).
    plot_process = getattr(args, "plot_process", None)
    if plot_process is not None and not (args.plots and workers > 1):
        plot_process.terminate()
        plot_process = None
    # An unusable output folder is refused here, before any work, leaving nothing behind.
    with signals_raise(), ResultFolder(args.out) as folder:
        problem = problem_from_args(args)
        bounds = bounds_from_args(args, problem)
        # The sweep's workers a few levels below the plot process, which then takes a core
        # whenever it has a figure to draw: the figures are not left to the sweep's end.
        nice = SWEEP_NICE if args.plots else 0
        executor = make_executor("processes", workers, problems=[problem], nice=nice)
        ok = False
        try:
            out = run_speed_sweep(
                problem,
                args.speeds,
                args.out,
                bounds=bounds,
                executor=executor,
                progress=not args.quiet,
                plots=args.plots,
                folder=folder,
                command=shlex.join(sys.argv),
                plot_process=plot_process,
            )
            ok = True
        finally:
            stop_executor(executor, interrupted=not ok)
    top = top_speed(out.optima)
    if args.json:
        emit_json({"table": table_rows(out.optima), "top_speed": top, "out_dir": str(out.out_dir)})
    else:
        print(format_table(out.optima))
        print(format_top_speed(top))
        print(f"wrote {len(out.files)} files to {out.out_dir}/")
    return 0
