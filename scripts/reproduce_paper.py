#!/usr/bin/env python3
"""Reproduce the paper's section IV (Figs. 5-8) and write its report.

    python scripts/reproduce_paper.py [--out DIR] [--doc PATH] [--quick] [--workers N]

Writes into DIR (default results/paper), as one whole run, the figures and
data of each model reading, the sensitivity table, summary.json and the report
DIR/reproduction.md (gaitplan.studies.reproduction); --doc PATH writes a copy
of the report there too, its links relative to PATH. The project's committed
report is regenerated with
``--out docs/reproduction --doc docs/reproduction.md``. Bad input: one line on
stderr, exit 2; Ctrl-C or SIGTERM: one line, exit 130 or 143.
"""

from __future__ import annotations

import argparse
import shlex
import sys

from gaitplan.cli.types import positive_int
from gaitplan.exceptions import GaitplanError
from gaitplan.interrupts import exit_status, signals_raise
from gaitplan.studies.reproduction import reproduce


def get_argument_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="results/paper", help="output folder (default %(default)s)")
    p.add_argument("--doc", default=None, help="also write the report here (default: none)")
    p.add_argument("--quick", action="store_true", help="reduced resolution (the tests')")
    p.add_argument("--workers", type=positive_int, default=None, help="processes (default: cores)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = get_argument_parser().parse_args(argv)
    command = shlex.join(["python", "scripts/reproduce_paper.py", *argv])
    try:
        with signals_raise():
            reproduce(
                args.out,
                quick=args.quick,
                workers=args.workers,
                doc=args.doc,
                progress=not args.no_progress,
                command=command,
            )
    except GaitplanError as exc:
        print(f"reproduce_paper: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print(f"reproduce_paper: interrupted ({exc or 'SIGINT'})", file=sys.stderr)
        return exit_status(exc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
