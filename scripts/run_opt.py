#!/usr/bin/env python3
"""The main job: the energy-optimal (S, z_c) of the paper's robot at every speed.

With no arguments: the paper's robot and defaults (eta 0.6), speeds 0.1 to
2.0 m/s by 0.1, optimised at each speed with a progress bar; prints the table
and writes to results/ the table (CSV, JSON), the optimal step of each speed
(.npz) and the plots of Figs. 5 and 6. ``--help`` lists the options.
"""

import sys

try:
    from gaitplan.cli import run_main
    from gaitplan.cli.common import exit_program
except KeyboardInterrupt:  # Ctrl-C in the first tens of milliseconds
    print("run_opt.py: interrupted (SIGINT)", file=sys.stderr)
    sys.exit(130)

if __name__ == "__main__":
    exit_program(run_main())
