#!/usr/bin/env python3
"""Bring your own URDF biped: load it, score one gait, optimise one speed.

python examples/bring_your_own_urdf.py path/to/robot.urdf [--sole-frames L R]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gaitplan.exceptions import GaitplanError
from gaitplan.robot.descriptions import RobotDescription
from gaitplan.search.optimizer import optimize


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    # the repository's copy of the paper's robot, wherever the example is run from
    default = Path(__file__).resolve().parents[1] / "robots" / "paper_biped.urdf"
    p.add_argument("urdf", nargs="?", default=str(default))
    p.add_argument("--sole-frames", nargs=2, metavar=("LEFT", "RIGHT"))
    args = p.parse_args(argv)
    sole_frames = (
        dict(zip(("left", "right"), args.sole_frames, strict=True)) if args.sole_frames else None
    )
    robot_desc = RobotDescription(
        name="mine", urdf=args.urdf, sole_frames=sole_frames, sole_length=0.2, sole_width=0.1
    )
    problem = robot_desc.problem()  # W, leg lengths and the z_c range come from the model
    lo, hi = problem.com_height_range()
    z = lo + 0.75 * (hi - lo)
    print(problem.evaluate(0.5, 0.2, z).summary()["msr"])
    opt = optimize(problem, 0.5)  # search box scaled to the robot's reach
    print(opt.summary())
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except GaitplanError as exc:  # a missing or unusable URDF: one line, exit 2
        print(f"bring_your_own_urdf.py: error: {exc}", file=sys.stderr)
        sys.exit(2)
