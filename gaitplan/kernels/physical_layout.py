"""The physical kernel's interface without numba: status codes, output columns, scratch.

What :mod:`gaitplan.scoring.fused` needs to call the physical model's kernel
(:mod:`gaitplan.kernels.physical`) and read its output, importable where the kernel
runs ahead-of-time compiled (:mod:`gaitplan.kernels.aot`) and numba is never
imported. The kernel reads these constants as numba globals (see
:mod:`gaitplan.kernels.paper_layout` on editing them).
"""

from __future__ import annotations

import numpy as np

from gaitplan.kernels.paper_layout import _N_BOUND, _N_SEG, sample_counts

#: Status codes of a candidate (OUT_OF_RANGE and above: the numpy pipeline scores it).
OK, PRUNED, UNREACHABLE, OUT_OF_RANGE, INVALID, BRANCH = 0, 1, 2, 3, 4, 5
#: Constraint kinds the kernel computes (index into the worst and time columns).
(
    GEOMETRY,
    WB_GEOMETRY,
    ZMP,
    MB_ZMP,
    FRICTION,
    CONTACT_FRICTION,
    YAW,
    CONTACT_YAW,
    JOINT_POSITION,
    JOINT_VELOCITY,
    JOINT_EFFORT,
    MOTOR_SPEED,
    VOLTAGE,
    CURRENT,
    RMS_CURRENT,
) = range(15)
N_KIND = 15
#: Output columns: worst (N_KIND), time (N_KIND), energy, status, MSR.
WORST, TIME = 0, N_KIND
ENERGY, STATUS, MSR = 2 * N_KIND, 2 * N_KIND + 1, 2 * N_KIND + 2
N_OUT = 2 * N_KIND + 3
#: Rows of the per-joint reciprocals (the kernel's R_* constants).
N_JR = 8
#: The scratch of fixed size (floats): the kernel's arrays but tab, bnd, ts, sts, tg, fgg,
#: i_prev, isq and jr, whose sizes depend on the sample counts and the number of joints.
_WORK_FIXED = 608
#: Positions of n_samples and jp among score_batch's arguments.
_ARG_JP, _ARG_N_SAMPLES = 14, 18


def score_batch(score_all, *args) -> None:
    """``score_all`` (the kernel's loop, compiled ahead of time or by numba's JIT) on the
    arguments of :func:`gaitplan.kernels.physical.score_batch`, with the scratch it needs:
    it allocates nothing itself."""
    n_samples, jp = args[_ARG_N_SAMPLES], args[_ARG_JP]
    n, nbk = sample_counts(n_samples)
    nj = jp.shape[1]
    work = np.zeros(_WORK_FIXED + 9 * _N_SEG + _N_BOUND + 9 * n + 7 * nbk + (2 + N_JR) * nj)
    iwork = np.zeros(n + nbk, dtype=np.int64)
    score_all(*args, work, iwork)
