"""Helpers of the tests that start programs and signal them."""

from __future__ import annotations

import signal


def sigint_as_at_a_terminal() -> None:
    """In the child, before exec (``preexec_fn``): SIGINT's default action, as Ctrl-C meets it.

    A shell without job control starts background commands with SIGINT ignored, and a
    Python started so installs no KeyboardInterrupt handler: SIGINT would do nothing and a
    test that sends it would wait for its bound.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)
