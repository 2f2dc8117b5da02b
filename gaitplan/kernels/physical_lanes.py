"""The physical kernel's whole-body pass over several candidates at once, in SIMD lanes.

docs/model.md, "Speed". :func:`~gaitplan.kernels.physical._score_all` queues the
candidates that reach the whole-body pass and runs them here :data:`LANES` at a time,
sample by sample. Each step of the pass (a leg's IK and chain pose, the COM residual, a
leg's gains, Newton's step, the trunk's velocity, a leg's accelerations, wrenches and
torques, a leg's drives) is one loop over the lanes whose body has no loop and no call
left once LLVM has inlined its helpers (``forceinline``; their constant leg, link and
joint indices then fold their branches), and that reads and writes one flat array, ``X``,
at ``X[row * LANES + lane]``: a constant stride, so that LLVM's loop vectoriser runs the
four lanes as one (AVX2), as it does with every one of these loops (checked with its
remarks). A larger body (the whole placement's evaluation in one loop) is not vectorised,
nor is one indexed through a 2-D array, whose row stride is a run-time value. What
cannot be packed runs per lane in plain loops around them: the pattern's state and the
swing foot (exponentials and sines), the placement's convergence, the constraints' worst
values and times, the joint angles' atan2 and acos.

Each lane computes what the scalar pass of :func:`~gaitplan.kernels.physical._score_all`
computes, with the same formulas in the same order (and the same sums split across the
loops in the same order), so the outputs are the same to the bit (tests/test_fused_physical.py).
A lane whose placement has converged is evaluated again at the same trunk position while
the others iterate, which rewrites the same values; a lane whose candidate has ended
(unreachable, stopped) runs on unread.

Only legs of the canonical chain (``_fk_canonical``) with mass, whose knees do not bend
backward, in a problem of 12 joints take this pass (:func:`eligible`); the others take
the scalar one.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from gaitplan.kernels import aot, physical_layout
from gaitplan.kernels.physical_common import (
    _COM_MAX_ITER,
    _COM_TOL,
    _QD_TOL,
    J_FV,
    J_ICONT,
    J_JM,
    J_KB,
    J_LOWER,
    J_N,
    J_RA,
    J_TC,
    J_UPPER,
    L_BACKWARD,
    L_CANONICAL,
    L_CF_ANKLE,
    L_CF_HIP,
    L_L1,
    L_L2,
    L_MASS,
    L_SIGNS,
    N_JP,
    N_LEGF,
    N_SCAL,
    R_BRAKE,
    R_EFFORT,
    R_IPEAK,
    R_KT,
    R_MOTOR,
    R_OMEGA,
    R_U,
    R_VEL,
    S_BODY_MASS,
    S_C,
    S_EPS,
    S_G,
    S_HX,
    S_HY,
    S_MASS,
    S_REF_COM,
    S_UPPER_COM,
    S_UPPER_MASS,
    S_W,
    _better,
    _contact_ratio,
    _cross,
    _ik_closed,
    _leg_angles,
    _link_sc,
    _phase,
    _qdd_angles,
    _rxry,
    _state,
    _swing,
    _zmp_distance,
)
from gaitplan.kernels.physical_layout import (
    CONTACT_FRICTION,
    CONTACT_YAW,
    ENERGY,
    JOINT_POSITION,
    MB_ZMP,
    MSR,
    N_JR,
    RMS_CURRENT,
    STATUS,
    STOPPED,
    TIME,
    UNREACHABLE,
    WORST,
)

#: Candidates a group runs at once (four doubles: one AVX2 register).
LANES = physical_layout.LANES

_JIT = {"cache": True, "error_model": "numpy", "_nrt": False}
_INLINE = {**_JIT, "forceinline": True}

#: A lane's state between samples: rows X_LS + C_* of X.
(
    C_OFF,  # 3: the trunk's offset p_t - c at the sample before (the warm start)
    C_RATE,  # 3: its rate there
    C_ACC,  # 3: its acceleration there
    C_T1,  # that sample's time
    C_E,  # the energy's integral (twice)
    C_SUP,  # the supply power at the sample before
    C_TPREV,  # the time of the sample before
    C_ALIVE,  # 1 while the candidate's pass goes on
    C_STATUS,  # its status once ended (UNREACHABLE, STOPPED)
    C_MBZ,  # 2: MB_ZMP's worst value and time
    C_CF,  # 2: CONTACT_FRICTION's
    C_CY,  # 2: CONTACT_YAW's
    C_LIMW,  # 6: the limits' worst values (JOINT_POSITION .. CURRENT)
    C_LIMT,  # 6: and times
) = (0, 3, 6, 9, 10, 11, 12, 13, 14, 15, 17, 19, 21, 27)
N_LANE = 33
#: The time columns of MB_ZMP, CONTACT_FRICTION and CONTACT_YAW.
C_MBZ_T, C_CF_T, C_CY_T = C_MBZ + 1, C_CF + 1, C_CY + 1
# Rows of X. Parameters first (the same in every lane: loads of one array, no aliasing
# for LLVM to rule out), then the state of the sample.
_at = 0


def _rows(n: int) -> int:
    global _at
    start = _at
    _at += n
    return start


P_SCAL = _rows(N_SCAL)
P_LEGF = _rows(2 * N_LEGF)  # + leg * N_LEGF + L_*
P_POS = _rows(36)  # + (leg * 6 + i) * 3 + a
P_COM = _rows(36)
P_MASS = _rows(12)  # + leg * 6 + i
P_INER = _rows(108)  # + (leg * 6 + i) * 9 + a * 3 + b
P_JP = _rows(12 * N_JP)  # + (leg * 6 + j) * N_JP + J_*
P_JR = _rows(12 * N_JR)  # + (leg * 6 + j) * N_JR + R_*
P_LIM = _rows(12)  # + leg * 6 + j: 1 where the joint has a finite position limit
N_PARAM = _at
X_ST = _rows(8)  # the pattern's state (x, y, xd, yd, xdd, ydd, p, q)
X_CP = _rows(3)  # c_plan
X_SOLE = _rows(6)  # + leg * 3 + a
X_VS = _rows(6)
X_AS = _rows(6)
X_PT = _rows(3)  # the trunk origin
X_ACT = _rows(1)  # 1: the placement still iterates
X_RES = _rows(4)  # the COM residual r0, r1, r2 and its largest |r|
X_FAIL = _rows(2)  # + leg: 1 where its |cos theta_4| > 1 at the last evaluation
X_SC = _rows(36)  # + leg * 18 + r * 6 + j (r: sin, cos, (X, Y, c4, d0, d1, d2))
X_H = _rows(36)  # + leg * 18 + j * 3 + a
X_P = _rows(36)  # + leg * 18 + i * 3 + a
X_W = _rows(36)
X_C = _rows(36)
X_G = _rows(18)  # + leg * 9 + a * 3 + j
X_A = _rows(9)  # + a * 3 + b
X_R = _rows(108)  # + leg * 54 + i * 9 + a * 3 + b
X_QD = _rows(12)  # + leg * 6 + j
X_QDD = _rows(12)
X_OM = _rows(36)  # + leg * 18 + i * 3 + a
X_AL = _rows(36)
X_ACC = _rows(36)
X_FB = _rows(36)
X_MOM = _rows(36)
X_WR = _rows(12)  # + leg * 6 + c
X_TAU = _rows(12)
X_TRK = _rows(6)  # v_t, a_t
X_FM = _rows(6)  # F0, F1, F2, M0, M1, M2: the total wrench (summed link by link)
X_B = _rows(3)  # the trunk acceleration's right-hand side (summed leg by leg)
X_DRV = _rows(7)  # the drives' sums (p_bus, p_clip, utilisations; joint by joint)
X_SHARE = _rows(1)  # the left sole's share of the ground wrench
X_ISQ = _rows(12)  # + leg * 6 + j
X_IPR = _rows(12)
X_DT = _rows(1)  # the step since the sample before
X_I0 = _rows(1)  # 1 after the first sample (the currents' integral starts there)
X_UPOS = _rows(1)  # the position limits' utilisation (the largest excess of a limit)
X_T = _rows(1)  # the sample's time
X_ZD = _rows(1)  # the ZMP's distance outside its region (MB_ZMP)
X_LS = _rows(N_LANE)  # + C_*: the lane's state between samples
N_ROWS = _at
del _at


@nb.njit(**_JIT)
def eligible(legf, nj):
    """Whether a problem's candidates may take the lanes' pass (module docstring)."""
    if nj != 12:
        return False
    for leg in range(2):
        if not (legf[leg, L_CANONICAL] > 0.0 and legf[leg, L_MASS] > 0.0):
            return False
        if legf[leg, L_BACKWARD] > 0.0:
            return False
    return True


@nb.njit(**_JIT)
def fill_params(X, scal, legf, pos, lcom, lmass, linertia, cols, jp, jr):
    """The parameter rows of X, the same in every lane."""
    for ln in range(LANES):
        for a in range(N_SCAL):
            X[(P_SCAL + a) * LANES + ln] = scal[a]
        for leg in range(2):
            for a in range(N_LEGF):
                X[(P_LEGF + leg * N_LEGF + a) * LANES + ln] = legf[leg, a]
            for i in range(6):
                X[(P_MASS + leg * 6 + i) * LANES + ln] = lmass[leg, i]
                for a in range(3):
                    X[(P_POS + (leg * 6 + i) * 3 + a) * LANES + ln] = pos[leg, i, a]
                    X[(P_COM + (leg * 6 + i) * 3 + a) * LANES + ln] = lcom[leg, i, a]
                    for b in range(3):
                        X[(P_INER + (leg * 6 + i) * 9 + a * 3 + b) * LANES + ln] = linertia[
                            leg, i, a, b
                        ]
                col = cols[leg, i]
                for r in range(N_JP):
                    X[(P_JP + (leg * 6 + i) * N_JP + r) * LANES + ln] = jp[r, col]
                for r in range(N_JR):
                    X[(P_JR + (leg * 6 + i) * N_JR + r) * LANES + ln] = jr[r, col]
                limited = math.isfinite(jp[J_LOWER, col]) or math.isfinite(jp[J_UPPER, col])
                X[(P_LIM + leg * 6 + i) * LANES + ln] = 1.0 if limited else 0.0


# ---------------------------------------------------------------------------------------
# The placement (physical._place): one evaluation of both legs, then Newton's step.


@nb.njit(**_INLINE)
def _ik(X, ln, leg):
    """physical._ik of leg ``leg`` at the trunk origin X_PT; True where |cos theta_4| > 1."""
    b = P_LEGF + leg * N_LEGF
    so = X_SOLE + 3 * leg
    d0 = (
        X[(so) * LANES + ln]
        + X[(b + L_CF_ANKLE) * LANES + ln]
        - (X[(X_PT) * LANES + ln] + X[(b + L_CF_HIP) * LANES + ln])
    )
    d1 = (
        X[(so + 1) * LANES + ln]
        + X[(b + L_CF_ANKLE + 1) * LANES + ln]
        - (X[(X_PT + 1) * LANES + ln] + X[(b + L_CF_HIP + 1) * LANES + ln])
    )
    d2 = (
        X[(so + 2) * LANES + ln]
        + X[(b + L_CF_ANKLE + 2) * LANES + ln]
        - (X[(X_PT + 2) * LANES + ln] + X[(b + L_CF_HIP + 2) * LANES + ln])
    )
    c4, s4, s2, c2, s3, c3, Xq, Y, h11, h12, h20, h21, h22, h30, h31, h32 = _ik_closed(
        d0, d1, d2, X[(b + L_L1) * LANES + ln], X[(b + L_L2) * LANES + ln]
    )
    bad = not abs(c4) <= 1.0
    sc = X_SC + leg * 18
    X[(sc + 0) * LANES + ln] = 0.0
    X[(sc + 6) * LANES + ln] = 1.0
    X[(sc + 1) * LANES + ln] = s2
    X[(sc + 7) * LANES + ln] = c2
    X[(sc + 2) * LANES + ln] = s3
    X[(sc + 8) * LANES + ln] = c3
    X[(sc + 3) * LANES + ln] = s4
    X[(sc + 9) * LANES + ln] = c4
    X[(sc + 4) * LANES + ln] = -(s3 * c4 + c3 * s4)
    X[(sc + 10) * LANES + ln] = c3 * c4 - s3 * s4
    X[(sc + 5) * LANES + ln] = -s2
    X[(sc + 11) * LANES + ln] = c2
    X[(sc + 12) * LANES + ln] = Xq
    X[(sc + 13) * LANES + ln] = Y
    X[(sc + 14) * LANES + ln] = c4
    X[(sc + 15) * LANES + ln] = d0
    X[(sc + 16) * LANES + ln] = d1
    X[(sc + 17) * LANES + ln] = d2
    sg = b + L_SIGNS
    _put_h(X, ln, leg, 0, 0.0, 0.0, 0.0, X[(sg) * LANES + ln])
    _put_h(X, ln, leg, 1, 0.0, h11, h12, X[(sg + 1) * LANES + ln])
    _put_h(X, ln, leg, 2, h20, h21, h22, X[(sg + 2) * LANES + ln])
    _put_h(X, ln, leg, 3, h30, h31, h32, X[(sg + 3) * LANES + ln])
    _put_h(X, ln, leg, 4, -(h20 + h30), -(h21 + h31), -(h22 + h32), X[(sg + 4) * LANES + ln])
    _put_h(X, ln, leg, 5, -0.0, -h11, -h12, X[(sg + 5) * LANES + ln])
    return bad


@nb.njit(**_INLINE)
def _put_h(X, ln, leg, j, h0, h1, h2, sign):
    """Row j of H (physical._ik: negated where the joint's sign is negative; row 0 never)."""
    h = X_H + leg * 18 + j * 3
    neg = sign < 0.0 and j > 0
    X[(h) * LANES + ln] = -h0 if neg else h0
    X[(h + 1) * LANES + ln] = -h1 if neg else h1
    X[(h + 2) * LANES + ln] = -h2 if neg else h2


@nb.njit(**_INLINE)
def _canonical_sc(X, ln, leg):
    """physical._canonical_sc from X's sc rows."""
    sc = X_SC + leg * 18
    s2 = X[(sc + 1) * LANES + ln]
    c2 = X[(sc + 7) * LANES + ln]
    s3 = X[(sc + 2) * LANES + ln]
    c3 = X[(sc + 8) * LANES + ln]
    s4 = X[(sc + 3) * LANES + ln]
    c4 = X[(sc + 9) * LANES + ln]
    return s2, c2, s3, c3, s3 * c4 + c3 * s4, c3 * c4 - s3 * s4


@nb.njit(**_INLINE)
def _fk_link(X, ln, leg, i, q, prev):
    """Link i of physical._fk_canonical (with the COMs): its origin, axis and COM into X;
    q its sines and cosines (:func:`_canonical_sc`), prev (p0, p1, p2, sx, cx, sb, cb) the
    link before's origin and rotation; returns this link's."""
    s2, c2, s3, c3, s34, c34 = q
    p0, p1, p2, psx, pcx, psb, pcb = prev
    sx, cx, sb, cb = _link_sc(i, s2, c2, s3, c3, s34, c34)
    ps = P_POS + (leg * 6 + i) * 3
    if i == 0:
        p0 = X[(ps) * LANES + ln]
        p1 = X[(ps + 1) * LANES + ln]
        p2 = X[(ps + 2) * LANES + ln]
    else:
        e0, e1, e2 = _rxry(
            psx,
            pcx,
            psb,
            pcb,
            X[(ps) * LANES + ln],
            X[(ps + 1) * LANES + ln],
            X[(ps + 2) * LANES + ln],
        )
        p0 += e0
        p1 += e1
        p2 += e2
    o = leg * 18 + i * 3
    X[(X_P + o) * LANES + ln] = p0
    X[(X_P + o + 1) * LANES + ln] = p1
    X[(X_P + o + 2) * LANES + ln] = p2
    sign = X[(P_LEGF + leg * N_LEGF + L_SIGNS + i) * LANES + ln]
    if i == 0:
        X[(X_W + o) * LANES + ln] = 0.0
        X[(X_W + o + 1) * LANES + ln] = 0.0
        X[(X_W + o + 2) * LANES + ln] = sign
    elif i == 1 or i == 5:
        X[(X_W + o) * LANES + ln] = sign
        X[(X_W + o + 1) * LANES + ln] = 0.0
        X[(X_W + o + 2) * LANES + ln] = 0.0
    else:
        X[(X_W + o) * LANES + ln] = 0.0
        X[(X_W + o + 1) * LANES + ln] = sign * cx
        X[(X_W + o + 2) * LANES + ln] = sign * sx
    cm = P_COM + (leg * 6 + i) * 3
    e0, e1, e2 = _rxry(
        sx, cx, sb, cb, X[(cm) * LANES + ln], X[(cm + 1) * LANES + ln], X[(cm + 2) * LANES + ln]
    )
    X[(X_C + o) * LANES + ln] = p0 + e0
    X[(X_C + o + 1) * LANES + ln] = p1 + e1
    X[(X_C + o + 2) * LANES + ln] = p2 + e2
    return p0, p1, p2, sx, cx, sb, cb


@nb.njit(**_INLINE)
def _fk(X, ln, leg):
    """physical._fk_canonical of leg ``leg`` (with the COMs; the sole's pose, which nothing
    reads, left out)."""
    q = _canonical_sc(X, ln, leg)
    prev = (0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0)
    prev = _fk_link(X, ln, leg, 0, q, prev)
    prev = _fk_link(X, ln, leg, 1, q, prev)
    prev = _fk_link(X, ln, leg, 2, q, prev)
    prev = _fk_link(X, ln, leg, 3, q, prev)
    prev = _fk_link(X, ln, leg, 4, q, prev)
    _fk_link(X, ln, leg, 5, q, prev)


@nb.njit(**_INLINE)
def _com_add(X, ln, leg, i, c):
    """c + m_i c_i of link i (the placement's COM sum, physical._place)."""
    m = X[(P_MASS + leg * 6 + i) * LANES + ln]
    o = X_C + leg * 18 + i * 3
    return (
        c[0] + m * X[(o) * LANES + ln],
        c[1] + m * X[(o + 1) * LANES + ln],
        c[2] + m * X[(o + 2) * LANES + ln],
    )


@nb.njit(**_INLINE)
def _com_leg(X, ln, leg, c):
    c = _com_add(X, ln, leg, 0, c)
    c = _com_add(X, ln, leg, 1, c)
    c = _com_add(X, ln, leg, 2, c)
    c = _com_add(X, ln, leg, 3, c)
    c = _com_add(X, ln, leg, 4, c)
    return _com_add(X, ln, leg, 5, c)


@nb.njit(**_INLINE)
def _gain_j(X, ln, leg, j, inv_mass, acc):
    """Joint j of physical._gain's loop (j from 5 down to 1): acc (bx, by, bz, mb, g4, g5)
    in, out; columns 0-2 of G written at j = 1-3."""
    bx, by, bz, mb, g40, g41, g42, g50, g51, g52 = acc
    m = X[(P_MASS + leg * 6 + j) * LANES + ln]
    o = leg * 18 + j * 3
    bx += m * X[(X_C + o) * LANES + ln]
    by += m * X[(X_C + o + 1) * LANES + ln]
    bz += m * X[(X_C + o + 2) * LANES + ln]
    mb += m
    lx = bx - mb * X[(X_P + o) * LANES + ln]
    ly = by - mb * X[(X_P + o + 1) * LANES + ln]
    lz = bz - mb * X[(X_P + o + 2) * LANES + ln]
    g0, g1, g2 = _cross(
        X[(X_W + o) * LANES + ln],
        X[(X_W + o + 1) * LANES + ln],
        X[(X_W + o + 2) * LANES + ln],
        lx,
        ly,
        lz,
    )
    g0 *= inv_mass
    g1 *= inv_mass
    g2 *= inv_mass
    if j == 5:
        g50, g51, g52 = g0, g1, g2
    elif j == 4:
        g40, g41, g42 = g0, g1, g2
    else:
        sg = P_LEGF + leg * N_LEGF + L_SIGNS
        k = X[(sg + j) * LANES + ln] * (
            X[(sg + 5) * LANES + ln] if j == 1 else X[(sg + 4) * LANES + ln]
        )
        d0, d1, d2 = (g50, g51, g52) if j == 1 else (g40, g41, g42)
        G = X_G + leg * 9
        X[(G + j - 1) * LANES + ln] = g0 - k * d0
        X[(G + 3 + j - 1) * LANES + ln] = g1 - k * d1
        X[(G + 6 + j - 1) * LANES + ln] = g2 - k * d2
    return bx, by, bz, mb, g40, g41, g42, g50, g51, g52


@nb.njit(**_INLINE)
def _gain(X, ln, leg, inv_mass):
    acc = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    acc = _gain_j(X, ln, leg, 5, inv_mass, acc)
    acc = _gain_j(X, ln, leg, 4, inv_mass, acc)
    acc = _gain_j(X, ln, leg, 3, inv_mass, acc)
    acc = _gain_j(X, ln, leg, 2, inv_mass, acc)
    _gain_j(X, ln, leg, 1, inv_mass, acc)


@nb.njit(**_INLINE)
def _a_sub(X, ln, leg, a, b):
    """A[a, b] -= (G H[1:4])[a, b] of leg ``leg`` (physical._place)."""
    G = X_G + leg * 9 + a * 3
    H = X_H + leg * 18 + b
    X[(X_A + a * 3 + b) * LANES + ln] -= (
        X[(G) * LANES + ln] * X[(H + 3) * LANES + ln]
        + X[(G + 1) * LANES + ln] * X[(H + 6) * LANES + ln]
        + X[(G + 2) * LANES + ln] * X[(H + 9) * LANES + ln]
    )


@nb.njit(**_INLINE)
def _a_leg(X, ln, leg):
    _a_sub(X, ln, leg, 0, 0)
    _a_sub(X, ln, leg, 0, 1)
    _a_sub(X, ln, leg, 0, 2)
    _a_sub(X, ln, leg, 1, 0)
    _a_sub(X, ln, leg, 1, 1)
    _a_sub(X, ln, leg, 1, 2)
    _a_sub(X, ln, leg, 2, 0)
    _a_sub(X, ln, leg, 2, 1)
    _a_sub(X, ln, leg, 2, 2)


@nb.njit(**_INLINE)
def _leg_pose(X, ln, leg):
    """A leg's IK and chain pose at X_PT (X_FAIL + leg: 1 where it cannot reach)."""
    bad = _ik(X, ln, leg)
    _fk(X, ln, leg)
    X[(X_FAIL + leg) * LANES + ln] = 1.0 if bad else 0.0


@nb.njit(**_INLINE)
def _residual(X, ln):
    """The whole-body COM's residual (X_RES: r0, r1, r2, max |r|), both legs posed; A = I."""
    mass = X[(P_SCAL + S_BODY_MASS) * LANES + ln]
    inv_mass = 1.0 / mass
    mu = X[(P_SCAL + S_UPPER_MASS) * LANES + ln]
    uc = P_SCAL + S_UPPER_COM
    c = (
        mu * X[(uc) * LANES + ln] + mass * X[(X_PT) * LANES + ln],
        mu * X[(uc + 1) * LANES + ln] + mass * X[(X_PT + 1) * LANES + ln],
        mu * X[(uc + 2) * LANES + ln] + mass * X[(X_PT + 2) * LANES + ln],
    )
    c = _com_leg(X, ln, 0, c)
    c = _com_leg(X, ln, 1, c)
    r0 = X[(X_CP) * LANES + ln] - c[0] * inv_mass
    r1 = X[(X_CP + 1) * LANES + ln] - c[1] * inv_mass
    r2 = X[(X_CP + 2) * LANES + ln] - c[2] * inv_mass
    X[(X_RES) * LANES + ln] = r0
    X[(X_RES + 1) * LANES + ln] = r1
    X[(X_RES + 2) * LANES + ln] = r2
    X[(X_RES + 3) * LANES + ln] = max(abs(r0), abs(r1), abs(r2))
    X[(X_A) * LANES + ln] = 1.0
    X[(X_A + 1) * LANES + ln] = 0.0
    X[(X_A + 2) * LANES + ln] = 0.0
    X[(X_A + 3) * LANES + ln] = 0.0
    X[(X_A + 4) * LANES + ln] = 1.0
    X[(X_A + 5) * LANES + ln] = 0.0
    X[(X_A + 6) * LANES + ln] = 0.0
    X[(X_A + 7) * LANES + ln] = 0.0
    X[(X_A + 8) * LANES + ln] = 1.0


@nb.njit(**_INLINE)
def _leg_gain(X, ln, leg):
    """A leg's COM gain G and its terms of A."""
    inv_mass = 1.0 / X[(P_SCAL + S_BODY_MASS) * LANES + ln]
    _gain(X, ln, leg, inv_mass)
    _a_leg(X, ln, leg)


@nb.njit(**_JIT)
def evaluate(X, L):
    """One evaluation of physical._place's Newton at X_PT in every lane: both legs' IK and
    chain pose, the COM residual (X_RES), the gains G and A; X_FAIL where a leg cannot
    reach. Five loops over the lanes (one would be too large for LLVM to vectorise)."""
    for ln in range(L):
        _leg_pose(X, ln, 0)
    for ln in range(L):
        _leg_pose(X, ln, 1)
    for ln in range(L):
        _residual(X, ln)
    for ln in range(L):
        _leg_gain(X, ln, 0)
    for ln in range(L):
        _leg_gain(X, ln, 1)


@nb.njit(**_INLINE)
def _solve3(X, ln, b0, b1, b2):
    """physical._solve3 with A from X's rows."""
    A = X_A
    c00, c01, c02 = _cross(
        X[(A + 1) * LANES + ln],
        X[(A + 4) * LANES + ln],
        X[(A + 7) * LANES + ln],
        X[(A + 2) * LANES + ln],
        X[(A + 5) * LANES + ln],
        X[(A + 8) * LANES + ln],
    )
    c10, c11, c12 = _cross(
        X[(A + 2) * LANES + ln],
        X[(A + 5) * LANES + ln],
        X[(A + 8) * LANES + ln],
        X[(A) * LANES + ln],
        X[(A + 3) * LANES + ln],
        X[(A + 6) * LANES + ln],
    )
    c20, c21, c22 = _cross(
        X[(A) * LANES + ln],
        X[(A + 3) * LANES + ln],
        X[(A + 6) * LANES + ln],
        X[(A + 1) * LANES + ln],
        X[(A + 4) * LANES + ln],
        X[(A + 7) * LANES + ln],
    )
    idet = 1.0 / (
        X[(A) * LANES + ln] * c00 + X[(A + 3) * LANES + ln] * c01 + X[(A + 6) * LANES + ln] * c02
    )
    return (
        (c00 * b0 + c01 * b1 + c02 * b2) * idet,
        (c10 * b0 + c11 * b1 + c12 * b2) * idet,
        (c20 * b0 + c21 * b1 + c22 * b2) * idet,
    )


@nb.njit(**_INLINE)
def _step(X, ln):
    """Newton's step of the lanes still iterating."""
    u0, u1, u2 = _solve3(
        X, ln, X[(X_RES) * LANES + ln], X[(X_RES + 1) * LANES + ln], X[(X_RES + 2) * LANES + ln]
    )
    act = X[(X_ACT) * LANES + ln] > 0.0
    X[(X_PT) * LANES + ln] = X[(X_PT) * LANES + ln] + u0 if act else X[(X_PT) * LANES + ln]
    X[(X_PT + 1) * LANES + ln] = (
        X[(X_PT + 1) * LANES + ln] + u1 if act else X[(X_PT + 1) * LANES + ln]
    )
    X[(X_PT + 2) * LANES + ln] = (
        X[(X_PT + 2) * LANES + ln] + u2 if act else X[(X_PT + 2) * LANES + ln]
    )


@nb.njit(**_INLINE)
def _put_r(X, ln, leg, i, q):
    """Link i's frame Rx Ry into X_R (physical._put_rxry)."""
    s2, c2, s3, c3, s34, c34 = q
    s, c, sb, cb = _link_sc(i, s2, c2, s3, c3, s34, c34)
    R = X_R + leg * 54 + i * 9
    X[(R) * LANES + ln] = cb
    X[(R + 1) * LANES + ln] = 0.0
    X[(R + 2) * LANES + ln] = sb
    X[(R + 3) * LANES + ln] = s * sb
    X[(R + 4) * LANES + ln] = c
    X[(R + 5) * LANES + ln] = -s * cb
    X[(R + 6) * LANES + ln] = -c * sb
    X[(R + 7) * LANES + ln] = s
    X[(R + 8) * LANES + ln] = c * cb


@nb.njit(**_INLINE)
def _frames(X, ln):
    """Both legs' link frames once placed (physical._rot_canonical; link 0 never read)."""
    for_leg0 = _canonical_sc(X, ln, 0)
    _put_r(X, ln, 0, 1, for_leg0)
    _put_r(X, ln, 0, 2, for_leg0)
    _put_r(X, ln, 0, 3, for_leg0)
    _put_r(X, ln, 0, 4, for_leg0)
    _put_r(X, ln, 0, 5, for_leg0)
    for_leg1 = _canonical_sc(X, ln, 1)
    _put_r(X, ln, 1, 1, for_leg1)
    _put_r(X, ln, 1, 2, for_leg1)
    _put_r(X, ln, 1, 3, for_leg1)
    _put_r(X, ln, 1, 4, for_leg1)
    _put_r(X, ln, 1, 5, for_leg1)


# ---------------------------------------------------------------------------------------
# The motion, wrenches and torques (physical._dynamics).


@nb.njit(**_INLINE)
def _gh_term(X, ln, leg, j, b):
    """b - G[:, j] (H[j + 1] . v_sole) (the trunk's velocity's right-hand side)."""
    H = X_H + leg * 18 + (j + 1) * 3
    vs = X_VS + leg * 3
    hv = (
        X[(H) * LANES + ln] * X[(vs) * LANES + ln]
        + X[(H + 1) * LANES + ln] * X[(vs + 1) * LANES + ln]
        + X[(H + 2) * LANES + ln] * X[(vs + 2) * LANES + ln]
    )
    G = X_G + leg * 9 + j
    return (
        b[0] - X[(G) * LANES + ln] * hv,
        b[1] - X[(G + 3) * LANES + ln] * hv,
        b[2] - X[(G + 6) * LANES + ln] * hv,
    )


@nb.njit(**_INLINE)
def _qd_row(X, ln, leg, j, u0, u1, u2):
    H = X_H + leg * 18 + j * 3
    X[(X_QD + leg * 6 + j) * LANES + ln] = (
        X[(H) * LANES + ln] * u0 + X[(H + 1) * LANES + ln] * u1 + X[(H + 2) * LANES + ln] * u2
    )


@nb.njit(**_INLINE)
def _qd_leg(X, ln, leg, vt0, vt1, vt2):
    vs = X_VS + leg * 3
    u0 = X[(vs) * LANES + ln] - vt0
    u1 = X[(vs + 1) * LANES + ln] - vt1
    u2 = X[(vs + 2) * LANES + ln] - vt2
    _qd_row(X, ln, leg, 0, u0, u1, u2)
    _qd_row(X, ln, leg, 1, u0, u1, u2)
    _qd_row(X, ln, leg, 2, u0, u1, u2)
    _qd_row(X, ln, leg, 3, u0, u1, u2)
    _qd_row(X, ln, leg, 4, u0, u1, u2)
    _qd_row(X, ln, leg, 5, u0, u1, u2)


@nb.njit(**_INLINE)
def _qdd_closed(X, ln, leg, vt0, vt1, vt2):
    """physical._qdd_closed of leg ``leg`` at the trunk velocity vt."""
    vs = X_VS + leg * 3
    acs = X_AS + leg * 3
    v0 = X[(vs) * LANES + ln] - vt0
    v1 = X[(vs + 1) * LANES + ln] - vt1
    v2 = X[(vs + 2) * LANES + ln] - vt2
    a0 = X[(acs) * LANES + ln]
    a1 = X[(acs + 1) * LANES + ln]
    a2 = X[(acs + 2) * LANES + ln]
    b = P_LEGF + leg * N_LEGF
    sc = X_SC + leg * 18
    th2dd, th3dd, th4dd = _qdd_angles(
        X[(sc + 15) * LANES + ln],
        X[(sc + 16) * LANES + ln],
        X[(sc + 17) * LANES + ln],
        X[(sc + 9) * LANES + ln],
        X[(sc + 3) * LANES + ln],
        v0,
        v1,
        v2,
        a0,
        a1,
        a2,
        X[(b + L_L1) * LANES + ln],
        X[(b + L_L2) * LANES + ln],
    )
    sg = b + L_SIGNS
    q = X_QDD + leg * 6
    X[(q) * LANES + ln] = 0.0
    X[(q + 1) * LANES + ln] = X[(sg + 1) * LANES + ln] * th2dd
    X[(q + 2) * LANES + ln] = X[(sg + 2) * LANES + ln] * th3dd
    X[(q + 3) * LANES + ln] = X[(sg + 3) * LANES + ln] * th4dd
    X[(q + 4) * LANES + ln] = X[(sg + 4) * LANES + ln] * -(th3dd + th4dd)
    X[(q + 5) * LANES + ln] = X[(sg + 5) * LANES + ln] * -th2dd


@nb.njit(**_INLINE)
def _bias_link(X, ln, leg, i, acc):
    """Link i (1-5) of physical._rates_bias: acc (om, al, ap) in, out."""
    om0, om1, om2, al0, al1, al2, ap0, ap1, ap2 = acc
    o = leg * 18 + i * 3
    if i > 1:
        d0 = X[(X_P + o) * LANES + ln] - X[(X_P + o - 3) * LANES + ln]
        d1 = X[(X_P + o + 1) * LANES + ln] - X[(X_P + o - 2) * LANES + ln]
        d2 = X[(X_P + o + 2) * LANES + ln] - X[(X_P + o - 1) * LANES + ln]
        x0, x1, x2 = _cross(al0, al1, al2, d0, d1, d2)
        y0, y1, y2 = _cross(om0, om1, om2, d0, d1, d2)
        z0, z1, z2 = _cross(om0, om1, om2, y0, y1, y2)
        ap0 += x0 + z0
        ap1 += x1 + z1
        ap2 += x2 + z2
    qd = X[(X_QD + leg * 6 + i) * LANES + ln]
    wq0 = X[(X_W + o) * LANES + ln] * qd
    wq1 = X[(X_W + o + 1) * LANES + ln] * qd
    wq2 = X[(X_W + o + 2) * LANES + ln] * qd
    x0, x1, x2 = _cross(om0, om1, om2, wq0, wq1, wq2)
    al0 += x0
    al1 += x1
    al2 += x2
    om0 += wq0
    om1 += wq1
    om2 += wq2
    r0 = X[(X_C + o) * LANES + ln] - X[(X_P + o) * LANES + ln]
    r1 = X[(X_C + o + 1) * LANES + ln] - X[(X_P + o + 1) * LANES + ln]
    r2 = X[(X_C + o + 2) * LANES + ln] - X[(X_P + o + 2) * LANES + ln]
    x0, x1, x2 = _cross(al0, al1, al2, r0, r1, r2)
    y0, y1, y2 = _cross(om0, om1, om2, r0, r1, r2)
    z0, z1, z2 = _cross(om0, om1, om2, y0, y1, y2)
    X[(X_ACC + o) * LANES + ln] = ap0 + x0 + z0
    X[(X_ACC + o + 1) * LANES + ln] = ap1 + x1 + z1
    X[(X_ACC + o + 2) * LANES + ln] = ap2 + x2 + z2
    X[(X_OM + o) * LANES + ln] = om0
    X[(X_OM + o + 1) * LANES + ln] = om1
    X[(X_OM + o + 2) * LANES + ln] = om2
    X[(X_AL + o) * LANES + ln] = al0
    X[(X_AL + o + 1) * LANES + ln] = al1
    X[(X_AL + o + 2) * LANES + ln] = al2
    return om0, om1, om2, al0, al1, al2, ap0, ap1, ap2


@nb.njit(**_INLINE)
def _rates_bias(X, ln, leg):
    o = X_ACC + leg * 18
    X[(o) * LANES + ln] = 0.0
    X[(o + 1) * LANES + ln] = 0.0
    X[(o + 2) * LANES + ln] = 0.0
    acc = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    acc = _bias_link(X, ln, leg, 1, acc)
    acc = _bias_link(X, ln, leg, 2, acc)
    acc = _bias_link(X, ln, leg, 3, acc)
    acc = _bias_link(X, ln, leg, 4, acc)
    _bias_link(X, ln, leg, 5, acc)


@nb.njit(**_INLINE)
def _accc_term(X, ln, leg, i, b, inv_mass):
    """b - (m_i / m) accc_i (the trunk's acceleration's right-hand side)."""
    m = X[(P_MASS + leg * 6 + i) * LANES + ln] * inv_mass
    o = X_ACC + leg * 18 + i * 3
    return (
        b[0] - m * X[(o) * LANES + ln],
        b[1] - m * X[(o + 1) * LANES + ln],
        b[2] - m * X[(o + 2) * LANES + ln],
    )


@nb.njit(**_INLINE)
def _gq_term(X, ln, leg, j, b):
    """b - G[:, j] qdd_{j+1}."""
    G = X_G + leg * 9 + j
    q = X[(X_QDD + leg * 6 + j + 1) * LANES + ln]
    return (
        b[0] - X[(G) * LANES + ln] * q,
        b[1] - X[(G + 3) * LANES + ln] * q,
        b[2] - X[(G + 6) * LANES + ln] * q,
    )


@nb.njit(**_INLINE)
def _acc_leg(X, ln, leg, b, inv_mass):
    """The trunk acceleration's right-hand side, leg ``leg``'s terms (physical._dynamics)."""
    _rates_bias(X, ln, leg)
    b = _accc_term(X, ln, leg, 0, b, inv_mass)
    b = _accc_term(X, ln, leg, 1, b, inv_mass)
    b = _accc_term(X, ln, leg, 2, b, inv_mass)
    b = _accc_term(X, ln, leg, 3, b, inv_mass)
    b = _accc_term(X, ln, leg, 4, b, inv_mass)
    b = _accc_term(X, ln, leg, 5, b, inv_mass)
    b = _gq_term(X, ln, leg, 0, b)
    b = _gq_term(X, ln, leg, 1, b)
    return _gq_term(X, ln, leg, 2, b)


@nb.njit(**_INLINE)
def _qdd_row(X, ln, leg, j, at0, at1, at2):
    H = X_H + leg * 18 + j * 3
    q = X_QDD + leg * 6 + j
    X[(q) * LANES + ln] -= (
        X[(H) * LANES + ln] * at0 + X[(H + 1) * LANES + ln] * at1 + X[(H + 2) * LANES + ln] * at2
    )


@nb.njit(**_INLINE)
def _qdd_leg(X, ln, leg, at0, at1, at2):
    _qdd_row(X, ln, leg, 0, at0, at1, at2)
    _qdd_row(X, ln, leg, 1, at0, at1, at2)
    _qdd_row(X, ln, leg, 2, at0, at1, at2)
    _qdd_row(X, ln, leg, 3, at0, at1, at2)
    _qdd_row(X, ln, leg, 4, at0, at1, at2)
    _qdd_row(X, ln, leg, 5, at0, at1, at2)


@nb.njit(**_INLINE)
def _add_link(X, ln, leg, i, acc):
    """Link i (1-5) of physical._rates_add: acc (al, ap) in, out."""
    al0, al1, al2, ap0, ap1, ap2 = acc
    o = leg * 18 + i * 3
    if i > 1:
        x0, x1, x2 = _cross(
            al0,
            al1,
            al2,
            X[(X_P + o) * LANES + ln] - X[(X_P + o - 3) * LANES + ln],
            X[(X_P + o + 1) * LANES + ln] - X[(X_P + o - 2) * LANES + ln],
            X[(X_P + o + 2) * LANES + ln] - X[(X_P + o - 1) * LANES + ln],
        )
        ap0 += x0
        ap1 += x1
        ap2 += x2
    qdd = X[(X_QDD + leg * 6 + i) * LANES + ln]
    al0 += X[(X_W + o) * LANES + ln] * qdd
    al1 += X[(X_W + o + 1) * LANES + ln] * qdd
    al2 += X[(X_W + o + 2) * LANES + ln] * qdd
    x0, x1, x2 = _cross(
        al0,
        al1,
        al2,
        X[(X_C + o) * LANES + ln] - X[(X_P + o) * LANES + ln],
        X[(X_C + o + 1) * LANES + ln] - X[(X_P + o + 1) * LANES + ln],
        X[(X_C + o + 2) * LANES + ln] - X[(X_P + o + 2) * LANES + ln],
    )
    X[(X_ACC + o) * LANES + ln] += ap0 + x0
    X[(X_ACC + o + 1) * LANES + ln] += ap1 + x1
    X[(X_ACC + o + 2) * LANES + ln] += ap2 + x2
    X[(X_AL + o) * LANES + ln] += al0
    X[(X_AL + o + 1) * LANES + ln] += al1
    X[(X_AL + o + 2) * LANES + ln] += al2
    return al0, al1, al2, ap0, ap1, ap2


@nb.njit(**_INLINE)
def _rates_add(X, ln, leg, at0, at1, at2):
    o = X_ACC + leg * 18
    X[(o) * LANES + ln] += at0
    X[(o + 1) * LANES + ln] += at1
    X[(o + 2) * LANES + ln] += at2
    acc = (0.0, 0.0, 0.0, at0, at1, at2)
    acc = _add_link(X, ln, leg, 1, acc)
    acc = _add_link(X, ln, leg, 2, acc)
    acc = _add_link(X, ln, leg, 3, acc)
    acc = _add_link(X, ln, leg, 4, acc)
    _add_link(X, ln, leg, 5, acc)


@nb.njit(**_INLINE)
def _wrench_link(X, ln, leg, bb, FM, grav):
    """Link bb's inertial wrench (fb, mom) and its sum into FM (F0..2, M0..2)."""
    F0, F1, F2, M0, M1, M2 = FM
    m = X[(P_MASS + leg * 6 + bb) * LANES + ln]
    o = leg * 18 + bb * 3
    f0 = m * X[(X_ACC + o) * LANES + ln]
    f1 = m * X[(X_ACC + o + 1) * LANES + ln]
    f2 = m * (X[(X_ACC + o + 2) * LANES + ln] + grav)
    y0, y1, y2 = _cross(
        X[(X_C + o) * LANES + ln] + X[(X_PT) * LANES + ln],
        X[(X_C + o + 1) * LANES + ln] + X[(X_PT + 1) * LANES + ln],
        X[(X_C + o + 2) * LANES + ln] + X[(X_PT + 2) * LANES + ln],
        f0,
        f1,
        f2,
    )
    X[(X_FB + o) * LANES + ln] = f0
    X[(X_FB + o + 1) * LANES + ln] = f1
    X[(X_FB + o + 2) * LANES + ln] = f2
    F0 += f0
    F1 += f1
    F2 += f2
    if bb == 0:
        X[(X_MOM + o) * LANES + ln] = y0
        X[(X_MOM + o + 1) * LANES + ln] = y1
        X[(X_MOM + o + 2) * LANES + ln] = y2
        return F0, F1, F2, M0 + y0, M1 + y1, M2 + y2
    R = X_R + leg * 54 + bb * 9
    r00 = X[(R) * LANES + ln]
    r01 = X[(R + 1) * LANES + ln]
    r02 = X[(R + 2) * LANES + ln]
    r10 = X[(R + 3) * LANES + ln]
    r11 = X[(R + 4) * LANES + ln]
    r12 = X[(R + 5) * LANES + ln]
    r20 = X[(R + 6) * LANES + ln]
    r21 = X[(R + 7) * LANES + ln]
    r22 = X[(R + 8) * LANES + ln]
    w0 = X[(X_OM + o) * LANES + ln]
    w1 = X[(X_OM + o + 1) * LANES + ln]
    w2 = X[(X_OM + o + 2) * LANES + ln]
    a0 = X[(X_AL + o) * LANES + ln]
    a1 = X[(X_AL + o + 1) * LANES + ln]
    a2 = X[(X_AL + o + 2) * LANES + ln]
    o0 = r00 * w0 + r10 * w1 + r20 * w2
    o1 = r01 * w0 + r11 * w1 + r21 * w2
    o2 = r02 * w0 + r12 * w1 + r22 * w2
    l0 = r00 * a0 + r10 * a1 + r20 * a2
    l1 = r01 * a0 + r11 * a1 + r21 * a2
    l2 = r02 * a0 + r12 * a1 + r22 * a2
    In = P_INER + (leg * 6 + bb) * 9
    i00 = X[(In) * LANES + ln]
    i01 = X[(In + 1) * LANES + ln]
    i02 = X[(In + 2) * LANES + ln]
    i10 = X[(In + 3) * LANES + ln]
    i11 = X[(In + 4) * LANES + ln]
    i12 = X[(In + 5) * LANES + ln]
    i20 = X[(In + 6) * LANES + ln]
    i21 = X[(In + 7) * LANES + ln]
    i22 = X[(In + 8) * LANES + ln]
    io0 = i00 * o0 + i01 * o1 + i02 * o2
    io1 = i10 * o0 + i11 * o1 + i12 * o2
    io2 = i20 * o0 + i21 * o1 + i22 * o2
    x0, x1, x2 = _cross(o0, o1, o2, io0, io1, io2)
    n0 = i00 * l0 + i01 * l1 + i02 * l2 + x0
    n1 = i10 * l0 + i11 * l1 + i12 * l2 + x1
    n2 = i20 * l0 + i21 * l1 + i22 * l2 + x2
    m0 = y0 + r00 * n0 + r01 * n1 + r02 * n2
    m1 = y1 + r10 * n0 + r11 * n1 + r12 * n2
    m2 = y2 + r20 * n0 + r21 * n1 + r22 * n2
    X[(X_MOM + o) * LANES + ln] = m0
    X[(X_MOM + o + 1) * LANES + ln] = m1
    X[(X_MOM + o + 2) * LANES + ln] = m2
    return F0, F1, F2, M0 + m0, M1 + m1, M2 + m2


@nb.njit(**_INLINE)
def _wrench_leg(X, ln, leg, at, FM, grav):
    _rates_add(X, ln, leg, at[0], at[1], at[2])
    FM = _wrench_link(X, ln, leg, 0, FM, grav)
    FM = _wrench_link(X, ln, leg, 1, FM, grav)
    FM = _wrench_link(X, ln, leg, 2, FM, grav)
    FM = _wrench_link(X, ln, leg, 3, FM, grav)
    FM = _wrench_link(X, ln, leg, 4, FM, grav)
    return _wrench_link(X, ln, leg, 5, FM, grav)


@nb.njit(**_INLINE)
def _tau_joint(X, ln, leg, j, acc, fg, gr):
    """Joint j (5 down to 0) of physical._dynamics' torque loop: acc (Fj, Nj) in, out."""
    Fj0, Fj1, Fj2, Nj0, Nj1, Nj2 = acc
    o = leg * 18 + j * 3
    Fj0 += X[(X_FB + o) * LANES + ln]
    Fj1 += X[(X_FB + o + 1) * LANES + ln]
    Fj2 += X[(X_FB + o + 2) * LANES + ln]
    Nj0 += X[(X_MOM + o) * LANES + ln]
    Nj1 += X[(X_MOM + o + 1) * LANES + ln]
    Nj2 += X[(X_MOM + o + 2) * LANES + ln]
    x0, x1, x2 = _cross(
        X[(X_P + o) * LANES + ln] + X[(X_PT) * LANES + ln],
        X[(X_P + o + 1) * LANES + ln] + X[(X_PT + 1) * LANES + ln],
        X[(X_P + o + 2) * LANES + ln] + X[(X_PT + 2) * LANES + ln],
        Fj0 - fg[0],
        Fj1 - fg[1],
        Fj2 - fg[2],
    )
    X[(X_TAU + leg * 6 + j) * LANES + ln] = (
        X[(X_W + o) * LANES + ln] * (Nj0 - gr[0] - x0)
        + X[(X_W + o + 1) * LANES + ln] * (Nj1 - gr[1] - x1)
        + X[(X_W + o + 2) * LANES + ln] * (Nj2 - gr[2] - x2)
    )
    return Fj0, Fj1, Fj2, Nj0, Nj1, Nj2


@nb.njit(**_INLINE)
def _ground_leg(X, ln, leg, sh, FM, nc):
    """Leg ``leg``'s share sh of the ground wrench (X_WR) and its joints' torques."""
    F0, F1, F2 = FM[0], FM[1], FM[2]
    fg0 = sh * F0
    fg1 = sh * F1
    fg2 = sh * F2
    so = X_SOLE + leg * 3
    x0, x1, x2 = _cross(
        X[(X_CP) * LANES + ln] - X[(so) * LANES + ln],
        X[(X_CP + 1) * LANES + ln] - X[(so + 1) * LANES + ln],
        X[(X_CP + 2) * LANES + ln] - X[(so + 2) * LANES + ln],
        fg0,
        fg1,
        fg2,
    )
    ng0 = sh * nc[0] + x0
    ng1 = sh * nc[1] + x1
    ng2 = sh * nc[2] + x2
    w = X_WR + leg * 6
    X[(w) * LANES + ln] = fg0
    X[(w + 1) * LANES + ln] = fg1
    X[(w + 2) * LANES + ln] = fg2
    X[(w + 3) * LANES + ln] = ng0
    X[(w + 4) * LANES + ln] = ng1
    X[(w + 5) * LANES + ln] = ng2
    y0, y1, y2 = _cross(
        X[(so) * LANES + ln], X[(so + 1) * LANES + ln], X[(so + 2) * LANES + ln], fg0, fg1, fg2
    )
    gr = (y0 + ng0, y1 + ng1, y2 + ng2)
    fg = (fg0, fg1, fg2)
    acc = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    acc = _tau_joint(X, ln, leg, 5, acc, fg, gr)
    acc = _tau_joint(X, ln, leg, 4, acc, fg, gr)
    acc = _tau_joint(X, ln, leg, 3, acc, fg, gr)
    acc = _tau_joint(X, ln, leg, 2, acc, fg, gr)
    acc = _tau_joint(X, ln, leg, 1, acc, fg, gr)
    _tau_joint(X, ln, leg, 0, acc, fg, gr)


@nb.njit(**_INLINE)
def _trunk_velocity(X, ln):
    """The trunk's velocity (X_TRK[:3]) and the joint speeds (physical._dynamics)."""
    b = (X[(X_ST + 2) * LANES + ln], X[(X_ST + 3) * LANES + ln], 0.0)
    b = _gh_term(X, ln, 0, 0, b)
    b = _gh_term(X, ln, 0, 1, b)
    b = _gh_term(X, ln, 0, 2, b)
    b = _gh_term(X, ln, 1, 0, b)
    b = _gh_term(X, ln, 1, 1, b)
    b = _gh_term(X, ln, 1, 2, b)
    vt0, vt1, vt2 = _solve3(X, ln, b[0], b[1], b[2])
    _qd_leg(X, ln, 0, vt0, vt1, vt2)
    _qd_leg(X, ln, 1, vt0, vt1, vt2)
    X[(X_TRK) * LANES + ln] = vt0
    X[(X_TRK + 1) * LANES + ln] = vt1
    X[(X_TRK + 2) * LANES + ln] = vt2
    X[(X_B) * LANES + ln] = X[(X_ST + 4) * LANES + ln]
    X[(X_B + 1) * LANES + ln] = X[(X_ST + 5) * LANES + ln]
    X[(X_B + 2) * LANES + ln] = 0.0


@nb.njit(**_INLINE)
def _leg_acceleration(X, ln, leg):
    """A leg's closed-form qdd at a still trunk and its terms of the trunk acceleration's
    right-hand side (X_B)."""
    inv_mass = 1.0 / X[(P_SCAL + S_BODY_MASS) * LANES + ln]
    vt0 = X[(X_TRK) * LANES + ln]
    vt1 = X[(X_TRK + 1) * LANES + ln]
    vt2 = X[(X_TRK + 2) * LANES + ln]
    _qdd_closed(X, ln, leg, vt0, vt1, vt2)
    b = (X[(X_B) * LANES + ln], X[(X_B + 1) * LANES + ln], X[(X_B + 2) * LANES + ln])
    b = _acc_leg(X, ln, leg, b, inv_mass)
    X[(X_B) * LANES + ln] = b[0]
    X[(X_B + 1) * LANES + ln] = b[1]
    X[(X_B + 2) * LANES + ln] = b[2]


@nb.njit(**_INLINE)
def _trunk_acceleration(X, ln):
    """The trunk's acceleration (X_TRK[3:]), the joints' qdd, the upper body's wrench (X_FM)."""
    upper_mass = X[(P_SCAL + S_UPPER_MASS) * LANES + ln]
    grav = X[(P_SCAL + S_G) * LANES + ln]
    at0, at1, at2 = _solve3(
        X, ln, X[(X_B) * LANES + ln], X[(X_B + 1) * LANES + ln], X[(X_B + 2) * LANES + ln]
    )
    X[(X_TRK + 3) * LANES + ln] = at0
    X[(X_TRK + 4) * LANES + ln] = at1
    X[(X_TRK + 5) * LANES + ln] = at2
    _qdd_leg(X, ln, 0, at0, at1, at2)
    _qdd_leg(X, ln, 1, at0, at1, at2)
    fu0 = upper_mass * at0
    fu1 = upper_mass * at1
    fu2 = upper_mass * (at2 + grav)
    uc = P_SCAL + S_UPPER_COM
    M0, M1, M2 = _cross(
        X[(X_PT) * LANES + ln] + X[(uc) * LANES + ln],
        X[(X_PT + 1) * LANES + ln] + X[(uc + 1) * LANES + ln],
        X[(X_PT + 2) * LANES + ln] + X[(uc + 2) * LANES + ln],
        fu0,
        fu1,
        fu2,
    )
    _put6(X, ln, X_FM, (fu0, fu1, fu2, M0, M1, M2))


@nb.njit(**_INLINE)
def _get6(X, ln, row):
    return (
        X[(row) * LANES + ln],
        X[(row + 1) * LANES + ln],
        X[(row + 2) * LANES + ln],
        X[(row + 3) * LANES + ln],
        X[(row + 4) * LANES + ln],
        X[(row + 5) * LANES + ln],
    )


@nb.njit(**_INLINE)
def _put6(X, ln, row, v):
    X[(row) * LANES + ln] = v[0]
    X[(row + 1) * LANES + ln] = v[1]
    X[(row + 2) * LANES + ln] = v[2]
    X[(row + 3) * LANES + ln] = v[3]
    X[(row + 4) * LANES + ln] = v[4]
    X[(row + 5) * LANES + ln] = v[5]


@nb.njit(**_INLINE)
def _leg_wrenches(X, ln, leg):
    """A leg's chain rates and its links' inertial wrenches, summed into X_FM."""
    grav = X[(P_SCAL + S_G) * LANES + ln]
    at = (X[(X_TRK + 3) * LANES + ln], X[(X_TRK + 4) * LANES + ln], X[(X_TRK + 5) * LANES + ln])
    _put6(X, ln, X_FM, _wrench_leg(X, ln, leg, at, _get6(X, ln, X_FM), grav))


@nb.njit(**_INLINE)
def _leg_torques(X, ln, leg):
    """A leg's share of the ground wrench (X_WR) and its joints' torques (X_TAU)."""
    FM = _get6(X, ln, X_FM)
    F0, F1, F2, M0, M1, M2 = FM
    x0, x1, x2 = _cross(
        X[(X_CP) * LANES + ln], X[(X_CP + 1) * LANES + ln], X[(X_CP + 2) * LANES + ln], F0, F1, F2
    )
    nc = (M0 - x0, M1 - x1, M2 - x2)
    share = X[(X_SHARE) * LANES + ln]
    _ground_leg(X, ln, leg, share if leg == 0 else 1.0 - share, FM, nc)


# ---------------------------------------------------------------------------------------
# The drives (physical._drives, every quantity computed: the lanes' pass reads the needed).


@nb.njit(**_INLINE)
def _drive(X, ln, leg, j, acc):
    """Joint j of leg ``leg`` in physical._drives: acc (p_bus, p_clip and the velocity,
    effort, motor speed, voltage and current utilisations) in, out; its current's square
    integral into X_ISQ."""
    p_bus, p_clip, u_vel, u_eff, u_om, u_u, u_i = acc
    jj = leg * 6 + j
    jp = P_JP + jj * N_JP
    jr = P_JR + jj * N_JR
    v = X[(X_QD + jj) * LANES + ln]
    tq = X[(X_TAU + jj) * LANES + ln]
    gear = X[(jp + J_N) * LANES + ln]
    om_m = gear * v
    moving = abs(v) > _QD_TOL
    if tq * v >= 0.0 or not moving:
        tm = tq * X[(jr + R_MOTOR) * LANES + ln]
    else:
        tm = tq * X[(jr + R_BRAKE) * LANES + ln]
    coul = 0.0
    if moving:
        coul = X[(jp + J_TC) * LANES + ln] * (1.0 if v > 0.0 else -1.0)
    tm = (
        tm
        + X[(jp + J_JM) * LANES + ln] * gear * X[(X_QDD + jj) * LANES + ln]
        + coul
        + X[(jp + J_FV) * LANES + ln] * om_m
    )
    cur = tm * X[(jr + R_KT) * LANES + ln]
    volt = X[(jp + J_RA) * LANES + ln] * cur + X[(jp + J_KB) * LANES + ln] * om_m
    pw = volt * cur
    p_bus += pw
    if pw > 0.0:
        p_clip += pw
    ip = X[(X_IPR + jj) * LANES + ln]
    inc = X[(X_DT) * LANES + ln] * (cur * cur + ip * ip)
    X[(X_ISQ + jj) * LANES + ln] = (
        X[(X_ISQ + jj) * LANES + ln] + inc
        if X[(X_I0) * LANES + ln] > 0.0
        else X[(X_ISQ + jj) * LANES + ln]
    )
    X[(X_IPR + jj) * LANES + ln] = cur
    u_vel = max(u_vel, abs(v) * X[(jr + R_VEL) * LANES + ln])
    u_eff = max(u_eff, abs(tq) * X[(jr + R_EFFORT) * LANES + ln])
    u_om = max(u_om, abs(om_m) * X[(jr + R_OMEGA) * LANES + ln])
    u_u = max(u_u, abs(volt) * X[(jr + R_U) * LANES + ln])
    u_i = max(u_i, abs(cur) * X[(jr + R_IPEAK) * LANES + ln])
    return p_bus, p_clip, u_vel, u_eff, u_om, u_u, u_i


@nb.njit(**_INLINE)
def _leg_drives(X, ln, leg):
    """A leg's drives (physical._drives), summed into X_DRV; after the right leg's, X_PB
    and X_UT."""
    if leg == 0:
        ninf = -np.inf
        acc = (0.0, 0.0, ninf, ninf, ninf, ninf, ninf)
    else:
        acc = (
            X[(X_DRV) * LANES + ln],
            X[(X_DRV + 1) * LANES + ln],
            X[(X_DRV + 2) * LANES + ln],
            X[(X_DRV + 3) * LANES + ln],
            X[(X_DRV + 4) * LANES + ln],
            X[(X_DRV + 5) * LANES + ln],
            X[(X_DRV + 6) * LANES + ln],
        )
    acc = _drive(X, ln, leg, 0, acc)
    acc = _drive(X, ln, leg, 1, acc)
    acc = _drive(X, ln, leg, 2, acc)
    acc = _drive(X, ln, leg, 3, acc)
    acc = _drive(X, ln, leg, 4, acc)
    acc = _drive(X, ln, leg, 5, acc)
    p_bus, p_clip, u_vel, u_eff, u_om, u_u, u_i = acc
    X[(X_DRV) * LANES + ln] = p_bus
    X[(X_DRV + 1) * LANES + ln] = p_clip
    X[(X_DRV + 2) * LANES + ln] = u_vel
    X[(X_DRV + 3) * LANES + ln] = u_eff
    X[(X_DRV + 4) * LANES + ln] = u_om
    X[(X_DRV + 5) * LANES + ln] = u_u
    X[(X_DRV + 6) * LANES + ln] = u_i


@nb.njit(**_JIT)
def motion(X, L):
    """physical._dynamics and physical._drives of every lane at its placed pose: qd, qdd,
    the trunk's motion, the links' and the ground's wrenches (X_FM: the total), the torques,
    the drives (X_DRV: the bus power, the clipped power, the velocity, effort, motor speed,
    voltage and current utilisations). Loops over the lanes small enough for LLVM to
    vectorise, in the scalar pass's order of the sums."""
    for ln in range(L):
        _frames(X, ln)
    for ln in range(L):
        _trunk_velocity(X, ln)
    for ln in range(L):
        _leg_acceleration(X, ln, 0)
    for ln in range(L):
        _leg_acceleration(X, ln, 1)
    for ln in range(L):
        _trunk_acceleration(X, ln)
    for ln in range(L):
        _leg_wrenches(X, ln, 0)
    for ln in range(L):
        _leg_wrenches(X, ln, 1)
    for ln in range(L):
        _leg_torques(X, ln, 0)
    for ln in range(L):
        _leg_torques(X, ln, 1)
    for ln in range(L):
        _leg_drives(X, ln, 0)
    for ln in range(L):
        _leg_drives(X, ln, 1)


@nb.njit(**_INLINE)
def _pos_joint(X, ln, leg, j, qa, u):
    """physical._drives' position utilisation u after joint j of leg ``leg`` at angle qa."""
    jp = P_JP + (leg * 6 + j) * N_JP
    m = max(u, max(qa - X[(jp + J_UPPER) * LANES + ln], X[(jp + J_LOWER) * LANES + ln] - qa))
    return m if X[(P_LIM + leg * 6 + j) * LANES + ln] > 0.0 else u


@nb.njit(**_INLINE)
def _pos_leg(X, ln, leg, u):
    """A leg's joint angles (physical._score_all's, from the sc rows) into u."""
    sc = X_SC + leg * 18
    th2, th3, th4 = _leg_angles(
        X[(sc + 1) * LANES + ln],
        X[(sc + 7) * LANES + ln],
        X[(sc + 13) * LANES + ln],
        X[(sc + 12) * LANES + ln],
        X[(sc + 14) * LANES + ln],
    )
    sg = P_LEGF + leg * N_LEGF + L_SIGNS
    u = _pos_joint(X, ln, leg, 0, 0.0, u)
    u = _pos_joint(X, ln, leg, 1, X[(sg + 1) * LANES + ln] * th2, u)
    u = _pos_joint(X, ln, leg, 2, X[(sg + 2) * LANES + ln] * th3, u)
    u = _pos_joint(X, ln, leg, 3, X[(sg + 3) * LANES + ln] * th4, u)
    u = _pos_joint(X, ln, leg, 4, X[(sg + 4) * LANES + ln] * -(th3 + th4), u)
    return _pos_joint(X, ln, leg, 5, X[(sg + 5) * LANES + ln] * -th2, u)


@nb.njit(**_JIT)
def positions(X, L):
    """The position limits' utilisation of every lane (X_UPOS), as physical._drives sums
    it: leg by leg, joint by joint."""
    for ln in range(L):
        X[(X_UPOS) * LANES + ln] = _pos_leg(X, ln, 1, _pos_leg(X, ln, 0, -np.inf))


@nb.njit(**_JIT)
def step(X, L):
    """Newton's step in the lanes still iterating."""
    for ln in range(L):
        _step(X, ln)


# ---------------------------------------------------------------------------------------
# The group's pass.

#: Columns of a candidate of the group (``gcand``).
G_K, G_S, G_Z, G_OM, G_TSS, G_INV = range(6)
N_GCAND = 6
if (LANES, N_ROWS, N_GCAND) != (
    physical_layout.LANES,
    physical_layout.LANE_ROWS,
    physical_layout.LANE_GCAND,
):  # the scratch that score_batch allocates
    raise RuntimeError(
        f"physical_layout's lane sizes differ from physical_lanes': {(LANES, N_ROWS, N_GCAND)}"
    )


@nb.njit(**_INLINE)
def _ls(X, ln, c, k):
    """Column c + k of the lane's state. (c and k apart: a helper's index argument must be a
    constant, not a sum, for LLVM to vectorise a loop that calls it.)"""
    return X[(X_LS + c + k) * LANES + ln]


@nb.njit(**_INLINE)
def _put_ls(X, ln, c, k, v):
    X[(X_LS + c + k) * LANES + ln] = v


@nb.njit(**_INLINE)
def _judge(X, ln, cw, ct, k, v, t):
    """The state's (worst, time) at columns (cw + k, ct + k) after a sample of value v at
    t (physical_common._better)."""
    w, when = _better(_ls(X, ln, cw, k), _ls(X, ln, ct, k), v, t)
    _put_ls(X, ln, cw, k, w)
    _put_ls(X, ln, ct, k, when)


@nb.njit(**_INLINE)
def _leg_contact_ratio(X, ln, leg):
    """physical_common._contact_ratio of leg ``leg``'s ground wrench."""
    w = X_WR + leg * 6
    return _contact_ratio(X[(w) * LANES + ln], X[(w + 1) * LANES + ln], X[(w + 2) * LANES + ln])


@nb.njit(**_INLINE)
def _judge_lane(X, ln, n, stop, may_stop, regen, eps, first):
    """A lane's constraints, its end where one passed its threshold (may_stop) and its
    energy (physical._score_all's, from "Constraints on the multibody wrenches"). n and
    stop: the judged kinds (MB_ZMP, CONTACT_FRICTION, CONTACT_YAW, then JOINT_POSITION ..
    CURRENT) and their thresholds, in that order. Every lane runs it, without a branch (a
    kind not judged gives -inf, which leaves its worst value at -inf); only the state of a
    lane still alive is read afterwards."""
    t = X[(X_T) * LANES + ln]
    n_mbz, n_cf, n_cy, n0, n1, n2, n3, n4, n5 = n
    ninf = -np.inf
    # (no load under a condition, nor after a short-circuit `or`: LLVM would not vectorise)
    zd = X[(X_ZD) * LANES + ln]
    _judge(X, ln, C_MBZ, C_MBZ_T, 0, zd if n_mbz else ninf, t)
    ratio = max(max(ninf, _leg_contact_ratio(X, ln, 0)), _leg_contact_ratio(X, ln, 1))
    _judge(X, ln, C_CF, C_CF_T, 0, ratio if n_cf else ninf, t)
    yaw = max(abs(X[(X_WR + 5) * LANES + ln]), abs(X[(X_WR + 11) * LANES + ln]))
    _judge(X, ln, C_CY, C_CY_T, 0, yaw if n_cy else ninf, t)
    u0 = X[(X_UPOS) * LANES + ln]
    u1 = X[(X_DRV + 2) * LANES + ln]
    u2 = X[(X_DRV + 3) * LANES + ln]
    u3 = X[(X_DRV + 4) * LANES + ln]
    u4 = X[(X_DRV + 5) * LANES + ln]
    u5 = X[(X_DRV + 6) * LANES + ln]
    _judge(X, ln, C_LIMW, C_LIMT, 0, u0 if n0 else ninf, t)
    _judge(X, ln, C_LIMW, C_LIMT, 1, u1 if n1 else ninf, t)
    _judge(X, ln, C_LIMW, C_LIMT, 2, u2 if n2 else ninf, t)
    _judge(X, ln, C_LIMW, C_LIMT, 3, u3 if n3 else ninf, t)
    _judge(X, ln, C_LIMW, C_LIMT, 4, u4 if n4 else ninf, t)
    _judge(X, ln, C_LIMW, C_LIMT, 5, u5 if n5 else ninf, t)
    s_mbz, s_cf, s_cy, s0, s1, s2, s3, s4, s5 = stop
    stopped = (
        (_ls(X, ln, C_MBZ, 0) > s_mbz) | (_ls(X, ln, C_CF, 0) > s_cf) | (_ls(X, ln, C_CY, 0) > s_cy)
    )
    stopped |= (_ls(X, ln, C_LIMW, 0) > s0) | (_ls(X, ln, C_LIMW, 1) > s1)
    stopped |= (_ls(X, ln, C_LIMW, 2) > s2) | (_ls(X, ln, C_LIMW, 3) > s3)
    stopped |= (_ls(X, ln, C_LIMW, 4) > s4) | (_ls(X, ln, C_LIMW, 5) > s5)
    status = _ls(X, ln, C_STATUS, 0)
    alive = _ls(X, ln, C_ALIVE, 0)
    ends = may_stop and stopped and alive > 0.0
    _put_ls(X, ln, C_STATUS, 0, STOPPED if ends else status)
    _put_ls(X, ln, C_ALIVE, 0, 0.0 if ends else alive)
    p_bus = X[(X_DRV) * LANES + ln]
    p_clip = X[(X_DRV + 1) * LANES + ln]
    sup = max(p_bus, 0.0) + eps * min(p_bus, 0.0) if regen else p_clip
    e = _ls(X, ln, C_E, 0)
    e_next = e + (t - _ls(X, ln, C_TPREV, 0)) * (sup + _ls(X, ln, C_SUP, 0))
    _put_ls(X, ln, C_E, 0, e if first else e_next)
    _put_ls(X, ln, C_SUP, 0, sup)
    _put_ls(X, ln, C_TPREV, 0, t)
    _put_ls(X, ln, C_OFF, 0, X[(X_PT) * LANES + ln] - X[(X_CP) * LANES + ln])
    _put_ls(X, ln, C_OFF, 1, X[(X_PT + 1) * LANES + ln] - X[(X_CP + 1) * LANES + ln])
    _put_ls(X, ln, C_OFF, 2, X[(X_PT + 2) * LANES + ln] - X[(X_CP + 2) * LANES + ln])
    _put_ls(X, ln, C_RATE, 0, X[(X_TRK) * LANES + ln] - X[(X_ST + 2) * LANES + ln])
    _put_ls(X, ln, C_RATE, 1, X[(X_TRK + 1) * LANES + ln] - X[(X_ST + 3) * LANES + ln])
    _put_ls(X, ln, C_RATE, 2, X[(X_TRK + 2) * LANES + ln])
    _put_ls(X, ln, C_ACC, 0, X[(X_TRK + 3) * LANES + ln] - X[(X_ST + 4) * LANES + ln])
    _put_ls(X, ln, C_ACC, 1, X[(X_TRK + 4) * LANES + ln] - X[(X_ST + 5) * LANES + ln])
    _put_ls(X, ln, C_ACC, 2, X[(X_TRK + 5) * LANES + ln])
    _put_ls(X, ln, C_T1, 0, t)


@nb.njit(**_JIT)
def judge(X, L, n, stop, may_stop, regen, eps, first):
    """:func:`_judge_lane` in every lane."""
    for ln in range(L):
        _judge_lane(X, ln, n, stop, may_stop, regen, eps, first)


@nb.njit(**_JIT)
def body(X, L, gtab, gts, gss, gcand, st, sw, cols, need, stop, may_stop, regen, n, out):
    """The whole-body pass of L <= LANES candidates (physical._score_all's, from "The whole
    body, sample by sample" to its outputs into their rows of out): X with its parameter rows
    filled (:func:`fill_params`); per candidate its segment table gtab (LANES, 9, N_SEG),
    sample times gts and segments gss (LANES, n) and gcand (LANES, N_GCAND); st (8,), sw
    (6,): scratch."""
    W = X[(P_SCAL + S_W) * LANES + 0]
    C = X[(P_SCAL + S_C) * LANES + 0]
    grav = X[(P_SCAL + S_G) * LANES + 0]
    mass = X[(P_SCAL + S_MASS) * LANES + 0]
    eps = X[(P_SCAL + S_EPS) * LANES + 0]
    hx_azr = X[(P_SCAL + S_HX) * LANES + 0]
    hy_azr = X[(P_SCAL + S_HY) * LANES + 0]
    # The judged kinds and their thresholds, as judge takes them.
    judged = (
        need[MB_ZMP],
        need[CONTACT_FRICTION],
        need[CONTACT_YAW],
        need[JOINT_POSITION],
        need[JOINT_POSITION + 1],
        need[JOINT_POSITION + 2],
        need[JOINT_POSITION + 3],
        need[JOINT_POSITION + 4],
        need[JOINT_POSITION + 5],
    )
    limits = (
        stop[MB_ZMP],
        stop[CONTACT_FRICTION],
        stop[CONTACT_YAW],
        stop[JOINT_POSITION],
        stop[JOINT_POSITION + 1],
        stop[JOINT_POSITION + 2],
        stop[JOINT_POSITION + 3],
        stop[JOINT_POSITION + 4],
        stop[JOINT_POSITION + 5],
    )
    for g in range(L):
        for c in range(N_LANE):
            _put_ls(X, g, c, 0, 0.0)
        for a in range(3):
            _put_ls(X, g, C_OFF, a, -X[(P_SCAL + S_REF_COM + a) * LANES + 0])
        _put_ls(X, g, C_ALIVE, 0, 1.0)
        for c in range(3):
            _put_ls(X, g, C_MBZ, 2 * c, -np.inf)
        for c in range(6):
            _put_ls(X, g, C_LIMW, c, -np.inf)
        for c in range(12):
            X[(X_ISQ + c) * LANES + g] = 0.0
            X[(X_IPR + c) * LANES + g] = 0.0
        for a in range(6):
            X[(X_SOLE + a) * LANES + g] = 0.0
            X[(X_VS + a) * LANES + g] = 0.0
            X[(X_AS + a) * LANES + g] = 0.0
        X[(X_SOLE + 1) * LANES + g] = 0.5 * W
        X[(X_SOLE + 4) * LANES + g] = -0.5 * W
    for i in range(n):
        # The pattern's state and the swing foot, the warm start (per lane: calls).
        for g in range(L):
            t = gts[g, i]
            seg = gss[g, i]
            ph = _phase(seg)
            s = gcand[g, G_S]
            _state(gtab[g], gcand[g, G_OM], t, seg, st)
            _swing(s, C, gcand[g, G_TSS], t, ph, sw)
            for a in range(8):
                X[(X_ST + a) * LANES + g] = st[a]
            X[(X_CP) * LANES + g] = st[0]
            X[(X_CP + 1) * LANES + g] = st[1]
            X[(X_CP + 2) * LANES + g] = gcand[g, G_Z]
            X[(X_SOLE + 3) * LANES + g] = sw[0]
            X[(X_SOLE + 5) * LANES + g] = sw[1]
            X[(X_VS + 3) * LANES + g] = sw[2]
            X[(X_VS + 5) * LANES + g] = sw[3]
            X[(X_AS + 3) * LANES + g] = sw[4]
            X[(X_AS + 5) * LANES + g] = sw[5]
            dt = t - _ls(X, g, C_T1, 0) if i > 0 else 0.0
            for a in range(3):
                X[(X_PT + a) * LANES + g] = (
                    X[(X_CP + a) * LANES + g]
                    + _ls(X, g, C_OFF, a)
                    + dt * (_ls(X, g, C_RATE, a) + 0.5 * dt * _ls(X, g, C_ACC, a))
                )
            X[(X_ACT) * LANES + g] = _ls(X, g, C_ALIVE, 0)
            share = 1.0
            if ph == 0:
                share = 0.5 + (st[0] + 0.5 * s) * gcand[g, G_INV]
            elif ph == 2:
                share = 0.5 + (0.5 * s - st[0]) * gcand[g, G_INV]
            X[(X_SHARE) * LANES + g] = share
            X[(X_DT) * LANES + g] = t - _ls(X, g, C_TPREV, 0)
            X[(X_I0) * LANES + g] = 1.0 if i > 0 else 0.0
            X[(X_T) * LANES + g] = t
        # The placement: Newton in every lane until each has converged or failed.
        for it in range(_COM_MAX_ITER + 1):
            evaluate(X, L)
            more = False
            for g in range(L):
                if not X[(X_ACT) * LANES + g] > 0.0:
                    continue
                worst = X[(X_RES + 3) * LANES + g]
                if X[(X_FAIL) * LANES + g] > 0.0 or X[(X_FAIL + 1) * LANES + g] > 0.0:
                    failed = True
                elif worst <= _COM_TOL:
                    failed = False
                elif it == _COM_MAX_ITER or not math.isfinite(worst):
                    failed = True
                else:
                    more = True
                    continue
                X[(X_ACT) * LANES + g] = 0.0
                if failed:
                    _put_ls(X, g, C_ALIVE, 0, 0.0)
                    _put_ls(X, g, C_STATUS, 0, UNREACHABLE)
            if not more:
                break
            step(X, L)
        # The motion, wrenches, torques and drives; the joint angles' limits; the ZMP's
        # distance (per lane: a call); the constraints, the energy.
        motion(X, L)
        if need[JOINT_POSITION]:
            positions(X, L)
        if need[MB_ZMP]:
            for g in range(L):
                if _ls(X, g, C_ALIVE, 0) > 0.0:
                    p = -X[(X_FM + 4) * LANES + g] / X[(X_FM + 2) * LANES + g]
                    q = X[(X_FM + 3) * LANES + g] / X[(X_FM + 2) * LANES + g]
                    ph = _phase(gss[g, i])
                    X[(X_ZD) * LANES + g] = _zmp_distance(
                        p, q, ph, gcand[g, G_S], W, hx_azr, hy_azr
                    )
        judge(X, L, judged, limits, may_stop, regen, eps, i == 0)
        alive = False
        for g in range(L):
            alive = alive or _ls(X, g, C_ALIVE, 0) > 0.0
        if not alive:
            break
    for g in range(L):
        k = int(gcand[g, G_K])
        if not _ls(X, g, C_ALIVE, 0) > 0.0:
            out[k, STATUS] = _ls(X, g, C_STATUS, 0)
            continue
        e = _ls(X, g, C_E, 0) * 0.5
        out[k, ENERGY] = e
        out[k, MSR] = e / (mass * grav * gcand[g, G_S])
        out[k, WORST + MB_ZMP] = _ls(X, g, C_MBZ, 0)
        out[k, TIME + MB_ZMP] = _ls(X, g, C_MBZ, 1)
        out[k, WORST + CONTACT_FRICTION] = _ls(X, g, C_CF, 0)
        out[k, TIME + CONTACT_FRICTION] = _ls(X, g, C_CF, 1)
        out[k, WORST + CONTACT_YAW] = _ls(X, g, C_CY, 0)
        out[k, TIME + CONTACT_YAW] = _ls(X, g, C_CY, 1)
        for c in range(6):
            out[k, WORST + JOINT_POSITION + c] = _ls(X, g, C_LIMW, c)
            out[k, TIME + JOINT_POSITION + c] = _ls(X, g, C_LIMT, c)
        if need[RMS_CURRENT]:
            dur = gts[g, n - 1] - gts[g, 0]
            u_rms = -np.inf
            for col in range(12):
                for jj in range(12):
                    if cols[jj // 6, jj % 6] == col:
                        ic = X[(P_JP + jj * N_JP + J_ICONT) * LANES + g]
                        if math.isfinite(ic):
                            u_rms = max(
                                u_rms, math.sqrt(0.5 * X[(X_ISQ + jj) * LANES + g] / dur) / ic
                            )
            out[k, WORST + RMS_CURRENT] = u_rms
            out[k, TIME + RMS_CURRENT] = gts[g, 0]


aot.key_jit_cache(globals(), aot.jit_sources("physical"))
