"""The ``gaitplan`` command line.

One module per subcommand, each with an ``add_parser(subparsers)`` that builds its
parser and sets ``handler`` to a function ``(args) -> int``; adding a subcommand
is adding its module's name to :data:`SUBCOMMANDS` (imported when the parser is
built: ``scripts/run_opt.py`` imports only the main job's). Argument types
(:mod:`gaitplan.cli.types`) reject bad values before any work starts; a
:class:`~gaitplan.exceptions.GaitplanError` raised later becomes one line on
stderr, ``gaitplan <command>: error: ...``, and exit status 2.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import NoReturn

from gaitplan.cli.common import Parser, dispatch, exit_program
from gaitplan.cli.run import run_main

#: Every subcommand's module (in gaitplan.cli), in the order ``--help`` lists them.
SUBCOMMANDS = ("evaluate", "optimize", "run", "urdf", "play", "robots", "sweep", "export")


def get_argument_parser() -> Parser:
    """The ``gaitplan`` argument parser with every subcommand."""
    parser = Parser(
        prog="gaitplan",
        description="Energy-efficient biped walking patterns (Shin and Kim, ICROS 2011).",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in SUBCOMMANDS:
        importlib.import_module(f"gaitplan.cli.{name}").add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 success, 2 error)."""
    return dispatch(get_argument_parser(), argv)


def console() -> NoReturn:
    """The ``gaitplan`` console script: :func:`main`, then the process ends with its status
    (:func:`~gaitplan.cli.common.exit_program`)."""
    exit_program(main())


__all__ = ["console", "get_argument_parser", "main", "run_main"]
