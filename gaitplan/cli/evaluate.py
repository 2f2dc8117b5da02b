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
    report_written,
    save_outputs,
)
from gaitplan.cli.types import positive_float


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="energy (MSR) and constraints of one gait",
        description="Evaluate one gait: the COM/ZMP pattern, both legs' joint angles, speeds "
        "and torques, the 12 motors' energy and the mechanical specific resistance "
        "J = E / (m g S), and the constraints (GC, SC, FFL, YML).",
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
    written = save_outputs(result, args)
    if args.json:
        emit_json(result.summary())
    else:
        print(_format_result(result))
    report_written(written, args)
    return 0


def format_constraint(name: str, c) -> str:
    """One constraint's line: name and symbol, verdict, what the worst value is, with its
    unit and limit (all from the constraint; docs/model.md, "Constraints")."""
    label = f"{name} ({c.symbol})" if c.symbol else name
    u = f" {c.unit}" if c.unit and c.unit != "-" else ""
    return (
        f"  {label:15s} {'ok      ' if c.ok else 'VIOLATED'} {c.quantity or 'worst'} "
        f"{c.worst:.6g}{u} (limit {c.limit:.6g}{u}) at t = {c.time:+.4f} s"
    )


def _format_result(r) -> str:
    verdict = "feasible" if r.feasible else "INFEASIBLE: " + ", ".join(r.infeasible_because())
    lines = [
        f"robot {r.robot_name}, method {r.options.method}, eta {r.eta:g}",
        f"V = {r.speed:g} m/s, S = {r.step_length:g} m, z_c = {r.com_height:g} m, "
        f"T = {r.period:.4g} s",
        f"MSR J = {r.msr:.6g}   E = {r.energy_J:.6g} J per step   {verdict}",
    ]
    lines += [format_constraint(name, c) for name, c in r.constraints.items()]
    return "\n".join(lines)
