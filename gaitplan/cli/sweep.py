"""``gaitplan sweep``: optimise a grid of robot designs x speeds x eta, resumably."""

from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path

from gaitplan.cli.types import positive_float, positive_int
from gaitplan.exceptions import DesignError


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    from gaitplan.sweeps.executors import CONNECT_TIMEOUT, EXECUTORS

    p = subparsers.add_parser(
        "sweep",
        help="optimise every design of a design file (designs x speeds x eta), resumably",
        description="Optimise (S, z_c) for every row of a design file's grid, robot designs x "
        "speeds x eta, on a local process pool or Dask. Rows are stored in DIR/sweep.sqlite as "
        "they finish: the same command again skips what is done, a changed design file computes "
        "only the new rows. Writes DIR/sweep.csv, a summary table and plots at the end.",
    )
    p.add_argument("design", metavar="DESIGN.toml", help="the design file (see docs/model.md)")
    p.add_argument(
        "--out", metavar="DIR", help="output folder (default: results/<design file name>)"
    )
    p.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="processes",
        help="local process pool (default) or Dask distributed",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="Dask scheduler to use (tcp://HOST:8786); default: a LocalCluster on 127.0.0.1",
    )
    p.add_argument(
        "--workers",
        type=positive_int,
        metavar="N",
        help="local worker processes (default: the cores; 1 runs in this process)",
    )
    p.add_argument(
        "--batch",
        type=positive_int,
        metavar="N",
        help="rows per Dask task (default: about 4 tasks a worker, at most 16 rows)",
    )
    p.add_argument(
        "--timeout",
        type=positive_float,
        default=CONNECT_TIMEOUT,
        metavar="S",
        help=f"seconds to wait for the Dask scheduler (default {CONNECT_TIMEOUT:g})",
    )
    p.add_argument("--no-plots", dest="plots", action="store_false", help="skip the plots")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(handler=_run_sweep)


def _run_sweep(args: argparse.Namespace) -> int:
    from gaitplan.interrupts import exit_status, signals_raise
    from gaitplan.sweeps.design import load_design
    from gaitplan.sweeps.executors import dask_executor, process_pool
    from gaitplan.sweeps.summary import format_summary, summarize
    from gaitplan.sweeps.sweep import run_sweep

    if args.scheduler is not None and args.executor != "dask":
        raise DesignError("--scheduler", "needs --executor dask")
    if args.scheduler is not None and args.workers is not None:
        raise DesignError("--workers", "sizes a local pool or LocalCluster, not --scheduler")
    design = load_design(args.design)
    out = Path(args.out) if args.out else Path("results") / Path(args.design).stem
    if args.executor == "dask":
        factory = functools.partial(dask_executor, args.scheduler, args.workers, args.timeout)
    else:
        factory = functools.partial(process_pool, args.workers)
    try:
        with signals_raise():
            result = run_sweep(
                design, out, factory, batch=args.batch, progress=not args.quiet, plots=args.plots
            )
    except KeyboardInterrupt as exc:
        print(
            f"gaitplan: interrupted ({str(exc) or 'SIGINT'}); every finished row is in "
            f"{out / 'sweep.sqlite'}: run the same command again to resume",
            file=sys.stderr,
        )
        return exit_status(exc)
    print(format_summary(summarize(design, result.rows)))
    print(
        f"{result.total} rows ({result.skipped} already done, {result.computed} computed "
        f"in {result.seconds:.1f} s): {', '.join(str(f) for f in result.files)}"
    )
    return 0
