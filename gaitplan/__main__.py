"""``python -m gaitplan``: the command line of :mod:`gaitplan.cli`."""

from gaitplan.cli import main
from gaitplan.cli.common import exit_program

if __name__ == "__main__":  # also imported by spawned worker processes
    exit_program(main())
