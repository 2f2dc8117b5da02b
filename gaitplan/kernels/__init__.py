"""Compiled kernels (numba) of the scoring pipeline; optional (extra ``fast``).

:func:`available` says whether numba can be imported. Where it cannot, the
scorer uses the numpy pipeline (same numbers, slower) and says so once with a
:class:`FastPathWarning`. Kernels are compiled on first use and cached on disk
(``cache=True``, in ``__pycache__`` beside the module, or numba's fallback cache
folder where that is not writable); ``compile_seconds`` tells how long the first
compile or cache load took in this process.
"""

from __future__ import annotations

import functools
import importlib.util
import warnings


class FastPathWarning(UserWarning):
    """The compiled path is unavailable; scoring uses the (slower) numpy pipeline."""


_NOTED = False


@functools.cache
def available() -> bool:
    """True when numba can be imported (the compiled kernels can run); looked up once."""
    return importlib.util.find_spec("numba") is not None


def note_unavailable() -> None:
    """Warn once per process that numba is missing and the numpy path is used."""
    global _NOTED
    if not _NOTED:
        _NOTED = True
        warnings.warn(
            "numba is not installed: gaitplan scores with its numpy pipeline (same results, "
            "slower); `pip install 'gaitplan[fast]'` installs the compiled path",
            FastPathWarning,
            stacklevel=3,
        )
