"""The paper kernel's interface without numba: status codes, output columns, scratch.

What :mod:`gaitplan.scoring.fused` needs to call the paper model's kernel
(:mod:`gaitplan.kernels.paper`) and read its output, importable where the kernel
runs ahead-of-time compiled (:mod:`gaitplan.kernels.aot`) and numba is never
imported. The kernel reads these constants as numba globals, frozen into its
compiled code: numba's disk cache of ``paper.py`` does not see an edit here
(clear ``gaitplan/kernels/__pycache__`` after one; the ahead-of-time build does).
"""

from __future__ import annotations

import numpy as np

#: Status codes of a candidate (OUT_OF_RANGE and above: the numpy pipeline scores it).
OK, UNREACHABLE, OUT_OF_RANGE, INVALID, BRANCH = 0, 1, 2, 3, 4
#: Order of the constraints in the kernel's outputs.
GEOMETRY, ZMP, FRICTION, YAW, JOINT_POSITION = 0, 1, 2, 3, 4
#: Number of constraints in the outputs.
N_CON = 5
#: Output columns: worst (5), time (5), energy, status, J, ok (5), margin (5), feasible.
WORST, TIME, ENERGY, STATUS, MSR, OK_, MARGIN, FEASIBLE, N_OUT = 0, 5, 10, 11, 12, 13, 18, 23, 24
#: Length of score_batch's params.
N_PARAMS = 126

_N_SEG = 5
_N_BOUND = 6
#: Uniform samples of the reach's bracketing grid (GC).
_N_BRACKET = 24
#: The scratch of fixed size (floats): st, sw, soles, offs, res.
_WORK_FIXED = 34


def sample_counts(n_samples: int) -> tuple[int, int]:
    """(samples of the pattern's grid, samples of the reach's bracketing grid): the uniform
    ones plus each inner boundary as left and right limit."""
    return n_samples + 2 * (_N_BOUND - 2), _N_BRACKET + 2 * (_N_BOUND - 2)


def score_batch(score_all, V, S, zc, params, regen, n_samples, gc_only, out) -> None:
    """``score_all`` (the kernel's loop, compiled ahead of time or by numba's JIT) on K
    candidates at speed V into out (K, N_OUT), with the scratch it needs: it allocates
    nothing itself (:func:`gaitplan.kernels.paper.score_batch`, the arguments)."""
    n, nbk = sample_counts(n_samples)
    work = np.zeros(9 * _N_SEG + _N_BOUND + n + 7 * nbk + _WORK_FIXED)
    iwork = np.zeros(n + nbk, dtype=np.int64)
    score_all(V, S, zc, params, regen, n_samples, gc_only, out, work, iwork)
