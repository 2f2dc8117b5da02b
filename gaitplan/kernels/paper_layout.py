"""The paper kernel's interface without numba: status codes, output columns, scratch.

What :mod:`gaitplan.scoring.fused` needs to call the paper model's kernel
(:mod:`gaitplan.kernels.paper`) and read its output, importable where the kernel
runs ahead-of-time compiled (:mod:`gaitplan.kernels.aot`) and numba is never
imported. The kernel reads these constants as numba globals, frozen into its
compiled code (numba's disk cache of ``paper.py`` is flushed after an edit here:
:func:`gaitplan.kernels.aot.key_jit_cache`).
"""

from __future__ import annotations

import numpy as np

from gaitplan import kernels

#: Candidates a thread scores at least (:func:`score_batch`): about 1 ms of work here, well
#: above the 0.1-0.2 ms that handing a chunk to a thread and waiting for it cost here (a
#: thread's wake-up on this machine), so that a batch splits from 128 candidates.
MIN_CHUNK = 64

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
#: The scratch of fixed size (floats): st, sw, soles, offs, res (34); the sample loop's
#: tables (50), the DSP hull's edges (30) and the joint angles' trackers (160).
_WORK_FIXED = 274

F8, B1, I8 = np.dtype(np.float64), np.dtype(np.bool_), np.dtype(np.int64)
#: The arguments both kernels' loops begin with: (name, dtype, rank; 0 a scalar).
CANDIDATES = (("V", F8, 0), ("S", F8, 1), ("zc", F8, 1))
#: ... and end with: the options, the output and the scratch.
TAIL = (
    ("regen", B1, 0),
    ("n_samples", I8, 0),
    ("gc_only", B1, 0),
    ("out", F8, 2),
    ("work", F8, 1),
    ("iwork", I8, 1),
)
#: The arguments of the kernel's loop (``_score_all``), in order.
ARGUMENTS = (*CANDIDATES, ("params", F8, 1), *TAIL)


def sample_counts(n_samples: int) -> tuple[int, int]:
    """(samples of the pattern's grid, samples of the reach's bracketing grid): the uniform
    ones plus each inner boundary as left and right limit."""
    return n_samples + 2 * (_N_BOUND - 2), _N_BRACKET + 2 * (_N_BOUND - 2)


def scratch_sizes(n_samples: int) -> tuple[int, int]:
    """The floats and the integers of the kernel's scratch (``work``, ``iwork``)."""
    n, nbk = sample_counts(n_samples)
    return 9 * _N_SEG + _N_BOUND + 30 * n + 7 * nbk + _WORK_FIXED, 2 * (n + nbk)


def score_batch(score_all, V, S, zc, params, regen, n_samples, gc_only, out) -> None:
    """Score K candidates at speed V into out (K, N_OUT) (columns: module constants) with
    ``score_all``, the kernel's loop (compiled ahead of time or by numba's JIT, which
    allocates nothing and counts no references), given the scratch it needs.

    params (85,): scalars (12) W, C, dsp_ratio, g, eta a and eta b of the pattern,
    the AZR's half length and width, mass, force sign (+-m), GC's shortest and
    longest reach; then per leg (left, right) 14 values: the GC offset (3) =
    ankle + com_offset - hip (joint origins), the IK offset (3) = cf.ankle +
    com_offset - cf.hip, L1, L2, r_h (3) = com_offset - cf.hip and 3 unused; then
    per leg a, b, c of its joints trunk to foot (2, 3, 6); then each constraint's
    limit (4), margin scale (4) and the verdicts' tolerance (params[:85]); then
    whether ``joint_position`` is judged (1.0 or 0.0), per leg its joints' signs (6),
    URDF lower (6) and upper (6) bounds [rad] and whether its knee may bend backward
    (2, 19), and joint_position's limit and margin scale (params[85:126]).
    Constraint order geometry, zmp, friction, yaw, joint_position (its worst is
    -inf and ok where it is not judged). Energy [J] and J are NaN where GC fails
    or the closed form cannot reach; status OK, UNREACHABLE, OUT_OF_RANGE
    (omega T / 2 overflows), INVALID (V, S or z_c not finite and > 0) or BRANCH
    (:mod:`gaitplan.kernels.paper`). With ``gc_only`` only GC's worst, time and margin
    are computed.

    The candidates are scored on :func:`gaitplan.kernels.threads` threads, in chunks of at
    least :data:`MIN_CHUNK` (:func:`gaitplan.kernels.score_in_chunks`).
    """
    args = (V, S, zc, params, regen, n_samples, gc_only, out)
    kernels.score_in_chunks(score_all, args, scratch_sizes(n_samples), MIN_CHUNK)
