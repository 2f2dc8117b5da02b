"""``gaitplan export``: a walk of N steps at a controller rate, as CSV and .npz."""

from __future__ import annotations

import argparse
import sys

from gaitplan.cli.common import (
    add_model_arguments,
    check_sole,
    description_from_args,
    given_options,
    problem_from_args,
    refuse_beside_result,
    report_written,
    track_given,
)
from gaitplan.cli.types import positive_float, positive_int
from gaitplan.exceptions import ResultFileError, UsageError


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "export",
        help="a walk of N steps at a controller rate: DIR/walk.csv and DIR/walk.npz",
        description="Build a walk of N steps from one gait (the options of evaluate, or a "
        "saved result .npz) by the mirror symmetry of the model, resampled at the "
        "controller rate, and write DIR/walk.csv (the step CSV's columns, the physical "
        "model's included) and DIR/walk.npz (the same arrays and q_full, the whole-body "
        "configuration in Pinocchio's order for the robot with a free-flyer root). A saved "
        "result is exported under its own problem (the settings it records).",
    )
    p.add_argument(
        "result", nargs="?", help="a saved result (.npz from evaluate --save or run_opt.py)"
    )
    p.add_argument("--speed", type=positive_float, metavar="V", help="mean forward speed [m/s]")
    p.add_argument("--step-length", type=positive_float, metavar="S", help="step length [m]")
    p.add_argument("--com-height", type=positive_float, metavar="Z", help="COM height z_c [m]")
    add_model_arguments(p)
    e = p.add_argument_group("export")
    e.add_argument(
        "--steps", type=positive_int, default=6, metavar="N", help="steps in the walk (default 6)"
    )
    e.add_argument(
        "--rate",
        type=positive_float,
        default=1000.0,
        metavar="HZ",
        help="controller rate [Hz] (default 1000)",
    )
    e.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.set_defaults(handler=_run_export)
    track_given(p)


#: Options that may go beside a saved result: the export's own, and ``--robot`` (checked
#: against the result's robot); every gait and model option is fixed by the file.
_BESIDE_RESULT = ("--steps", "--rate", "--out", "--robot")


def _run_export(args: argparse.Namespace) -> int:
    import contextlib
    from pathlib import Path

    from gaitplan.export import controller_walk
    from gaitplan.scoring.problem import EvalResult

    given = given_options(args)
    out = Path(args.out)
    gait = [("--speed", args.speed), ("--step-length", args.step_length),
            ("--com-height", args.com_height)]  # fmt: skip
    if args.result is not None:
        refuse_beside_result(args.result, given, _BESIDE_RESULT)
    elif any(value is None for _, value in gait):
        missing = [opt for opt, value in gait if value is None]
        raise UsageError(
            f"missing {', '.join(missing)}: export needs a result file (.npz) or all of "
            "--speed, --step-length and --com-height"
        )
    _check_out(out)
    if args.result is not None:
        from gaitplan.scoring.provenance import problem_from_settings

        result = EvalResult.load(args.result)
        if args.robot is not None:
            description = description_from_args(args)
            robot = description.load()
            check_sole(description, robot)
            if result.robot_name != robot.model.name:
                raise ResultFileError(
                    args.result,
                    f"was computed for robot {result.robot_name!r}, not {robot.model.name!r}",
                )
        if not result.settings:
            raise ResultFileError(
                args.result,
                "records no settings of its problem (a file of the first format): export "
                "from its gait options instead",
            )
        problem = problem_from_settings(result.settings)
    else:
        problem = problem_from_args(args)
        problem.check_com_height(args.com_height)
        result = problem.evaluate(args.speed, args.step_length, args.com_height)
    walk = controller_walk(result, problem, n_steps=args.steps, rate=args.rate)
    created = [p for p in (out, *out.parents) if not p.exists()]
    out.mkdir(parents=True, exist_ok=True)
    try:
        written = walk.write(out)
    except BaseException:  # a full disk: neither file is left, nor the folders made for them
        for folder in created:
            with contextlib.suppress(OSError):  # not empty: something else wrote there
                folder.rmdir()
        raise
    report_written(written, args)
    if not result.feasible:  # a controller would be handed a gait that breaks a limit
        why = ", ".join(result.infeasible_because())
        print(f"{args.prog}: note: the gait is infeasible ({why}); exported as asked",
              file=sys.stderr)  # fmt: skip
    return 0


def _check_out(out) -> None:
    """Refuse, before any work, an output folder that cannot be created or written."""
    import os

    existing = out.resolve()
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ResultFileError(out, f"{existing} is not a folder")
    if not os.access(existing, os.W_OK):
        raise ResultFileError(out, f"folder {existing} is not writable")
