"""The ``gaitplan`` command line.

Each subcommand is one ``_add_<name>_parser(subparsers)`` function that builds
its parser and sets ``handler`` to a function ``(args) -> int``; adding a
subcommand is adding one such function to :data:`_SUBCOMMANDS`. Argument types
(:func:`positive_float`, ...) reject bad values before any work starts; a
:class:`~gaitplan.exceptions.GaitplanError` raised later becomes one line on
stderr, ``gaitplan: error: ...``, and exit status 2.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence

from gaitplan.exceptions import GaitplanError

EXIT_ERROR = 2


# -- argument types ----------------------------------------------------------------


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = _number(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return value


def non_negative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    value = _number(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value


def fraction(text: str) -> float:
    """argparse type: a number in [0, 1)."""
    value = _number(text)
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be in [0, 1)")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 1")
    return value


# -- subcommands -----------------------------------------------------------------------


def _add_urdf_parser(subparsers: argparse._SubParsersAction) -> None:
    from gaitplan.model.params import BipedParams

    d = BipedParams()
    p = subparsers.add_parser(
        "urdf",
        help="write the paper's biped (or a variant) as a URDF",
        description="Generate the URDF of the paper's 12-DOF biped (table 1), with other "
        "lengths or mass if asked. Lengths in metres, mass in kilograms.",
    )
    for name, kind, help_ in (
        ("thigh", positive_float, "hip-knee length l_thigh [m]"),
        ("shank", positive_float, "knee-ankle length l_shank [m]"),
        ("body_offset", positive_float, "hip joints to trunk COM, vertical, l_body [m]"),
        ("ankle_offset", positive_float, "sole to ankle joint, vertical, l_ankle [m]"),
        ("hip_width", non_negative_float, "distance between the hip joints l_hip [m]"),
        ("sole_length", positive_float, "sole length 2a [m]"),
        ("sole_width", positive_float, "sole width 2b [m]"),
        ("mass", positive_float, "total mass, lumped at the trunk COM [kg]"),
    ):
        p.add_argument(
            "--" + name.replace("_", "-"),
            type=kind,
            default=getattr(d, name),
            metavar="X",
            help=f"{help_} (default {getattr(d, name):g})",
        )
    p.add_argument("-o", "--output", metavar="FILE", help="output file (default: stdout)")
    p.set_defaults(handler=_run_urdf)


def _run_urdf(args: argparse.Namespace) -> int:
    from gaitplan.model.params import BipedParams
    from gaitplan.robot.urdf import paper_biped_urdf, write_urdf

    params = BipedParams(
        thigh=args.thigh,
        shank=args.shank,
        body_offset=args.body_offset,
        ankle_offset=args.ankle_offset,
        hip_width=args.hip_width,
        sole_length=args.sole_length,
        sole_width=args.sole_width,
        mass=args.mass,
    )
    if args.output is None or args.output == "-":
        sys.stdout.write(paper_biped_urdf(params))
    else:
        write_urdf(params, args.output)
    return 0


def open_interval_fraction(text: str) -> float:
    """argparse type: a number in (0, 1)."""
    value = _number(text)
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be in (0, 1)")
    return value


def speed_list(text: str) -> list[float]:
    """argparse type: speeds [m/s] as "0.4", "0.2,0.4,1.0" or a range "START:STOP:STEP"."""
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if step <= 0 or stop < start:
                raise ValueError
            n = math.floor((stop - start) / step + 1e-9) + 1
            values = [round(start + i * step, 10) for i in range(n)]
        else:
            values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a speed list (e.g. 0.4 or 0.2,0.4 or 0.1:2.0:0.1)"
        ) from None
    if not values or any(not math.isfinite(v) or v <= 0 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: every speed must be > 0")
    return values


# -- the model options shared by evaluate, optimize and run ---------------------------


def add_model_arguments(p: argparse.ArgumentParser) -> None:
    """Options that choose the pattern, the model readings and the limits."""
    from gaitplan.model.methods import METHODS
    from gaitplan.model.params import FootParams, Limits, MotorParams
    from gaitplan.scoring.problem import COEFFICIENTS, FORCE_CONVENTIONS, KINEMATICS

    foot, lim, mot = FootParams(), Limits(), MotorParams()
    g = p.add_argument_group("pattern and model")
    g.add_argument(
        "--robot",
        default=None,
        metavar="NAME|FILE.toml",
        help="the biped: a built-in name (see 'gaitplan robots') or a TOML description "
        "(default: the paper's)",
    )
    g.add_argument(
        "--eta",
        type=fraction,
        default=foot.eta,
        metavar="E",
        help=f"ZMP allowance factor in [0, 1) (default {foot.eta:g})",
    )
    g.add_argument(
        "--method",
        choices=tuple(METHODS),
        default="proposed",
        help="COM/ZMP pattern (default proposed)",
    )
    g.add_argument(
        "--force-convention",
        choices=FORCE_CONVENTIONS,
        default="physical",
        help="leg force F = m(xdd, ydd, g) (physical) or the paper's printed "
        "m(g - rdd) (as_printed) (default physical)",
    )
    g.add_argument(
        "--coefficients",
        choices=COEFFICIENTS,
        default="consistent",
        help="energy coefficients derived from the motor model (consistent) or "
        "as printed in the paper's eq. 9 (default consistent)",
    )
    g.add_argument(
        "--no-regeneration",
        dest="regeneration",
        action="store_false",
        help="negative joint power counts as zero (drives cannot regenerate)",
    )
    g.add_argument(
        "--viscous-friction",
        type=non_negative_float,
        default=None,
        metavar="FV",
        help=f"motor viscous friction F_v [N m s/rad] of every joint (default: the robot's, "
        f"{mot.F_v:g} for the paper's)",
    )
    g.add_argument(
        "--leg-margin",
        type=fraction,
        default=lim.leg_margin,
        metavar="M",
        help=f"GC: |hip - ankle| <= (1 - M) leg length (default {lim.leg_margin:g})",
    )
    g.add_argument(
        "--mu",
        type=positive_float,
        default=lim.mu,
        help=f"friction coefficient (default {lim.mu:g})",
    )
    g.add_argument(
        "--yaw-max",
        type=positive_float,
        default=lim.yaw_max,
        metavar="Y",
        help=f"yaw moment limit [N m] (default {lim.yaw_max:g})",
    )
    g.add_argument(
        "--step-width",
        type=non_negative_float,
        default=None,
        metavar="W",
        help="step width W [m] (default: the robot's stance width, 0.12 for the paper's)",
    )
    g.add_argument(
        "--clearance",
        type=non_negative_float,
        default=0.03,
        metavar="C",
        help="swing foot clearance C [m] (default 0.03)",
    )
    g.add_argument(
        "--dsp-ratio",
        type=open_interval_fraction,
        default=0.2,
        metavar="R",
        help="double-support share of the step (default 0.2)",
    )
    g.add_argument(
        "--samples",
        type=positive_int,
        default=64,
        metavar="N",
        help="uniform time samples per step, phase boundaries added (default 64)",
    )
    g.add_argument(
        "--kinematics",
        choices=KINEMATICS,
        default="fast",
        help="closed-form fast path or per-sample Pinocchio reference",
    )


def problem_from_args(args: argparse.Namespace):
    """The :class:`~gaitplan.scoring.problem.Problem` that the model options describe."""
    import dataclasses

    from gaitplan.model.params import Limits
    from gaitplan.robot.descriptions import robot_description
    from gaitplan.scoring.problem import ModelOptions

    options = ModelOptions(
        method=args.method,
        force_convention=args.force_convention,
        coefficients=args.coefficients,
        regeneration=args.regeneration,
        n_samples=args.samples,
        kinematics=args.kinematics,
    )
    description = robot_description(args.robot or "paper")
    robot = description.load()
    leg_joints = {j for leg in robot.legs.values() for j in leg.joint_names}
    motors = description.joint_motors(tuple(j for j in robot.joint_names if j in leg_joints))
    if args.viscous_friction is not None:
        motors = [dataclasses.replace(m, F_v=args.viscous_friction) for m in motors]
    return description.problem(
        robot,
        eta=args.eta,
        limits=Limits(mu=args.mu, yaw_max=args.yaw_max, leg_margin=args.leg_margin),
        motors=motors,
        options=options,
        step_width=args.step_width,
        clearance=args.clearance,
        dsp_ratio=args.dsp_ratio,
    )


def _check_outputs(*paths: str | None) -> None:
    """Fail before any work when an output file's folder does not exist or is not writable."""
    import os
    from pathlib import Path

    from gaitplan.exceptions import ResultFileError

    for path in paths:
        if path is None:
            continue
        folder = Path(path).parent if str(Path(path).parent) else Path(".")
        if not folder.is_dir():
            raise ResultFileError(path, f"folder {folder} does not exist")
        if not os.access(folder, os.W_OK):
            raise ResultFileError(path, f"folder {folder} is not writable")


