"""``gaitplan evaluate``: one gait, its energy and constraints."""

from __future__ import annotations

import argparse

import numpy as np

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
        "and torques (under the physical model the whole body's dynamics), the 12 drives' "
        "energy and its figure of merit J = E / (m g S) (MSR: under the physical model the "
        "electrical cost of transport of the leg drives), the constraints (GC, SC, FFL, YML "
        "and the joint and actuator limits) and, per joint, the peak torque, speed, current, "
        "voltage and motor speed and the RMS current with their limits.",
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


def _label(name: str, c) -> str:
    return f"{name} ({c.symbol})" if c.symbol else name


def format_constraint(name: str, c, width: int = 15) -> str:
    """One constraint's line: name and symbol (in ``width`` characters at least), verdict,
    what the worst value is, with its unit and limit (all from the constraint;
    docs/model.md, "Constraints")."""
    label = _label(name, c)
    if not np.isfinite(c.worst):  # a motion constraint of a candidate without a motion
        return f"  {label:{width}s} not judged: no motion (the legs cannot reach)"
    u = f" {c.unit}" if c.unit and c.unit != "-" else ""
    return (
        f"  {label:{width}s} {'ok      ' if c.ok else 'VIOLATED'} {c.quantity or 'worst'} "
        f"{c.worst:.6g}{u} (limit {c.limit:.6g}{u}) at t = {c.time:+.4f} s"
    )


def _format_result(r) -> str:
    verdict = "feasible" if r.feasible else "INFEASIBLE: " + ", ".join(r.infeasible_because())
    lines = [
        f"robot {r.robot_name}, method {r.options.method}, eta {r.eta:g}",
        f"V = {r.speed:g} m/s, S = {r.step_length:g} m, z_c = {r.com_height:g} m, "
        f"T = {r.period:.4g} s",
        f"MSR J = {_number(r.msr)}   E = {_number(r.energy_J, ' J')} per step   {verdict}",
    ]
    width = max([15, *(len(_label(name, c)) for name, c in r.constraints.items())])
    lines += [format_constraint(name, c, width) for name, c in r.constraints.items()]
    if r.options.model == "physical":
        lines[2] = lines[2].replace("MSR J", "electrical cost of transport of the leg drives J")
        if np.isfinite(r.zmp_deviation):
            lines.append(f"multibody ZMP within {r.zmp_deviation * 1000:.3g} mm of the planned ZMP")
    lines += _joint_table(r)
    return "\n".join(lines)


def _number(x: float, unit: str = "") -> str:
    """``x`` to 6 digits with its unit, or "not finite" (NaN or inf: no energy computed)."""
    return f"{x:.6g}{unit}" if np.isfinite(x) else "not finite"


#: Per-joint columns of the text output: report key, heading, unit.
_COLUMNS = (
    ("peak_torque", "|tau|", "N m"),
    ("peak_speed", "|qd|", "rad/s"),
    ("peak_current", "|i|", "A"),
    ("peak_voltage", "|u|", "V"),
    ("peak_motor_speed", "|n qd|", "rad/s"),
    ("rms_current", "i_rms", "A"),
)


def _percent(margin: float) -> str:
    """A margin as a percentage: whole percents, or 3 significant digits beyond +-1e6 %."""
    pct = 100 * margin
    return f"{pct:.0f}%" if abs(pct) < 1e6 else f"{pct:.3g}%"


def _joint_table(r) -> list[str]:
    """Per joint: each peak with its limit and margin (in %), '-' where no limit is given."""
    if not r.joints:
        return []
    head = "joint                 " + "".join(f"{h + ' [' + u + ']':>22s}" for _, h, u in _COLUMNS)
    lines = ["per joint: peak (limit, margin)", head]
    for joint, row in r.joints.items():
        cells = []
        for key, _, _ in _COLUMNS:
            e = row[key]
            if e["value"] is None:
                text = "-"
            elif e["limit"] is None:
                text = f"{e['value']:10.4g} (-)"
            else:
                text = f"{e['value']:.4g} ({e['limit']:.4g}, {_percent(e['margin'])})"
            cells.append(" " + text.rjust(21))  # a space between cells, however wide
        lines.append(f"{joint:22s}" + "".join(cells))
    given = [k for k, _, _ in _COLUMNS[2:] if any(row[k]["limit"] is not None
                                                  for row in r.joints.values())]  # fmt: skip
    lines.append(
        "electrical limits from the robot's motors: " + ", ".join(given)
        if given
        else "no electrical limits: the robot's description gives no motors with limits"
    )
    return lines
