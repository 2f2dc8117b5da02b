#!/usr/bin/env python3
"""Play a gaitplan walk in meshcat in the browser, or export it as standalone HTML.

Same options as ``gaitplan play``; for example::

    python scripts/play.py --speed 0.4 --step-length 0.3 --com-height 0.7
    python scripts/play.py results/opt_V0.40.npz --steps 8 --speed-factor 0.5
    python scripts/play.py --speed 0.4 --step-length 0.3 --com-height 0.7 --html walk.html
"""

from __future__ import annotations

from gaitplan.cli.common import exit_program
from gaitplan.cli.play import play_main

if __name__ == "__main__":
    exit_program(play_main())
