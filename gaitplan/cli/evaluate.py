"""``gaitplan evaluate``: one gait, its energy and constraints."""

from __future__ import annotations

import argparse

from gaitplan.cli.common import (
    add_model_arguments,
    add_output_arguments,
    add_speed_argument,
    check_outputs,
    emit_json,
    problem_from_args,
)
from gaitplan.cli.types import positive_float


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="energy (MSR) and constraints of one gait",
        description="Evaluate one gait: the COM/ZMP pattern, both legs' joint angles, speeds "
        "and torques, the 12 motors' energy and the mechanical specific resistance "
        "J = E / (m g S), and the four constraints (GC, SC, FFL, YML).",
    )
    add_speed_argument(p)
    p.add_argument(
        "--step-length", type=positive_float, required=True, metavar="S", help="step length [m]"
    )
    p.add_argument(
        "--com-height", type=positive_float, required=True, metavar="Z", help="COM height z_c [m]"
    )
    add_model_arguments(p)
    add_output_arguments(p, "the step")
    p.set_defaults(handler=_run_evaluate)


def _run_evaluate(args: argparse.Namespace) -> int:
    check_outputs(args.save, args.csv)
    problem = problem_from_args(args)
    problem.check_com_height(args.com_height)
    result = problem.evaluate(args.speed, args.step_length, args.com_height)
    if args.save:
        result.save(args.save)
    if args.csv:
        result.to_csv(args.csv)
    if args.json:
        emit_json(result.summary())
    else:
        print(_format_result(result))
    return 0


def _format_result(r) -> str:
    lines = [
        f"robot {r.robot_name}, method {r.options.method}, eta {r.eta:g}",
        f"V = {r.speed:g} m/s, S = {r.step_length:g} m, z_c = {r.com_height:g} m, "
        f"T = {r.period:.4f} s",
        f"MSR J = {r.msr:.6g}   E = {r.energy_J:.6g} J per step   "
        f"{'feasible' if r.feasible else 'INFEASIBLE'}",
    ]
    for name, c in r.constraints.items():
        lines.append(
            f"  {name:9s} {'ok ' if c.ok else 'VIOLATED'} worst {c.worst:.6g} "
            f"(limit {c.limit:.6g}) at t = {c.time:+.4f} s"
        )
    return "\n".join(lines)
