"""``python -m gaitplan``: the command line of :mod:`gaitplan.cli`."""

import sys

from gaitplan.cli import main

sys.exit(main())
