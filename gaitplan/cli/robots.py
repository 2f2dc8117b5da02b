"""``gaitplan robots``: the built-in robots."""

from __future__ import annotations

import argparse

from gaitplan.cli.common import emit_json


def add_parser(subparsers: argparse._SubParsersAction) -> None:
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
        emit_json({"robots": rows})
    else:
        for r in rows:
            flag = "" if r["installed"] else "  [not installed: pip install example-robot-data]"
            print(f"{r['name']:8s} {r['description']}{flag}")
    return 0
