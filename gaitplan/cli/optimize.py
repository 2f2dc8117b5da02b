"""``gaitplan optimize``: the energy-optimal (S, z_c) at one speed."""

from __future__ import annotations

import argparse

from gaitplan.cli.common import (
    add_bounds_arguments,
    add_model_arguments,
    add_output_arguments,
    add_speed_argument,
    bounds_from_args,
    check_outputs,
    emit_json,
    problem_from_args,
    report_written,
    save_outputs,
)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "optimize",
        help="the energy-optimal step length and COM height at one speed",
        description="Minimise the MSR over step length S and COM height z_c at one speed, "
        "subject to GC, SC, FFL and YML; report which constraints bind.",
    )
    add_speed_argument(p)
    add_model_arguments(p)
    add_bounds_arguments(p)
    add_output_arguments(p, "the optimal step")
    p.set_defaults(handler=_run_optimize)


def _run_optimize(args: argparse.Namespace) -> int:
    from gaitplan.search.optimizer import optimize

    check_outputs(args.save, args.csv)
    problem = problem_from_args(args)
    opt = optimize(problem, args.speed, bounds=bounds_from_args(args, problem))
    written = save_outputs(opt.result, args) if opt.result is not None else []
    if args.json:
        out = opt.summary()
        if opt.result is not None:
            out["result"] = opt.result.summary()
        emit_json(out)
    else:
        from gaitplan.search.main_job import format_table

        print(format_table([opt]))
        if not opt.feasible:
            print(opt.message)
    report_written(written, args)
    return 0
