#!/usr/bin/env python3
"""Optimise Talos's walk at 0.5 m/s and play it (or export it as HTML).

    python examples/talos_walk.py [--html talos.html]

Needs example-robot-data (installed with the project); nothing is downloaded.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from gaitplan.robot.descriptions import builtin_robots
from gaitplan.search.optimizer import optimize


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--html", help="write a standalone HTML file instead of serving")
    args = p.parse_args(argv)
    problem = builtin_robots()["talos"].problem()
    opt = optimize(problem, 0.5)  # the search box follows Talos's reach (default_bounds)
    print(
        f"Talos, 0.5 m/s: S* = {opt.step_length:.3f} m, z_c* = {opt.com_height:.3f} m, "
        f"MSR {opt.msr:.4g}, binding {', '.join(opt.binding)}"
    )
    if opt.result is None:
        return 1
    npz = Path(tempfile.mkdtemp()) / "talos_0.5.npz"
    opt.result.save(npz)
    from gaitplan.cli import main as cli

    play = ["play", "--robot", "talos", str(npz)]
    return cli(play + (["--html", args.html] if args.html else []))


if __name__ == "__main__":
    sys.exit(main())
