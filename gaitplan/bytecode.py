"""gaitplan's own bytecode, cached once by its command-line programs.

Python compiles a module's source at every import unless it finds the module's
bytecode cached (``__pycache__``, or under ``PYTHONPYCACHEPREFIX``), and where
``PYTHONDONTWRITEBYTECODE`` is set (containers, some CI machines) it never writes that
cache: every run then compiles gaitplan's sixty-odd modules again, about 0.3 s of a
main job's start. The command-line programs therefore write the missing or stale
bytecode of gaitplan's modules once, at their exit (:func:`cache`), as gaitplan caches
its compiled kernels; later runs import them from it. ``GAITPLAN_BYTECODE=0`` turns
this off. Writing uses the standard library's :mod:`compileall`: a module whose cached
bytecode matches its source (its time stamp and size) is not written again, and each
file is written whole to a temporary name then renamed, so concurrent programs never
read a partial one.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

#: Set to "0" to never write gaitplan's bytecode.
ENV = "GAITPLAN_BYTECODE"

PACKAGE = Path(__file__).resolve().parent


def cache(package: Path = PACKAGE) -> bool:
    """Write the missing or stale bytecode of the modules under ``package`` where Python
    does not (``sys.dont_write_bytecode``); True when every module's bytecode is cached
    (or Python caches it itself), False where it could not be written (a read-only
    folder, a syntax error: Python then compiles at import, as without this)."""
    if not sys.dont_write_bytecode or os.environ.get(ENV, "1").strip() == "0":
        return True
    import compileall
    import py_compile

    try:
        return bool(
            compileall.compile_dir(
                str(package),
                quiet=2,
                invalidation_mode=py_compile.PycInvalidationMode.TIMESTAMP,
            )
        )
    except OSError:
        return False
