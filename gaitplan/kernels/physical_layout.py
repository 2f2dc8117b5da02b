"""The physical kernel's interface without numba: status codes, output columns, scratch.

What :mod:`gaitplan.scoring.fused` needs to call the physical model's kernel
(:mod:`gaitplan.kernels.physical`) and read its output, importable where the kernel
runs ahead-of-time compiled (:mod:`gaitplan.kernels.aot`) and numba is never
imported. The kernel reads these constants as numba globals (see
:mod:`gaitplan.kernels.paper_layout` on editing them).
"""

from __future__ import annotations

from gaitplan import kernels
from gaitplan.kernels.paper_layout import (
    _N_BOUND,
    _N_SEG,
    B1,
    CANDIDATES,
    F8,
    I8,
    TAIL,
    sample_counts,
)

#: Candidates a thread scores at least (:func:`score_batch`): two groups of the lanes' pass
#: (LANES below); a Talos candidate takes about 0.07-0.1 ms here in a batch, the hand-over of
#: a chunk to a thread and the wait for it 0.1-0.2 ms.
MIN_CHUNK = 8
#: Status codes of a candidate (OUT_OF_RANGE and above: the numpy pipeline scores it;
#: STOPPED: a value passed its threshold in ``stop``, the pass was cut short).
OK, PRUNED, UNREACHABLE, STOPPED, OUT_OF_RANGE, INVALID, BRANCH = 0, 1, 2, 3, 4, 5, 6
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
_WORK_FIXED = 638
#: The arguments of the kernel's loop (``_score_all``), in order.
ARGUMENTS = (
    *CANDIDATES,
    ("scal", F8, 1),
    ("legf", F8, 2),
    ("pos", F8, 3),
    ("rot", F8, 4),
    ("rot_eye", B1, 2),
    ("axes", F8, 3),
    ("ax_k", I8, 2),
    ("lcom", F8, 3),
    ("lmass", F8, 2),
    ("linertia", F8, 4),
    ("cols", I8, 2),
    ("jp", F8, 2),
    ("need", B1, 1),
    ("gc_kind", I8, 0),
    ("stop", F8, 1),
    *TAIL,
)
_NAMES = [name for name, _, _ in ARGUMENTS]
#: Positions of n_samples and jp among score_batch's arguments.
_ARG_JP, _ARG_N_SAMPLES = _NAMES.index("jp"), _NAMES.index("n_samples")


#: The lanes' pass (physical_lanes): candidates at a time, rows of its array X (its lanes'
#: state among them), columns of a queued candidate (physical_lanes checks these at import).
LANES, LANE_ROWS, LANE_GCAND = 4, 1239, 6


def scratch_sizes(n_samples: int, n_joints: int) -> tuple[int, int]:
    """The floats and the integers of the kernel's scratch (``work``, ``iwork``)."""
    n, nbk = sample_counts(n_samples)
    floats = _WORK_FIXED + 9 * _N_SEG + _N_BOUND + 9 * n + 7 * nbk + (2 + N_JR) * n_joints
    lanes = LANES * (LANE_ROWS + 9 * _N_SEG + n + LANE_GCAND) + 14
    return floats + lanes, n + nbk + LANES * n


def score_batch(score_all, *args) -> None:
    """Score K candidates at speed V into out (K, N_OUT) (columns: module constants) with
    ``score_all``, the kernel's loop (compiled ahead of time or by numba's JIT, which
    allocates nothing and counts no references), given the scratch it needs.

    Arguments, in order: V, S (K,), zc (K,), scal, legf, pos, rot, rot_eye, axes, ax_k,
    lcom, lmass, linertia, cols, jp, need, gc_kind, stop, regen, n_samples, gc_only, out (the
    S_*, L_* and J_* indices are those of :mod:`gaitplan.kernels.physical`).
    scal (N_SCAL,): the S_* scalars; legf (2, N_LEGF): the L_* values of the left and
    right leg; pos (2, 6, 3), rot (2, 6, 3, 3), rot_eye (2, 6) bool, axes (2, 6, 3),
    ax_k (2, 6) (the axis's coordinate when it is +-e_k, else -1): each leg's chain
    (dynamics.BodyModel, trunk frame); lcom (2, 6, 3), lmass (2, 6), linertia
    (2, 6, 3, 3): its links; cols (2, 6): each leg joint's column; jp (N_JP, J): the
    J_* values per joint (limits +inf where none); need (N_KIND,) bool: the kinds to
    compute; gc_kind GEOMETRY or WB_GEOMETRY (the pruning constraint); stop (N_KIND,):
    thresholds, a candidate's pass ending (status STOPPED, energy and MSR NaN, the other
    outputs partial) at the first sample where the running worst of a kind other than
    GC's and RMS_CURRENT passes its threshold (+inf: never; robots whose knees may bend
    backward never stop); regen: the bus
    regenerates (else each joint's negative power counts as zero). Worst values and
    times of kinds that need the motion, energy and MSR are NaN without motion; status
    OK (motion), PRUNED (GC fails), UNREACHABLE (GC holds, the placement fails), STOPPED,
    OUT_OF_RANGE, INVALID or BRANCH (the numpy path handles those three). With ``gc_only``
    only GC. The candidates are scored on :func:`gaitplan.kernels.threads` threads, in
    chunks of at least :data:`MIN_CHUNK` (:func:`gaitplan.kernels.score_in_chunks`).
    """
    sizes = scratch_sizes(args[_ARG_N_SAMPLES], args[_ARG_JP].shape[1])
    kernels.score_in_chunks(score_all, args, sizes, MIN_CHUNK)