def _emit_json(obj: dict) -> None:
    import json

    sys.stdout.write(json.dumps(obj, indent=2, allow_nan=False) + "\n")


def _add_evaluate_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="energy (MSR) and constraints of one gait",
        description="Evaluate one gait: the COM/ZMP pattern, both legs' joint angles, speeds "
        "and torques, the 12 motors' energy and the mechanical specific resistance "
        "J = E / (m g S), and the four constraints (GC, SC, FFL, YML).",
    )
    _add_speed_argument(p)
    p.add_argument(
        "--step-length", type=positive_float, required=True, metavar="S", help="step length [m]"
    )
    p.add_argument(
        "--com-height", type=positive_float, required=True, metavar="Z", help="COM height z_c [m]"
    )
    add_model_arguments(p)
    _add_output_arguments(p, "the step")
    p.set_defaults(handler=_run_evaluate)


def _add_speed_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--speed", type=positive_float, required=True, metavar="V", help="mean forward speed [m/s]"
    )


def _add_output_arguments(p: argparse.ArgumentParser, what: str) -> None:
    o = p.add_argument_group("output")
    o.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    o.add_argument("--save", metavar="FILE.npz", help=f"save {what} (lossless .npz)")
    o.add_argument("--csv", metavar="FILE", help=f"write {what}, sampled, as CSV")


