"""``python -m gaitplan``: the command line of :mod:`gaitplan.cli`."""

import sys

from gaitplan.cli import main

if __name__ == "__main__":  # also imported by spawned worker processes
    sys.exit(main())
