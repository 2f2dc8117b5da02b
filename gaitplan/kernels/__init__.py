"""Compiled kernels (numba) of the scoring pipeline; optional (extra ``fast``).

:func:`available` says whether numba can be imported. Where it cannot, the
scorer uses the numpy pipeline (same numbers, slower) and says so once with a
:class:`FastPathWarning`. :func:`scorer` gives a kernel's ``score_batch``: the
kernel is compiled on first use, ahead of time into an extension module that
later processes load without importing numba (:mod:`gaitplan.kernels.aot`), or,
where that build fails or ``GAITPLAN_AOT=0``, by numba's JIT with its disk cache
(``cache=True``, in ``__pycache__`` beside the module, or numba's fallback cache
folder where that is not writable). The constants of each kernel's interface are
in ``paper_layout`` and ``physical_layout``, which do not import numba;
``gaitplan.scoring.fused.compile_seconds`` tells how long the first compile or
load took in this process.
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import warnings
from collections.abc import Callable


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


#: The models that have a kernel.
MODELS = ("paper", "physical")


@functools.cache
def scorer(model: str) -> Callable[..., None]:
    """``score_batch(*args, out)`` of ``model``'s kernel ("paper" or "physical"; the
    arguments of :func:`gaitplan.kernels.paper_layout.score_batch` or
    :func:`gaitplan.kernels.physical_layout.score_batch`): the ahead-of-time compiled loop
    where it can be had (built on this first call where it is missing), else numba's JIT.
    Needs numba (:func:`available`)."""
    from gaitplan.kernels import aot

    if model not in MODELS:
        raise ValueError(f"no kernel for model {model!r}")
    layout = importlib.import_module(f"gaitplan.kernels.{model}_layout")
    score_all = aot.entry(model)
    if score_all is None:
        score_all = importlib.import_module(f"gaitplan.kernels.{model}")._score_all
    return functools.partial(layout.score_batch, score_all)
