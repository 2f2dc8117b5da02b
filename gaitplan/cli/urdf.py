"""``gaitplan urdf``: the paper's biped, or a variant, as a URDF."""

from __future__ import annotations

import argparse
import sys

from gaitplan.cli.types import non_negative_float, positive_float


def add_parser(subparsers: argparse._SubParsersAction) -> None:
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
    p.add_argument(
        "--name",
        default=None,
        help="robot name (default paper_biped, with each changed parameter appended)",
    )
    p.add_argument(
        "--anthropometric",
        action="store_true",
        help="legs with human segment masses and inertias (Winter's table), total mass kept",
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
        sys.stdout.write(paper_biped_urdf(params, args.name, anthropometric=args.anthropometric))
    else:
        path = write_urdf(params, args.output, args.name, anthropometric=args.anthropometric)
        print(f"wrote {path}")
    return 0