def _run_evaluate(args: argparse.Namespace) -> int:
    _check_outputs(args.save, args.csv)
    problem = problem_from_args(args)
    problem.check_com_height(args.com_height)
    result = problem.evaluate(args.speed, args.step_length, args.com_height)
    if args.save:
        result.save(args.save)
    if args.csv:
        result.to_csv(args.csv)
    if args.json:
        _emit_json(result.summary())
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


def _add_bounds_arguments(p: argparse.ArgumentParser) -> None:
    from gaitplan.search.optimizer import Bounds

    b = Bounds()
    g = p.add_argument_group(
        "search box (defaults: the paper's box, scaled to another robot's reach)"
    )
    for flag, default, metavar, what in (
        ("--s-min", b.step_length[0], "S", "smallest step length"),
        ("--s-max", b.step_length[1], "S", "largest step length"),
        ("--z-min", b.com_height[0], "Z", "lowest COM height"),
        ("--z-max", b.com_height[1], "Z", "highest COM height"),
    ):
        g.add_argument(
            flag,
            type=positive_float,
            default=None,
            metavar=metavar,
            help=f"{what} [m] (default {default:g} for the paper's robot)",
        )


def _bounds_from_args(args: argparse.Namespace, problem):
    """The search box: the options given, the rest from the robot's default box."""
    from gaitplan.search.optimizer import Bounds, default_bounds

    d = default_bounds(problem)
    pick = [v if v is not None else dv for v, dv in zip(
        (args.s_min, args.s_max, args.z_min, args.z_max), (*d.step_length, *d.com_height),
        strict=True,
    )]  # fmt: skip
    return Bounds((pick[0], pick[1]), (pick[2], pick[3]))


def _add_optimize_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "optimize",
        help="the energy-optimal step length and COM height at one speed",
        description="Minimise the MSR over step length S and COM height z_c at one speed, "
        "subject to GC, SC, FFL and YML; report which constraints bind.",
    )
    _add_speed_argument(p)
    add_model_arguments(p)
    _add_bounds_arguments(p)
    _add_output_arguments(p, "the optimal step")
    p.set_defaults(handler=_run_optimize)


