"""The physical model's scorer fused into one compiled pass per candidate (numba).

docs/model.md, "Speed" and "Physical model". For each of K candidates (S, z_c)
at one speed, one loop does what the numpy pipeline of
:class:`~gaitplan.scoring.problem.Problem` does under ``model="physical"``
(gaitplan/scoring/dynamics.py ``whole_body_dynamics``, gaitplan/scoring/drive.py,
the constraints of ``physical_constraints``), with the same formulas:

1. the pattern, its sample grid, the swing foot and the support share: the
   paper kernel's helpers (:mod:`gaitplan.kernels.paper`);
2. GC, before any IK: the analytic reach (massless legs, ``Geometry``) or the
   legs' extension at the samples with the trunk placed by the reference
   posture's whole-body COM (``WholeBodyGeometry``); a candidate that fails it
   has no motion;
3. per sample, the trunk placed so that the whole-body COM is the planned one:
   Newton on the three trunk coordinates with A = dc/dp_t, both legs by the
   closed-form IK to their soles (robot/kinematics.py), warm-started from the
   previous sample's trunk offset carried by its rate and acceleration, converged
   to 1e-11 m;
4. qd and qdd from the sole and COM constraints (H = J^-1[:, :3] and the second
   derivative from the closed form, A v_t and A a_t; the COM gain G reduced to the
   closed form's three independent joint rates, its theta_1 = 0 and the last two joints'
   dependence, so that A and the trunk's rates take half the products), the chain
   rates (link 0, whose joint is still, with the trunk's motion), the links'
   inertial wrenches, the total ground wrench, its split by the share, the multibody
   ZMP and each joint's torque tau_j = w_j . (moments of the links below j and of the ground wrench
   about p_j), all on fixed scratch arrays (no allocation per sample);
5. the drive model per joint (current, voltage, power), the bus's supply power
   and its trapezoidal integral, the RMS currents; then every constraint's worst
   value and time (each computed only where the problem has it).

Joint quantities are indexed by the problem's joint columns (``cols``). The
numpy pipeline stays the reference (tests/test_fused_physical.py checks this
kernel against it and against the per-sample Pinocchio path); it converges the
placement to 1e-11 m over the whole batch, this kernel per sample, so the two
agree to round-off of that tolerance (1e-10 relative), not bit for bit.

Where only the verdict matters (the optimiser's searches: J where feasible, else
nothing), ``stop`` holds each judged kind's threshold, and a candidate's pass ends at
the first sample whose running worst passes one (status STOPPED): a gait too fast for
the drives fails at the start of its step, and the rest of the step is not computed.

A candidate whose knee-forward angles leave the URDF's range on a leg whose knee may
also bend backward gets status BRANCH: the numpy pipeline decides there whether the
knee-backward branch stays inside (robot/kinematics.py, ``leg_motion``), as in the
paper kernel.

The helpers allocate nothing and are compiled without numba's reference counting
(``_nrt=False``): called per sample with many array arguments (and views of them),
the counting's atomic operations otherwise cost more than the arithmetic (measured:
about 3x the whole kernel's time). So is the loop over the candidates
(:func:`_score_all`), whose scratch arrays are views of one buffer that
:func:`~gaitplan.kernels.physical_layout.score_batch`, a Python function, allocates:
the reference counting of the calls it makes per sample cost another 15 % of the
kernel. Nothing compiled here allocates or counts references.

Where a batch has at least four candidates and the legs allow it (both of the canonical
chain, with mass, knees that do not bend backward, 12 joints: Talos, the anthropometric
variant), the whole-body pass runs in :mod:`gaitplan.kernels.physical_lanes`, four
candidates at a time in SIMD lanes, with the same outputs to the bit; the candidates that
reach it are queued there as they come.

The pattern helpers are inlined from :mod:`gaitplan.kernels.paper`. numba's disk cache
of this module, keyed by this file alone, would not see edits to that one: at import,
:func:`gaitplan.kernels.aot.key_jit_cache` flushes it where any file this module compiles
in has changed.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from gaitplan.kernels import aot, paper
from gaitplan.kernels import physical_lanes as lanes
from gaitplan.kernels.physical_common import (
    _COM_MAX_ITER,
    _COM_TOL,
    _QD_TOL,
    J_EFFORT,
    J_ETA,
    J_FV,
    J_ICONT,
    J_IPEAK,
    J_JM,
    J_KB,
    J_KT,
    J_LOWER,
    J_N,
    J_OMEGA,
    J_RA,
    J_TC,
    J_U,
    J_UPPER,
    J_VEL,
    L_ANKLE,
    L_BACKWARD,
    L_CANONICAL,
    L_CF_ANKLE,
    L_CF_HIP,
    L_GC_OFF,
    L_HIP,
    L_L1,
    L_L2,
    L_MASS,
    L_SIGNS,
    L_SOLE,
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
    S_DSP,
    S_EA,
    S_EB,
    S_EPS,
    S_G,
    S_GC_HI,
    S_GC_LIMIT,
    S_GC_LO,
    S_HX,
    S_HY,
    S_MASS,
    S_REF_COM,
    S_TOL,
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
    BRANCH,
    CONTACT_FRICTION,
    CONTACT_YAW,
    CURRENT,
    ENERGY,
    FRICTION,
    GEOMETRY,
    INVALID,
    JOINT_EFFORT,
    JOINT_POSITION,
    JOINT_VELOCITY,
    MB_ZMP,
    MOTOR_SPEED,
    MSR,
    N_JR,
    N_OUT,
    OK,
    OUT_OF_RANGE,
    PRUNED,
    RMS_CURRENT,
    STATUS,
    STOPPED,
    TIME,
    UNREACHABLE,
    VOLTAGE,
    WORST,
    YAW,
    ZMP,
)

_N_BRACKET = paper._N_BRACKET


_N_SEG = paper._N_SEG
_N_BOUND = paper._N_BOUND


# The paper kernel's helpers are inline="always" (numba inlines their IR at every call
# site, which multiplies the compile time of a large caller): here each is compiled once,
# as a function of its own, and called. The per-sample helpers of the whole-body pass
# below (_ik .. _drives, up to _place and _dynamics) are inline="always" instead: each
# has one or two call sites, and a call passes every array as its struct of pointers,
# shape and strides (a few hundred instructions per call, more than the arithmetic of the
# smaller ones; measured: inlining them cuts the instructions per candidate by 25 % on
# Talos, 20 % on the paper's robot; the ahead-of-time build takes about 35 s longer,
# 107 s against 72 s measured). Inlining _better too and writing a canonical leg's link
# frames R once per sample (after the placement, which does not read them) instead of at
# every Newton evaluation: 1.049M to 1.002M instructions per Talos candidate (callgrind).
@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _setup(V, S, zc, W, dsp_ratio, grav, ea, eb, tab, bnd):
    return paper._setup(V, S, zc, W, dsp_ratio, grav, ea, eb, tab, bnd)


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _grid(bnd, n, t, seg):
    paper._grid(bnd, n, t, seg)


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _reach(tab, T, om, S, C, t_ss, zc, tg, sg, soles, offs, st, sw, fgg, res):
    paper._reach(tab, T, om, S, C, t_ss, zc, tg, sg, soles, offs, st, sw, fgg, res)


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _ik(d0, d1, d2, L1, L2, signs, sc, H):
    """Closed-form IK (robot/kinematics.py) of d = ankle - hip: sin and cos of the canonical
    angles theta_1..6 into sc[0], sc[1], (X, Y, c4, d) into sc[2], and H (6, 3), the joint
    speeds per unit ankle velocity relative to the hip (= J^-1[:, :3] of the sole
    Jacobian; the time derivative of the closed form). False where |cos theta_4| > 1."""
    c4, s4, s2, c2, s3, c3, X, Y, h11, h12, h20, h21, h22, h30, h31, h32 = _ik_closed(
        d0, d1, d2, L1, L2
    )
    if not abs(c4) <= 1.0:
        return False
    sc[0, 0] = 0.0
    sc[1, 0] = 1.0
    sc[0, 1] = s2
    sc[1, 1] = c2
    sc[0, 2] = s3
    sc[1, 2] = c3
    sc[0, 3] = s4
    sc[1, 3] = c4
    sc[0, 4] = -(s3 * c4 + c3 * s4)
    sc[1, 4] = c3 * c4 - s3 * s4
    sc[0, 5] = -s2
    sc[1, 5] = c2
    sc[2, 0] = X
    sc[2, 1] = Y
    sc[2, 2] = c4
    sc[2, 3] = d0
    sc[2, 4] = d1
    sc[2, 5] = d2
    H[0, 0] = H[0, 1] = H[0, 2] = 0.0
    H[1, 0] = 0.0
    H[1, 1] = h11
    H[1, 2] = h12
    H[3, 0] = h30
    H[3, 1] = h31
    H[3, 2] = h32
    H[2, 0] = h20
    H[2, 1] = h21
    H[2, 2] = h22
    for a in range(3):
        H[4, a] = -(H[2, a] + H[3, a])
        H[5, a] = -H[1, a]
    for j in range(1, 6):
        if signs[j] < 0.0:
            for a in range(3):
                H[j, a] = -H[j, a]
    return True


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _qdd_closed(sc, v0, v1, v2, a0, a1, a2, L1, L2, signs, qdd):
    """Joint accelerations (6,) of the closed form for the ankle's velocity v and
    acceleration a relative to the hip (dynamics.closed_form_qdd), d from sc[2, 3:] and
    cos, sin theta_4 from sc[:, 3] (the IK's). The divisors' reciprocals are taken once."""
    th2dd, th3dd, th4dd = _qdd_angles(
        sc[2, 3], sc[2, 4], sc[2, 5], sc[1, 3], sc[0, 3], v0, v1, v2, a0, a1, a2, L1, L2
    )
    qdd[0] = 0.0
    qdd[1] = signs[1] * th2dd
    qdd[2] = signs[2] * th3dd
    qdd[3] = signs[3] * th4dd
    qdd[4] = signs[4] * -(th3dd + th4dd)
    qdd[5] = signs[5] * -th2dd


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _link_coms(leg, com, R, p, c):
    """The links' COMs c (6, 3) of one leg's chain pose: p_i + R_i com_i (world axes)."""
    for i in range(6):
        for a in range(3):
            c[i, a] = (
                p[i, a]
                + R[i, a, 0] * com[leg, i, 0]
                + R[i, a, 1] * com[leg, i, 1]
                + R[i, a, 2] * com[leg, i, 2]
            )


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _put_rxry(R, i, s2, c2, sb, cb):
    """R[i] = Rx(t2) Ry(b), every entry written."""
    R[i, 0, 0] = cb
    R[i, 0, 1] = 0.0
    R[i, 0, 2] = sb
    R[i, 1, 0] = s2 * sb
    R[i, 1, 1] = c2
    R[i, 1, 2] = -s2 * cb
    R[i, 2, 0] = -c2 * sb
    R[i, 2, 1] = s2
    R[i, 2, 2] = c2 * cb


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _canonical_sc(sc):
    """A canonical leg's (sin, cos) of theta2 and theta3 and of theta3 + theta4, from sc
    (rows sin, cos; a column a joint): what its links' rotations are made of."""
    s2 = sc[0, 1]
    c2 = sc[1, 1]
    s3 = sc[0, 2]
    c3 = sc[1, 2]
    s4 = sc[0, 3]
    c4 = sc[1, 3]
    return s2, c2, s3, c3, s3 * c4 + c3 * s4, c3 * c4 - s3 * s4


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _fk_canonical(leg, pos, com, sole, sc, signs, p, w, c, s_fk, with_com):
    """:func:`_fk` for a leg whose joint frames all have the trunk's orientation and whose
    axes are +-(z, x, y, y, y, x) exactly: with theta_1 = 0 and theta_3 + theta_4 + theta_5
    = 0 = theta_2 + theta_6 the links' frames are I, Rx(t2), Rx(t2) Ry(t3),
    Rx(t2) Ry(t3 + t4), Rx(t2), I. The products with them are written out (:func:`_rxry`,
    the sines and cosines held in locals) instead of dense 3x3 ones read back from R: the
    links' frames R are not written here (:func:`_rot_canonical` writes them once the
    placement has converged; its Newton evaluations do not read them)."""
    s2, c2, s3, c3, s34, c34 = _canonical_sc(sc)
    psx = psb = 0.0  # the previous link's
    pcx = pcb = 1.0
    p0 = p1 = p2 = 0.0
    for i in range(6):
        sx, cx, sb, cb = _link_sc(i, s2, c2, s3, c3, s34, c34)
        if i == 0:
            p0 = pos[leg, 0, 0]
            p1 = pos[leg, 0, 1]
            p2 = pos[leg, 0, 2]
        else:  # p_i = p_{i-1} + R_{i-1} pos_i
            e0, e1, e2 = _rxry(psx, pcx, psb, pcb, pos[leg, i, 0], pos[leg, i, 1], pos[leg, i, 2])
            p0 += e0
            p1 += e1
            p2 += e2
        p[i, 0] = p0
        p[i, 1] = p1
        p[i, 2] = p2
        # the axis: column z, x, y, y, y, x of R_i
        if i == 0:
            w[i, 0] = 0.0
            w[i, 1] = 0.0
            w[i, 2] = signs[i]
        elif i == 1 or i == 5:
            w[i, 0] = signs[i]
            w[i, 1] = 0.0
            w[i, 2] = 0.0
        else:
            w[i, 0] = 0.0
            w[i, 1] = signs[i] * cx
            w[i, 2] = signs[i] * sx
        if with_com:
            e0, e1, e2 = _rxry(sx, cx, sb, cb, com[leg, i, 0], com[leg, i, 1], com[leg, i, 2])
            c[i, 0] = p0 + e0
            c[i, 1] = p1 + e1
            c[i, 2] = p2 + e2
        psx = sx
        pcx = cx
        psb = sb
        pcb = cb
    s_fk[0] = p0 + sole[0]
    s_fk[1] = p1 + sole[1]
    s_fk[2] = p2 + sole[2]


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _rot_canonical(sc, R):
    """The links' frames R of :func:`_fk_canonical` (the same products)."""
    s2, c2, s3, c3, s34, c34 = _canonical_sc(sc)
    for i in range(6):
        sx, cx, sb, cb = _link_sc(i, s2, c2, s3, c3, s34, c34)
        _put_rxry(R, i, sx, cx, sb, cb)


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _fk(leg, pos, rot, rot_eye, axes, ax_k, com, sole, sc, signs, R, p, w, c, s_fk, with_com):
    """Chain pose (dynamics._chain_pose) of one leg from sc: link frames R (6, 3, 3), joint
    origins p, axes w, link COMs c (6, 3), sole s_fk (3,) (world axes, trunk origin)."""
    for i in range(6):
        if i == 0:
            for a in range(3):
                p[0, a] = pos[leg, 0, a]
                for b in range(3):
                    R[0, a, b] = rot[leg, 0, a, b]
        else:
            for a in range(3):
                p[i, a] = (
                    p[i - 1, a]
                    + R[i - 1, a, 0] * pos[leg, i, 0]
                    + R[i - 1, a, 1] * pos[leg, i, 1]
                    + R[i - 1, a, 2] * pos[leg, i, 2]
                )
            if rot_eye[leg, i]:
                for a in range(3):
                    for b in range(3):
                        R[i, a, b] = R[i - 1, a, b]
            else:
                for a in range(3):
                    for b in range(3):
                        R[i, a, b] = (
                            R[i - 1, a, 0] * rot[leg, i, 0, b]
                            + R[i - 1, a, 1] * rot[leg, i, 1, b]
                            + R[i - 1, a, 2] * rot[leg, i, 2, b]
                        )
        s = signs[i] * sc[0, i]  # sin q_i, q_i = sign theta_i
        co = sc[1, i]
        k = ax_k[leg, i]
        if k >= 0:  # axis along +-e_k: rotate two columns (dynamics._rotate)
            ii = (k + 1) % 3
            jj = (k + 2) % 3
            if axes[leg, i, k] < 0.0:
                s = -s
            for a in range(3):
                ri = R[i, a, ii]
                rj = R[i, a, jj]
                R[i, a, ii] = co * ri + s * rj
                R[i, a, jj] = co * rj - s * ri
        else:  # Rodrigues: R (I + s K + (1 - c) K^2)
            x = axes[leg, i, 0]
            y = axes[leg, i, 1]
            z = axes[leg, i, 2]
            K = ((0.0, -z, y), (z, 0.0, -x), (-y, x, 0.0))
            for a in range(3):
                r0 = R[i, a, 0]
                r1 = R[i, a, 1]
                r2 = R[i, a, 2]
                for b in range(3):
                    rk = r0 * K[0][b] + r1 * K[1][b] + r2 * K[2][b]
                    rkk = (
                        r0 * (K[0][0] * K[0][b] + K[0][1] * K[1][b] + K[0][2] * K[2][b])
                        + r1 * (K[1][0] * K[0][b] + K[1][1] * K[1][b] + K[1][2] * K[2][b])
                        + r2 * (K[2][0] * K[0][b] + K[2][1] * K[1][b] + K[2][2] * K[2][b])
                    )
                    base = r0 if b == 0 else (r1 if b == 1 else r2)
                    R[i, a, b] = base + s * rk + (1.0 - co) * rkk
        for a in range(3):
            w[i, a] = (
                R[i, a, 0] * axes[leg, i, 0]
                + R[i, a, 1] * axes[leg, i, 1]
                + R[i, a, 2] * axes[leg, i, 2]
            )
    if with_com:
        _link_coms(leg, com, R, p, c)
    for a in range(3):
        s_fk[a] = p[5, a] + R[5, a, 0] * sole[0] + R[5, a, 1] * sole[1] + R[5, a, 2] * sole[2]


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _pose(leg, legf, pos, rot, rot_eye, axes, ax_k, lcom, sc, R, P, Wx, Cx, SF):
    """The chain pose of leg ``leg`` from its IK (sc[leg]) into R .. SF[leg] (the links'
    COMs Cx only for a leg with mass: nothing reads them for a massless one; R of a
    canonical leg not: :func:`_rot_canonical`)."""
    massive = legf[leg, L_MASS] > 0.0
    sole = legf[leg, L_SOLE : L_SOLE + 3]
    signs = legf[leg, L_SIGNS : L_SIGNS + 6]
    if legf[leg, L_CANONICAL] > 0.0:
        _fk_canonical(
            leg,
            pos,
            lcom,
            sole,
            sc[leg],
            signs,
            P[leg],
            Wx[leg],
            Cx[leg],
            SF[leg],
            massive,
        )
    else:
        _fk(
            leg,
            pos,
            rot,
            rot_eye,
            axes,
            ax_k,
            lcom,
            sole,
            sc[leg],
            signs,
            R[leg],
            P[leg],
            Wx[leg],
            Cx[leg],
            SF[leg],
            massive,
        )


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _solve3(A, b0, b1, b2):
    """x with A x = b, A (3, 3) (Cramer's rule, as dynamics._solve3; one division)."""
    c00, c01, c02 = _cross(A[0, 1], A[1, 1], A[2, 1], A[0, 2], A[1, 2], A[2, 2])
    c10, c11, c12 = _cross(A[0, 2], A[1, 2], A[2, 2], A[0, 0], A[1, 0], A[2, 0])
    c20, c21, c22 = _cross(A[0, 0], A[1, 0], A[2, 0], A[0, 1], A[1, 1], A[2, 1])
    idet = 1.0 / (A[0, 0] * c00 + A[1, 0] * c01 + A[2, 0] * c02)
    return (
        (c00 * b0 + c01 * b1 + c02 * b2) * idet,
        (c10 * b0 + c11 * b1 + c12 * b2) * idet,
        (c20 * b0 + c21 * b1 + c22 * b2) * idet,
    )


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _gain(leg, p, w, c, lmass, inv_mass, signs, G):
    """The COM gain G (3, 3) of one leg, reduced to the closed form's independent joint
    rates: column j of the full gain (3, 6) is g_j = w_j x (sum_{b >= j} m_b (c_b - p_j)) / m
    (inv_mass = 1 / m), the COM's rate per unit rate of joint j. The closed form's rates
    (and H's rows, :func:`_ik`) have qd_0 = 0, qd_5 = -s_1 s_5 qd_1 and
    qd_4 = -s_4 (s_2 qd_2 + s_3 qd_3) (s: the signs), so that sum_j g_j qd_j =
    G (qd_1, qd_2, qd_3) with G = (g_1 - s_1 s_5 g_5, g_2 - s_2 s_4 g_4, g_3 - s_3 s_4 g_4):
    half the products of the full gain in A = I - sum G H and in the trunk's rates."""
    bx = 0.0
    by = 0.0
    bz = 0.0
    mb = 0.0
    g40 = g41 = g42 = g50 = g51 = g52 = 0.0
    for j in range(5, 0, -1):
        m = lmass[leg, j]
        bx += m * c[j, 0]
        by += m * c[j, 1]
        bz += m * c[j, 2]
        mb += m
        lx = bx - mb * p[j, 0]
        ly = by - mb * p[j, 1]
        lz = bz - mb * p[j, 2]
        g0, g1, g2 = _cross(w[j, 0], w[j, 1], w[j, 2], lx, ly, lz)
        g0 *= inv_mass
        g1 *= inv_mass
        g2 *= inv_mass
        if j == 5:
            g50, g51, g52 = g0, g1, g2
        elif j == 4:
            g40, g41, g42 = g0, g1, g2
        else:  # column j - 1: g_j less the share of the dependent joint 5 (j = 1) or 4
            k = signs[j] * (signs[5] if j == 1 else signs[4])
            d0, d1, d2 = (g50, g51, g52) if j == 1 else (g40, g41, g42)
            G[0, j - 1] = g0 - k * d0
            G[1, j - 1] = g1 - k * d1
            G[2, j - 1] = g2 - k * d2


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _rates_bias(p, w, c, qd, omega, alpha, accc):
    """The velocity part of the chain rates (dynamics._chain_rates at qdd = 0 and a still
    trunk): the links' angular velocities omega (6, 3), and the angular and COM
    accelerations that the joint speeds alone cause, alpha and accc (6, 3). The rates are
    affine in (qdd, a_t): :func:`_rates_add` adds the rest once they are known, so that the
    velocity terms (most of the cross products) are computed once per sample. Joint 0 is
    still (the closed form's theta_1 = 0: qd_0 = qdd_0 = 0), so link 0 moves with the trunk:
    its accc is the trunk's acceleration, and its omega and alpha (zero) are left unwritten
    (the wrenches do not read them)."""
    for a in range(3):
        accc[0, a] = 0.0
    om0 = om1 = om2 = 0.0
    al0 = al1 = al2 = 0.0
    ap0 = ap1 = ap2 = 0.0
    for i in range(1, 6):
        if i > 1:  # (joint 1's origin moves with the trunk)
            d0 = p[i, 0] - p[i - 1, 0]
            d1 = p[i, 1] - p[i - 1, 1]
            d2 = p[i, 2] - p[i - 1, 2]
            x0, x1, x2 = _cross(al0, al1, al2, d0, d1, d2)
            y0, y1, y2 = _cross(om0, om1, om2, d0, d1, d2)
            z0, z1, z2 = _cross(om0, om1, om2, y0, y1, y2)
            ap0 += x0 + z0
            ap1 += x1 + z1
            ap2 += x2 + z2
        wq0 = w[i, 0] * qd[i]
        wq1 = w[i, 1] * qd[i]
        wq2 = w[i, 2] * qd[i]
        x0, x1, x2 = _cross(om0, om1, om2, wq0, wq1, wq2)
        al0 += x0
        al1 += x1
        al2 += x2
        om0 += wq0
        om1 += wq1
        om2 += wq2
        r0 = c[i, 0] - p[i, 0]
        r1 = c[i, 1] - p[i, 1]
        r2 = c[i, 2] - p[i, 2]
        x0, x1, x2 = _cross(al0, al1, al2, r0, r1, r2)
        y0, y1, y2 = _cross(om0, om1, om2, r0, r1, r2)
        z0, z1, z2 = _cross(om0, om1, om2, y0, y1, y2)
        accc[i, 0] = ap0 + x0 + z0
        accc[i, 1] = ap1 + x1 + z1
        accc[i, 2] = ap2 + x2 + z2
        omega[i, 0] = om0
        omega[i, 1] = om1
        omega[i, 2] = om2
        alpha[i, 0] = al0
        alpha[i, 1] = al1
        alpha[i, 2] = al2


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _rates_add(p, w, c, qdd, at0, at1, at2, alpha, accc):
    """Adds to the velocity part of :func:`_rates_bias` (alpha, accc in place) the part
    linear in the joint accelerations qdd and the trunk's acceleration a_t: the full chain
    rates (dynamics._chain_rates; link 0 gets the trunk's acceleration, joint 0 being
    still)."""
    accc[0, 0] += at0
    accc[0, 1] += at1
    accc[0, 2] += at2
    al0 = al1 = al2 = 0.0
    ap0 = at0
    ap1 = at1
    ap2 = at2
    for i in range(1, 6):
        if i > 1:
            x0, x1, x2 = _cross(
                al0, al1, al2, p[i, 0] - p[i - 1, 0], p[i, 1] - p[i - 1, 1], p[i, 2] - p[i - 1, 2]
            )
            ap0 += x0
            ap1 += x1
            ap2 += x2
        al0 += w[i, 0] * qdd[i]
        al1 += w[i, 1] * qdd[i]
        al2 += w[i, 2] * qdd[i]
        x0, x1, x2 = _cross(al0, al1, al2, c[i, 0] - p[i, 0], c[i, 1] - p[i, 1], c[i, 2] - p[i, 2])
        accc[i, 0] += ap0 + x0
        accc[i, 1] += ap1 + x1
        accc[i, 2] += ap2 + x2
        alpha[i, 0] += al0
        alpha[i, 1] += al1
        alpha[i, 2] += al2


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _place(
    scal,
    legf,
    pos,
    rot,
    rot_eye,
    axes,
    ax_k,
    lcom,
    lmass,
    c_plan,
    soles,
    pt,
    sc,
    R,
    P,
    Wx,
    Cx,
    SF,
    H,
    G,
    A,
):
    """Newton on the trunk origin pt (3,) (warm value in, placed value out) so that the
    whole-body COM is c_plan; on return sc, H, the chain poses (R, P, Wx, Cx, SF), G and
    A = I - sum G H[1:4] are those of the placed pose. False when a leg cannot reach or Newton
    does not converge."""
    mass = scal[S_BODY_MASS]
    inv_mass = 1.0 / mass
    mu = scal[S_UPPER_MASS]
    for it in range(_COM_MAX_ITER + 1):
        cx = mu * scal[S_UPPER_COM] + mass * pt[0]
        cy = mu * scal[S_UPPER_COM + 1] + mass * pt[1]
        cz = mu * scal[S_UPPER_COM + 2] + mass * pt[2]
        for leg in range(2):
            d0 = soles[leg, 0] + legf[leg, L_CF_ANKLE] - (pt[0] + legf[leg, L_CF_HIP])
            d1 = soles[leg, 1] + legf[leg, L_CF_ANKLE + 1] - (pt[1] + legf[leg, L_CF_HIP + 1])
            d2 = soles[leg, 2] + legf[leg, L_CF_ANKLE + 2] - (pt[2] + legf[leg, L_CF_HIP + 2])
            signs = legf[leg, L_SIGNS : L_SIGNS + 6]
            if not _ik(d0, d1, d2, legf[leg, L_L1], legf[leg, L_L2], signs, sc[leg], H[leg]):
                return False
            if legf[leg, L_MASS] > 0.0:  # a massless leg's pose does not move the COM
                _pose(leg, legf, pos, rot, rot_eye, axes, ax_k, lcom, sc, R, P, Wx, Cx, SF)
                for b in range(6):
                    m = lmass[leg, b]
                    cx += m * Cx[leg, b, 0]
                    cy += m * Cx[leg, b, 1]
                    cz += m * Cx[leg, b, 2]
        r0 = c_plan[0] - cx * inv_mass
        r1 = c_plan[1] - cy * inv_mass
        r2 = c_plan[2] - cz * inv_mass
        worst = max(abs(r0), abs(r1), abs(r2))
        for a in range(3):
            for b in range(3):
                A[a, b] = 1.0 if a == b else 0.0
        for leg in range(2):
            if legf[leg, L_MASS] > 0.0:
                signs = legf[leg, L_SIGNS : L_SIGNS + 6]
                _gain(leg, P[leg], Wx[leg], Cx[leg], lmass, inv_mass, signs, G[leg])
                for a in range(3):
                    for b in range(3):
                        A[a, b] -= (
                            G[leg, a, 0] * H[leg, 1, b]
                            + G[leg, a, 1] * H[leg, 2, b]
                            + G[leg, a, 2] * H[leg, 3, b]
                        )
        if worst <= _COM_TOL:
            for leg in range(2):  # massless legs: their pose, for the torques
                if not legf[leg, L_MASS] > 0.0:
                    _pose(leg, legf, pos, rot, rot_eye, axes, ax_k, lcom, sc, R, P, Wx, Cx, SF)
                if legf[leg, L_CANONICAL] > 0.0:  # the links' frames, once placed
                    _rot_canonical(sc[leg], R[leg])
            return True
        if it == _COM_MAX_ITER or not math.isfinite(worst):
            return False
        u0, u1, u2 = _solve3(A, r0, r1, r2)
        pt[0] += u0
        pt[1] += u1
        pt[2] += u2
    return False


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _dynamics(
    scal,
    legf,
    lmass,
    linertia,
    st,
    ph,
    s,
    inv,
    c_plan,
    soles,
    vs,
    acs,
    pt,
    sc,
    R,
    P,
    Wx,
    Cx,
    SF,
    H,
    G,
    A,
    outs,
):
    """Motion, wrenches and torques of one sample at the placed pose (module docstring, 4):
    qd, qdd, tau (2, 6) and the soles' ground wrenches (2, 6); returns the total ground
    force and its moment about the world origin. ``outs``: the arrays it writes, (qd, qdd,
    omega, alpha, accc, fb, mom, wrench, tau, trunk), one tuple so that the call has fewer
    than 30 arguments (Python then passes them as *args, which numba cannot inline)."""
    qd, qdd, omega, alpha, accc, fb, mom, wrench, tau, trunk = outs
    inv_mass = 1.0 / scal[S_BODY_MASS]
    upper_mass = scal[S_UPPER_MASS]
    grav = scal[S_G]
    # Velocities: A v_t = c_dot - sum G H v_sole; qd = H (v_sole - v_t).
    b0 = st[2]
    b1 = st[3]
    b2 = 0.0
    for leg in range(2):
        if not legf[leg, L_MASS] > 0.0:  # (G is not computed for a massless leg)
            continue
        for j in range(3):
            hv = (
                H[leg, j + 1, 0] * vs[leg, 0]
                + H[leg, j + 1, 1] * vs[leg, 1]
                + H[leg, j + 1, 2] * vs[leg, 2]
            )
            b0 -= G[leg, 0, j] * hv
            b1 -= G[leg, 1, j] * hv
            b2 -= G[leg, 2, j] * hv
    vt0, vt1, vt2 = _solve3(A, b0, b1, b2)
    for leg in range(2):
        u0 = vs[leg, 0] - vt0
        u1 = vs[leg, 1] - vt1
        u2 = vs[leg, 2] - vt2
        for j in range(6):
            qd[leg, j] = H[leg, j, 0] * u0 + H[leg, j, 1] * u1 + H[leg, j, 2] * u2
    # Accelerations: qdd1, the closed form's with the trunk not accelerating; then
    # A a_t = c_dd - (the legs' COM acceleration at qdd1) and qdd = qdd1 - H a_t.
    b0 = st[4]
    b1 = st[5]
    b2 = 0.0
    for leg in range(2):
        _qdd_closed(
            sc[leg],
            vs[leg, 0] - vt0,
            vs[leg, 1] - vt1,
            vs[leg, 2] - vt2,
            acs[leg, 0],
            acs[leg, 1],
            acs[leg, 2],
            legf[leg, L_L1],
            legf[leg, L_L2],
            legf[leg, L_SIGNS : L_SIGNS + 6],
            qdd[leg],
        )
        if legf[leg, L_MASS] > 0.0:
            # The legs' COM acceleration at qdd1, a still trunk: its velocity part plus
            # G qdd1 (:func:`_gain`: the COM's rate per unit rate of joints 1-3).
            _rates_bias(P[leg], Wx[leg], Cx[leg], qd[leg], omega[leg], alpha[leg], accc[leg])
            for bb in range(6):
                m = lmass[leg, bb] * inv_mass
                b0 -= m * accc[leg, bb, 0]
                b1 -= m * accc[leg, bb, 1]
                b2 -= m * accc[leg, bb, 2]
            for j in range(3):
                b0 -= G[leg, 0, j] * qdd[leg, j + 1]
                b1 -= G[leg, 1, j] * qdd[leg, j + 1]
                b2 -= G[leg, 2, j] * qdd[leg, j + 1]
    at0, at1, at2 = _solve3(A, b0, b1, b2)
    trunk[0] = vt0
    trunk[1] = vt1
    trunk[2] = vt2
    trunk[3] = at0
    trunk[4] = at1
    trunk[5] = at2
    for leg in range(2):
        for j in range(6):
            qdd[leg, j] -= H[leg, j, 0] * at0 + H[leg, j, 1] * at1 + H[leg, j, 2] * at2
    # Inertial wrenches, the total ground wrench about the world origin, its split.
    fu0 = upper_mass * at0
    fu1 = upper_mass * at1
    fu2 = upper_mass * (at2 + grav)
    F0 = fu0
    F1 = fu1
    F2 = fu2
    M0, M1, M2 = _cross(
        pt[0] + scal[S_UPPER_COM],
        pt[1] + scal[S_UPPER_COM + 1],
        pt[2] + scal[S_UPPER_COM + 2],
        fu0,
        fu1,
        fu2,
    )
    for leg in range(2):
        if not legf[leg, L_MASS] > 0.0:
            continue
        _rates_add(P[leg], Wx[leg], Cx[leg], qdd[leg], at0, at1, at2, alpha[leg], accc[leg])
        for bb in range(6):
            m = lmass[leg, bb]
            f0 = m * accc[leg, bb, 0]
            f1 = m * accc[leg, bb, 1]
            f2 = m * (accc[leg, bb, 2] + grav)
            y0, y1, y2 = _cross(
                Cx[leg, bb, 0] + pt[0], Cx[leg, bb, 1] + pt[1], Cx[leg, bb, 2] + pt[2], f0, f1, f2
            )
            fb[leg, bb, 0] = f0
            fb[leg, bb, 1] = f1
            fb[leg, bb, 2] = f2
            F0 += f0
            F1 += f1
            F2 += f2
            if bb == 0:  # link 0 does not rotate (joint 0 is still)
                mom[leg, 0, 0] = y0
                mom[leg, 0, 1] = y1
                mom[leg, 0, 2] = y2
                M0 += y0
                M1 += y1
                M2 += y2
                continue
            Rb = R[leg, bb]
            # omega and alpha in the link frame, n = I al + om x I om, back to world
            w0 = omega[leg, bb, 0]
            w1 = omega[leg, bb, 1]
            w2 = omega[leg, bb, 2]
            a0 = alpha[leg, bb, 0]
            a1 = alpha[leg, bb, 1]
            a2 = alpha[leg, bb, 2]
            o0 = Rb[0, 0] * w0 + Rb[1, 0] * w1 + Rb[2, 0] * w2
            o1 = Rb[0, 1] * w0 + Rb[1, 1] * w1 + Rb[2, 1] * w2
            o2 = Rb[0, 2] * w0 + Rb[1, 2] * w1 + Rb[2, 2] * w2
            l0 = Rb[0, 0] * a0 + Rb[1, 0] * a1 + Rb[2, 0] * a2
            l1 = Rb[0, 1] * a0 + Rb[1, 1] * a1 + Rb[2, 1] * a2
            l2 = Rb[0, 2] * a0 + Rb[1, 2] * a1 + Rb[2, 2] * a2
            In = linertia[leg, bb]
            io0 = In[0, 0] * o0 + In[0, 1] * o1 + In[0, 2] * o2
            io1 = In[1, 0] * o0 + In[1, 1] * o1 + In[1, 2] * o2
            io2 = In[2, 0] * o0 + In[2, 1] * o1 + In[2, 2] * o2
            x0, x1, x2 = _cross(o0, o1, o2, io0, io1, io2)
            n0 = In[0, 0] * l0 + In[0, 1] * l1 + In[0, 2] * l2 + x0
            n1 = In[1, 0] * l0 + In[1, 1] * l1 + In[1, 2] * l2 + x1
            n2 = In[2, 0] * l0 + In[2, 1] * l1 + In[2, 2] * l2 + x2
            mom[leg, bb, 0] = y0 + Rb[0, 0] * n0 + Rb[0, 1] * n1 + Rb[0, 2] * n2
            mom[leg, bb, 1] = y1 + Rb[1, 0] * n0 + Rb[1, 1] * n1 + Rb[1, 2] * n2
            mom[leg, bb, 2] = y2 + Rb[2, 0] * n0 + Rb[2, 1] * n1 + Rb[2, 2] * n2
            M0 += mom[leg, bb, 0]
            M1 += mom[leg, bb, 1]
            M2 += mom[leg, bb, 2]
    x0, x1, x2 = _cross(c_plan[0], c_plan[1], c_plan[2], F0, F1, F2)
    nc0 = M0 - x0
    nc1 = M1 - x1
    nc2 = M2 - x2
    share = 1.0
    if ph == 0:
        share = 0.5 + (st[0] + 0.5 * s) * inv
    elif ph == 2:
        share = 0.5 + (0.5 * s - st[0]) * inv
    for leg in range(2):
        sh = share if leg == 0 else 1.0 - share
        fg0 = sh * F0
        fg1 = sh * F1
        fg2 = sh * F2
        x0, x1, x2 = _cross(
            c_plan[0] - soles[leg, 0],
            c_plan[1] - soles[leg, 1],
            c_plan[2] - soles[leg, 2],
            fg0,
            fg1,
            fg2,
        )
        ng0 = sh * nc0 + x0
        ng1 = sh * nc1 + x1
        ng2 = sh * nc2 + x2
        wrench[leg, 0] = fg0
        wrench[leg, 1] = fg1
        wrench[leg, 2] = fg2
        wrench[leg, 3] = ng0
        wrench[leg, 4] = ng1
        wrench[leg, 5] = ng2
        y0, y1, y2 = _cross(soles[leg, 0], soles[leg, 1], soles[leg, 2], fg0, fg1, fg2)
        gr0 = y0 + ng0
        gr1 = y1 + ng1
        gr2 = y2 + ng2
        Fj0 = Fj1 = Fj2 = 0.0
        Nj0 = Nj1 = Nj2 = 0.0
        massive = legf[leg, L_MASS] > 0.0
        for j in range(5, -1, -1):
            if massive:
                Fj0 += fb[leg, j, 0]
                Fj1 += fb[leg, j, 1]
                Fj2 += fb[leg, j, 2]
                Nj0 += mom[leg, j, 0]
                Nj1 += mom[leg, j, 1]
                Nj2 += mom[leg, j, 2]
            x0, x1, x2 = _cross(
                P[leg, j, 0] + pt[0],
                P[leg, j, 1] + pt[1],
                P[leg, j, 2] + pt[2],
                Fj0 - fg0,
                Fj1 - fg1,
                Fj2 - fg2,
            )
            tau[leg, j] = (
                Wx[leg, j, 0] * (Nj0 - gr0 - x0)
                + Wx[leg, j, 1] * (Nj1 - gr1 - x1)
                + Wx[leg, j, 2] * (Nj2 - gr2 - x2)
            )
    return F0, F1, F2, M0, M1, M2


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _reciprocals(jp, jr):
    """jr (N_JR, J) from the per-joint parameters jp (module constants R_*)."""
    for col in range(jp.shape[1]):
        gear = jp[J_N, col]
        eta = jp[J_ETA, col]
        jr[R_MOTOR, col] = 1.0 / (gear * eta)
        jr[R_BRAKE, col] = eta / gear
        jr[R_KT, col] = 1.0 / jp[J_KT, col]
        for r, j in ((R_VEL, J_VEL), (R_EFFORT, J_EFFORT), (R_OMEGA, J_OMEGA), (R_U, J_U),
                     (R_IPEAK, J_IPEAK)):  # fmt: skip
            lim = jp[j, col]
            jr[r, col] = 1.0 / lim if math.isfinite(lim) else 0.0


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _drives(cols, jp, jr, need, qd, qdd, tau, qang, i, dt, isq, i_prev, util):
    """The drive model of every joint at one sample (drive.drive_state): the limits'
    utilisations into util (6, JOINT_POSITION .. CURRENT order), the squared currents'
    integral into isq; returns the bus power and the sum of the positive joint powers.
    jr (N_JR, J): the reciprocals of :func:`_reciprocals` (a multiply per joint and sample
    instead of a division)."""
    # Drives, bus power and the limits' utilisations (the flags read once: the stores to
    # isq and i_prev would otherwise reload them at every joint).
    n_rms = need[RMS_CURRENT]
    n_pos = need[JOINT_POSITION]
    n_vel = need[JOINT_VELOCITY]
    n_eff = need[JOINT_EFFORT]
    n_om = need[MOTOR_SPEED]
    n_volt = need[VOLTAGE]
    n_amp = need[CURRENT]
    u_pos = u_vel = u_eff = u_om = u_u = u_i = -np.inf
    p_bus = 0.0
    p_clip = 0.0
    for leg in range(2):
        for j in range(6):
            col = cols[leg, j]
            v = qd[leg, j]
            tq = tau[leg, j]
            gear = jp[J_N, col]
            om_m = gear * v
            moving = abs(v) > _QD_TOL
            if tq * v >= 0.0 or not moving:
                tm = tq * jr[R_MOTOR, col]
            else:
                tm = tq * jr[R_BRAKE, col]
            coul = 0.0
            if moving:
                coul = jp[J_TC, col] * (1.0 if v > 0.0 else -1.0)
            tm = tm + jp[J_JM, col] * gear * qdd[leg, j] + coul + jp[J_FV, col] * om_m
            cur = tm * jr[R_KT, col]
            volt = jp[J_RA, col] * cur + jp[J_KB, col] * om_m
            pw = volt * cur
            p_bus += pw
            if pw > 0.0:
                p_clip += pw
            if n_rms:
                if i > 0:
                    isq[col] += dt * (cur * cur + i_prev[col] * i_prev[col])
                i_prev[col] = cur
            if n_pos:
                lo_ = jp[J_LOWER, col]
                hi_ = jp[J_UPPER, col]
                if math.isfinite(lo_) or math.isfinite(hi_):
                    qa = qang[leg, j]
                    u_pos = max(u_pos, max(qa - hi_, lo_ - qa))
            if n_vel:
                u_vel = max(u_vel, abs(v) * jr[R_VEL, col])
            if n_eff:
                u_eff = max(u_eff, abs(tq) * jr[R_EFFORT, col])
            if n_om:
                u_om = max(u_om, abs(om_m) * jr[R_OMEGA, col])
            if n_volt:
                u_u = max(u_u, abs(volt) * jr[R_U, col])
            if n_amp:
                u_i = max(u_i, abs(cur) * jr[R_IPEAK, col])
    util[0] = u_pos
    util[1] = u_vel
    util[2] = u_eff
    util[3] = u_om
    util[4] = u_u
    util[5] = u_i
    return p_bus, p_clip


@nb.njit(cache=True, error_model="numpy", _nrt=False, nogil=True)
def _score_all(
    V,
    S,
    zc,
    scal,
    legf,
    pos,
    rot,
    rot_eye,
    axes,
    ax_k,
    lcom,
    lmass,
    linertia,
    cols,
    jp,
    need,
    gc_kind,
    stop,
    regen,
    n_samples,
    gc_only,
    out,
    work,
    iwork,
):
    """The loop of :func:`~gaitplan.kernels.physical_layout.score_batch` over its
    candidates, compiled without reference counting (module docstring): its scratch arrays
    are views of ``work`` and ``iwork`` (zeroed; ``physical_layout._WORK_FIXED`` plus the
    sizes that depend on the sample counts)."""
    W = scal[S_W]
    C = scal[S_C]
    dsp = scal[S_DSP]
    grav = scal[S_G]
    ea = scal[S_EA]
    eb = scal[S_EB]
    hx_azr = scal[S_HX]
    hy_azr = scal[S_HY]
    mass = scal[S_MASS]
    gc_lo = scal[S_GC_LO]
    gc_hi = scal[S_GC_HI]
    eps = scal[S_EPS]
    nj = jp.shape[1]
    branches = legf[0, L_BACKWARD] > 0.0 or legf[1, L_BACKWARD] > 0.0
    # Cut a candidate short where a value passes its threshold in stop (not where a knee
    # may bend backward: the numpy pipeline may then find another branch within limits).
    may_stop = not branches
    at = 0
    iat = 0
    tab, at = paper._view(work, at, (9, _N_SEG))
    bnd, at = paper._view(work, at, (_N_BOUND,))
    n = n_samples + 2 * (_N_BOUND - 2)
    ts, at = paper._view(work, at, (n,))
    ss, iat = paper._view(iwork, iat, (n,))
    nbk = _N_BRACKET + 2 * (_N_BOUND - 2)
    tg, at = paper._view(work, at, (nbk,))
    sg, iat = paper._view(iwork, iat, (nbk,))
    sts, at = paper._view(work, at, (n, 8))  # the pattern's state at each sample
    sw, at = paper._view(work, at, (6,))
    soles, at = paper._view(work, at, (2, 3))
    offs, at = paper._view(work, at, (2, 3))
    fgg, at = paper._view(work, at, (2, 3, nbk))
    res, at = paper._view(work, at, (2, 4))
    # per-sample scratch
    c_plan, at = paper._view(work, at, (3,))
    pt, at = paper._view(work, at, (3,))
    off1, at = paper._view(work, at, (3,))
    rate1, at = paper._view(work, at, (3,))
    acc1, at = paper._view(work, at, (3,))
    trunk, at = paper._view(work, at, (6,))
    sc, at = paper._view(work, at, (2, 3, 6))
    R, at = paper._view(work, at, (2, 6, 3, 3))
    P, at = paper._view(work, at, (2, 6, 3))
    Wx, at = paper._view(work, at, (2, 6, 3))
    Cx, at = paper._view(work, at, (2, 6, 3))
    SF, at = paper._view(work, at, (2, 3))
    H, at = paper._view(work, at, (2, 6, 3))
    G, at = paper._view(work, at, (2, 3, 3))
    A, at = paper._view(work, at, (3, 3))
    vs, at = paper._view(work, at, (2, 3))
    acs, at = paper._view(work, at, (2, 3))
    qd, at = paper._view(work, at, (2, 6))
    qdd, at = paper._view(work, at, (2, 6))
    omega, at = paper._view(work, at, (2, 6, 3))
    alpha, at = paper._view(work, at, (2, 6, 3))
    accc, at = paper._view(work, at, (2, 6, 3))
    fb, at = paper._view(work, at, (2, 6, 3))
    mom, at = paper._view(work, at, (2, 6, 3))
    lim_w, at = paper._view(work, at, (6,))
    lim_t, at = paper._view(work, at, (6,))
    util, at = paper._view(work, at, (6,))
    wrench, at = paper._view(work, at, (2, 6))
    tau, at = paper._view(work, at, (2, 6))
    qang, at = paper._view(work, at, (2, 6))
    i_prev, at = paper._view(work, at, (nj,))
    isq, at = paper._view(work, at, (nj,))
    jr, at = paper._view(work, at, (N_JR, nj))
    # the lanes' pass (physical_lanes), where the legs allow it and a batch has company
    LN = lanes.LANES
    XL, at = paper._view(work, at, (lanes.N_ROWS * LN,))
    gtab, at = paper._view(work, at, (LN, 9, _N_SEG))
    gts, at = paper._view(work, at, (LN, n))
    gss, iat = paper._view(iwork, iat, (LN, n))
    gcand, at = paper._view(work, at, (LN, lanes.N_GCAND))
    gst, at = paper._view(work, at, (8,))
    gsw, at = paper._view(work, at, (6,))
    if at > work.shape[0] or iat > iwork.shape[0]:  # score_batch's sizes: never
        for k in range(S.shape[0]):
            out[k, STATUS] = INVALID
        return
    _reciprocals(jp, jr)
    use_lanes = S.shape[0] >= LN and lanes.eligible(legf, nj)
    if use_lanes:
        lanes.fill_params(XL, scal, legf, pos, lcom, lmass, linertia, cols, jp, jr)
    queued = 0
    st = sts[0]  # scratch state (the reach, WB_GEOMETRY) until the pattern's pass fills sts
    soles[0, 1] = 0.5 * W
    soles[1, 1] = -0.5 * W
    for leg in range(2):
        for a in range(3):
            offs[leg, a] = legf[leg, L_GC_OFF + a]
    for k in range(S.shape[0]):
        s = S[k]
        z = zc[k]
        for col in range(N_OUT):
            out[k, col] = np.nan
        if not (math.isfinite(V) and V > 0 and math.isfinite(s) and s > 0):
            out[k, STATUS] = INVALID
            continue
        if not (math.isfinite(z) and z > 0):
            out[k, STATUS] = INVALID
            continue
        if not _setup(V, s, z, W, dsp, grav, ea, eb, tab, bnd):
            out[k, STATUS] = OUT_OF_RANGE
            continue
        om = tab[8, 0]
        T = tab[8, 1]
        t_ss = tab[8, 2]
        inv = 0.5 / tab[8, 4]
        _grid(bnd, n_samples, ts, ss)
        # GC, before any IK.
        gc_w = -np.inf
        gc_t = 0.0
        if gc_kind == GEOMETRY:
            _grid(bnd, _N_BRACKET, tg, sg)
            _reach(tab, T, om, s, C, t_ss, z, tg, sg, soles, offs, st, sw, fgg, res)
            for leg in range(2):
                if res[leg, 0] - gc_hi > gc_w:
                    gc_w = res[leg, 0] - gc_hi
                    gc_t = res[leg, 1]
                if gc_lo - res[leg, 2] > gc_w:
                    gc_w = gc_lo - res[leg, 2]
                    gc_t = res[leg, 3]
        else:
            for i in range(n):
                t = ts[i]
                _state(tab, om, t, ss[i], st)
                _swing(s, C, t_ss, t, _phase(ss[i]), sw)
                e_hi = -np.inf
                e_lo = np.inf
                for leg in range(2):
                    sx = sw[0] if leg == 1 else 0.0
                    sz = sw[1] if leg == 1 else 0.0
                    d0 = sx + legf[leg, L_ANKLE] - (st[0] - scal[S_REF_COM] + legf[leg, L_HIP])
                    d1 = (
                        soles[leg, 1]
                        + legf[leg, L_ANKLE + 1]
                        - (st[1] - scal[S_REF_COM + 1] + legf[leg, L_HIP + 1])
                    )
                    d2 = (
                        sz
                        + legf[leg, L_ANKLE + 2]
                        - (z - scal[S_REF_COM + 2] + legf[leg, L_HIP + 2])
                    )
                    e = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
                    e_hi = max(e_hi, e)
                    e_lo = min(e_lo, e)
                gc_w, gc_t = _better(gc_w, gc_t, max(e_hi - gc_hi, gc_lo - e_lo), t)
        out[k, WORST + gc_kind] = gc_w
        out[k, TIME + gc_kind] = gc_t
        out[k, STATUS] = OK
        if gc_only:
            continue
        reach = gc_w <= scal[S_GC_LIMIT] + scal[S_TOL]
        # Pattern-level constraints (the lumped model's SC, FFL, YML).
        zmp_w = fr_w = yaw_w = -np.inf
        zmp_t = fr_t = yaw_t = 0.0
        stored = need[ZMP] or need[FRICTION] or need[YAW]  # states kept for the body's pass
        if stored:
            for i in range(n):
                t = ts[i]
                seg = ss[i]
                ph = _phase(seg)
                st = sts[i]
                _state(tab, om, t, seg, st)
                p = st[6]
                q = st[7]
                if need[ZMP]:
                    d = _zmp_distance(p, q, ph, s, W, hx_azr, hy_azr)
                    zmp_w, zmp_t = _better(zmp_w, zmp_t, d, t)
                if need[FRICTION]:
                    fr = math.sqrt(st[4] * st[4] + st[5] * st[5]) / grav
                    fr_w, fr_t = _better(fr_w, fr_t, fr, t)
                if need[YAW]:
                    if ph == 0:
                        w = 0.5 + (st[0] + 0.5 * s) * inv
                    elif ph == 2:
                        w = 0.5 + (0.5 * s - st[0]) * inv
                    else:
                        w = 1.0
                    if ph != 1 and w < 0.5:
                        cx = -s if ph == 0 else s
                        cy = -0.5 * W
                    else:
                        cx = 0.0
                        cy = 0.5 * W
                    mz = abs(mass * ((p - cx) * st[5] - (q - cy) * st[4]))
                    yaw_w, yaw_t = _better(yaw_w, yaw_t, mz, t)
            out[k, WORST + ZMP] = zmp_w
            out[k, TIME + ZMP] = zmp_t
            out[k, WORST + FRICTION] = fr_w
            out[k, TIME + FRICTION] = fr_t
            out[k, WORST + YAW] = yaw_w
            out[k, TIME + YAW] = yaw_t
        if not reach:
            out[k, STATUS] = PRUNED
            continue
        if may_stop and (zmp_w > stop[ZMP] or fr_w > stop[FRICTION] or yaw_w > stop[YAW]):
            out[k, STATUS] = STOPPED
            continue
        if use_lanes:  # queued for the lanes' pass, LANES candidates at a time
            g = queued
            for r in range(9):
                for c in range(_N_SEG):
                    gtab[g, r, c] = tab[r, c]
            for i in range(n):
                gts[g, i] = ts[i]
                gss[g, i] = ss[i]
            gcand[g, lanes.G_K] = k
            gcand[g, lanes.G_S] = s
            gcand[g, lanes.G_Z] = z
            gcand[g, lanes.G_OM] = om
            gcand[g, lanes.G_TSS] = t_ss
            gcand[g, lanes.G_INV] = inv
            queued += 1
            if queued == LN:
                lanes.body(XL, queued, gtab, gts, gss, gcand, gst, gsw, cols, need, stop,
                           may_stop, regen, n, out)  # fmt: skip
                queued = 0
            continue
        # The whole body, sample by sample.
        mbz_w = cf_w = cy_w = -np.inf
        mbz_t = cf_t = cy_t = 0.0
        for c in range(6):
            lim_w[c] = -np.inf
            lim_t[c] = 0.0
        for a in range(3):
            off1[a] = -scal[S_REF_COM + a]  # offset p_t - c_plan of the reference posture
        t1 = 0.0
        e = 0.0
        for j in range(nj):
            isq[j] = 0.0
        ok = True
        stopped = False
        knee_back = False
        t_prev = 0.0
        sup_prev = 0.0
        for i in range(n):
            t = ts[i]
            seg = ss[i]
            ph = _phase(seg)
            if stored:
                st = sts[i]
            else:
                st = sts[0]
                _state(tab, om, t, seg, st)
            _swing(s, C, t_ss, t, ph, sw)
            c_plan[0] = st[0]
            c_plan[1] = st[1]
            c_plan[2] = z
            soles[1, 0] = sw[0]
            soles[1, 2] = sw[1]
            vs[1, 0] = sw[2]
            vs[1, 2] = sw[3]
            acs[1, 0] = sw[4]
            acs[1, 2] = sw[5]
            # Warm start: the trunk offset p_t - c (off1 at the sample before) carried to t
            # by its rate and acceleration there (v_t - c_dot, a_t - c_dd; at the first sample
            # the reference posture's offset, as the numpy pipeline starts).
            dt = t - t1 if i > 0 else 0.0
            for a in range(3):
                pt[a] = c_plan[a] + off1[a] + dt * (rate1[a] + 0.5 * dt * acc1[a])
            if not _place(
                scal,
                legf,
                pos,
                rot,
                rot_eye,
                axes,
                ax_k,
                lcom,
                lmass,
                c_plan,
                soles,
                pt,
                sc,
                R,
                P,
                Wx,
                Cx,
                SF,
                H,
                G,
                A,
            ):
                ok = False
                break
            _, _, F2, M0, M1, _ = _dynamics(
                scal,
                legf,
                lmass,
                linertia,
                st,
                ph,
                s,
                inv,
                c_plan,
                soles,
                vs,
                acs,
                pt,
                sc,
                R,
                P,
                Wx,
                Cx,
                SF,
                H,
                G,
                A,
                (qd, qdd, omega, alpha, accc, fb, mom, wrench, tau, trunk),
            )
            # Constraints on the multibody wrenches.
            if need[MB_ZMP]:
                p = -M1 / F2
                q = M0 / F2
                d = _zmp_distance(p, q, ph, s, W, hx_azr, hy_azr)
                mbz_w, mbz_t = _better(mbz_w, mbz_t, d, t)
            if need[CONTACT_FRICTION]:
                ratio = -np.inf
                for leg in range(2):
                    r_leg = _contact_ratio(wrench[leg, 0], wrench[leg, 1], wrench[leg, 2])
                    ratio = max(ratio, r_leg)
                cf_w, cf_t = _better(cf_w, cf_t, ratio, t)
            if need[CONTACT_YAW]:
                cy_w, cy_t = _better(cy_w, cy_t, max(abs(wrench[0, 5]), abs(wrench[1, 5])), t)
            if need[JOINT_POSITION] or branches:
                for leg in range(2):
                    X = sc[leg, 2, 0]
                    Y = sc[leg, 2, 1]
                    c4 = sc[leg, 2, 2]
                    th2, th3, th4 = _leg_angles(sc[leg, 0, 1], sc[leg, 1, 1], Y, X, c4)
                    sg_ = legf[leg, L_SIGNS : L_SIGNS + 6]
                    qang[leg, 0] = 0.0
                    qang[leg, 1] = sg_[1] * th2
                    qang[leg, 2] = sg_[2] * th3
                    qang[leg, 3] = sg_[3] * th4
                    qang[leg, 4] = sg_[4] * -(th3 + th4)
                    qang[leg, 5] = sg_[5] * -th2
                    if legf[leg, L_BACKWARD] > 0.0 and not knee_back:
                        for j in range(6):
                            col = cols[leg, j]
                            qa = qang[leg, j]
                            if max(qa - jp[J_UPPER, col], jp[J_LOWER, col] - qa) > scal[S_TOL]:
                                knee_back = True  # the numpy pipeline may bend it backward
            p_bus, p_clip = _drives(
                cols, jp, jr, need, qd, qdd, tau, qang, i, t - t_prev, isq, i_prev, util
            )
            for c in range(6):
                lim_w[c], lim_t[c] = _better(lim_w[c], lim_t[c], util[c], t)
            if may_stop:
                stopped = mbz_w > stop[MB_ZMP] or cf_w > stop[CONTACT_FRICTION]
                stopped = stopped or cy_w > stop[CONTACT_YAW]
                for c in range(6):
                    stopped = stopped or lim_w[c] > stop[JOINT_POSITION + c]
                if stopped:
                    break
            if regen:
                sup = max(p_bus, 0.0) + eps * min(p_bus, 0.0)
            else:
                sup = p_clip
            if i > 0:
                e += (t - t_prev) * (sup + sup_prev)
            sup_prev = sup
            t_prev = t
            for a in range(3):
                off1[a] = pt[a] - c_plan[a]  # warm-starts the next sample
            rate1[0] = trunk[0] - st[2]
            rate1[1] = trunk[1] - st[3]
            rate1[2] = trunk[2]
            acc1[0] = trunk[3] - st[4]
            acc1[1] = trunk[4] - st[5]
            acc1[2] = trunk[5]
            t1 = t
        if not ok:
            out[k, STATUS] = UNREACHABLE
            continue
        if stopped:
            out[k, STATUS] = STOPPED
            continue
        if knee_back:
            out[k, STATUS] = BRANCH
            continue
        e *= 0.5
        out[k, ENERGY] = e
        out[k, MSR] = e / (mass * grav * s)
        out[k, WORST + MB_ZMP] = mbz_w
        out[k, TIME + MB_ZMP] = mbz_t
        out[k, WORST + CONTACT_FRICTION] = cf_w
        out[k, TIME + CONTACT_FRICTION] = cf_t
        out[k, WORST + CONTACT_YAW] = cy_w
        out[k, TIME + CONTACT_YAW] = cy_t
        for c in range(6):
            out[k, WORST + JOINT_POSITION + c] = lim_w[c]
            out[k, TIME + JOINT_POSITION + c] = lim_t[c]
        if need[RMS_CURRENT]:
            dur = ts[n - 1] - ts[0]
            u_rms = -np.inf
            for col in range(nj):
                if math.isfinite(jp[J_ICONT, col]):
                    u_rms = max(u_rms, math.sqrt(0.5 * isq[col] / dur) / jp[J_ICONT, col])
            out[k, WORST + RMS_CURRENT] = u_rms
            out[k, TIME + RMS_CURRENT] = ts[0]
    if queued > 0:
        lanes.body(XL, queued, gtab, gts, gss, gcand, gst, gsw, cols, need, stop, may_stop,
                   regen, n, out)  # fmt: skip


# numba keys each function's disk cache by this file alone: flush it where a file this module
# compiles in changed (aot.key_jit_cache).
aot.key_jit_cache(globals(), aot.jit_sources("physical"))