def _run_optimize(args: argparse.Namespace) -> int:
    from gaitplan.search.optimizer import optimize

    _check_outputs(args.save, args.csv)
    problem = problem_from_args(args)
    opt = optimize(problem, args.speed, bounds=_bounds_from_args(args, problem))
    if opt.result is not None:
        if args.save:
            opt.result.save(args.save)
        if args.csv:
            opt.result.to_csv(args.csv)
    if args.json:
        out = opt.summary()
        if opt.result is not None:
            out["result"] = opt.result.summary()
        _emit_json(out)
    else:
        from gaitplan.search.main_job import format_table

        print(format_table([opt]))
        if not opt.feasible:
            print(opt.message)
    return 0


def _add_run_parser(subparsers: argparse._SubParsersAction) -> None:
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
    _add_bounds_arguments(p)
    p.set_defaults(handler=_run_run)
    return p


def run_main(argv: Sequence[str] | None = None, prog: str = "run_opt.py") -> int:
    """The main job as a program of its own (``python scripts/run_opt.py``)."""
    parser = configure_run_parser(_Parser(prog=prog, description=_RUN_DESCRIPTION))
    return _dispatch(parser, argv)


def _run_run(args: argparse.Namespace) -> int:
    import shutil

    from gaitplan.search.main_job import (
        format_table,
        make_executor,
        prepare_out_dir,
        run_speed_sweep,
        table_rows,
    )

    # An unwritable output folder fails here, before any work, leaving nothing behind.
    _, staging = prepare_out_dir(args.out)
    shutil.rmtree(staging, ignore_errors=True)
    problem = problem_from_args(args)
    bounds = _bounds_from_args(args, problem)
    executor = make_executor(min(args.workers or _cpu_count(), len(args.speeds)))
    try:
        out = run_speed_sweep(
            problem,
            args.speeds,
            args.out,
            bounds=bounds,
            executor=executor,
            progress=not args.quiet,
            plots=args.plots,
        )
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)
    if args.json:
        _emit_json({"table": table_rows(out.optima), "out_dir": str(out.out_dir)})
    else:
        print(format_table(out.optima))
        print(f"wrote {len(out.files)} files to {out.out_dir}/")
    return 0


def _cpu_count() -> int:
    import os

    return os.cpu_count() or 1


def _add_play_parser(subparsers: argparse._SubParsersAction) -> None:
    from gaitplan.viz.viewer import add_play_parser

    add_play_parser(subparsers)


def _add_robots_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "robots",
        help="list the built-in robots (names for --robot)",
        description="List the built-in robots: the paper's biped and the example-robot-data "
        "bipeds, with their URDF and whether it is installed. Any other biped: "
        "--robot FILE.toml (see gaitplan.robot.descriptions).",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(handler=_run_robots)


def _run_robots(args: argparse.Namespace) -> int:
    from gaitplan.exceptions import RobotModelError
    from gaitplan.robot.descriptions import builtin_robots

    rows = []
    for name, d in builtin_robots().items():
        try:
            path = d.urdf_path()
            installed = path is None or path.is_file()
        except RobotModelError:
            path, installed = None, False
        rows.append(
            {
                "name": name,
                "urdf": str(path) if path is not None else "(built in memory)",
                "installed": installed,
                "description": d.description,
            }
        )
    if args.json:
        _emit_json({"robots": rows})
    else:
        for r in rows:
            flag = "" if r["installed"] else "  [not installed: pip install example-robot-data]"
            print(f"{r['name']:8s} {r['description']}{flag}")
    return 0


#: Every subcommand's parser builder, in the order ``--help`` lists them.
_SUBCOMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [
    _add_evaluate_parser,
    _add_optimize_parser,
    _add_run_parser,
    _add_urdf_parser,
    _add_play_parser,
    _add_robots_parser,
]


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr and exit status 2."""

    def error(self, message: str):
        self.exit(EXIT_ERROR, f"{self.prog}: error: {message}\n")


def get_argument_parser() -> argparse.ArgumentParser:
    """The ``gaitplan`` argument parser with every subcommand."""
    parser = _Parser(
        prog="gaitplan",
        description="Energy-efficient biped walking patterns (Shin and Kim, ICROS 2011).",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for add in _SUBCOMMANDS:
        add(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 success, 2 error)."""
    return _dispatch(get_argument_parser(), argv)


def _dispatch(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args))
    except GaitplanError as exc:
        print(f"gaitplan: error: {exc}", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":
    sys.exit(main())
