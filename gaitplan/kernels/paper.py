"""The paper model's scorer fused into one compiled pass per candidate (numba).

docs/model.md, "Speed". For each of K candidates (S, z_c) at one speed, one
loop does what the numpy pipeline of :class:`~gaitplan.scoring.problem.Problem`
does over arrays, with the same formulas in the same order:

1. the proposed (or fixed, eta = 0) pattern: V_ss by the same safeguarded
   Newton on the logarithm, the per-segment coefficient tables
   (gaitplan/model/proposed.py), the sample grid of ``n_samples`` uniform
   times plus every boundary as left and right limit (gaitplan/model/pattern.py);
2. the swing foot, the leg force and the support share (model/swing.py,
   model/forces.py);
3. GC from the analytic reach (robot/reach.py: segment ends and the roots of
   d . d' by bracketing and safeguarded Newton), SC (signed distance from the
   AZR or the DSP hull), FFL and YML, each with its worst value and time;
4. where GC holds, both legs' closed-form joint angles, speeds and torques
   (robot/kinematics.py, ``_fast_motion``, the knee-forward branch), the
   largest excursion of an angle beyond its URDF range (``joint_position``,
   scoring/constraints/joint_limits.py), the motor power
   a tau^2 + b tau qd + c qd^2 per joint (clipped at zero without
   regeneration) and its trapezoidal integral over the samples, then J.

A candidate whose knee-forward angles leave the URDF's range on a leg whose
knee may also bend backward gets status BRANCH: the numpy pipeline decides
there whether the knee-backward branch stays inside (robot/kinematics.py,
``leg_motion``).

No array is allocated per sample. The numpy pipeline stays the reference
(tests/test_fused.py checks this kernel against it and against the per-sample
Pinocchio path to 1e-9).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from gaitplan.kernels import aot
from gaitplan.kernels.paper_layout import (
    _N_BOUND,
    _N_BRACKET,
    _N_SEG,
    BRANCH,
    ENERGY,
    FEASIBLE,
    FRICTION,
    GEOMETRY,
    INVALID,
    JOINT_POSITION,
    MARGIN,
    MSR,
    OK,
    OK_,
    OUT_OF_RANGE,
    STATUS,
    TIME,
    UNREACHABLE,
    WORST,
    YAW,
    ZMP,
)

_RTOL_VSS = 1e-14
_MAX_ITER_VSS = 100
_MAX_OMEGA_HALF_PERIOD = 700.0
#: Shortest T_ds [s] the kernel scores (shorter ones underflow; the numpy path scores them).
_MIN_DSP_TIME = 1e-150
#: Shortest step period S / V [s] the kernel scores: model.params.MIN_PERIOD (a test checks
#: they are equal), below which the numpy path refuses the gait (a numba global is frozen
#: into the compiled code, hence a copy here).
_MIN_PERIOD = 1e-60
_T_RTOL = 1e-14
_MAX_NEWTON = 60


@nb.njit(cache=True, inline="always")
def _setup(V, S, zc, W, dsp_ratio, grav, ea, eb, tab, bnd):
    """Pattern coefficients of one candidate into ``tab`` (9, 5) and ``bnd`` (6,).

    Rows of tab: x_t0, x_a, x_b, x_c2, y_t0, y_a, y_b, y_d2; row 8 holds
    (omega, T, T_ss, T_ds, dx) where dx is the COM travel in half a DSP.
    Returns False when the period is below :data:`_MIN_PERIOD` or omega T / 2 overflows
    cosh (the numpy path raises then), or T_ds underflows (the numpy path scores it NaN).
    """
    T = S / V
    t_ds = dsp_ratio * T
    t_ss = T - t_ds
    om = math.sqrt(grav / zc)
    if not S >= _MIN_PERIOD * V:  # the numpy path refuses the gait (params.check_period)
        return False
    if not om * T / 2 <= _MAX_OMEGA_HALF_PERIOD:
        return False
    if not t_ds >= _MIN_DSP_TIME:  # T underflows: the numpy path gives its NaN scores
        return False
    static = V * t_ss <= 2.0 * ea
    if static:
        v_ss = V
    else:
        lo = 2.0 * ea / t_ss
        hi = S / t_ds
        half_ds = 0.5 * t_ds
        half_ss = 0.5 * t_ss
        w_half = om * half_ss
        v = (0.5 * S - ea) / (math.sinh(w_half) / om + half_ds * math.cosh(w_half))
        v = min(max(v, lo), hi)
        for _ in range(_MAX_ITER_VSS):
            inv_v = 1.0 / v
            h = half_ss - ea * inv_v
            wh = om * h
            sh = math.sinh(wh)
            ch = math.cosh(wh)
            g = v * sh / om + half_ds * v * ch
            f = ea + g - 0.5 * S
            dh = ea * inv_v * inv_v
            fp = sh / om + v * ch * dh + half_ds * (ch + v * om * sh * dh)
            if f < 0:
                lo = v
            else:
                hi = v
            dv = math.log(g / (0.5 * S - ea)) * g / fp
            converged = abs(dv) <= _RTOL_VSS * abs(v)
            v_new = v - dv
            if not (v_new > lo and v_new < hi) and not converged:
                v_new = 0.5 * (lo + hi)
            v = v_new
            if converged:
                break
        v_ss = v
    t_c = t_ss if static else 2.0 * ea / v_ss
    h = 0.0 if static else max(0.5 * (t_ss - t_c), 0.0)
    v_ds = v_ss * math.cosh(om * h)
    edge = 0.5 * V * t_ss if static else ea
    q0 = 0.5 * W - eb
    half = 0.5 * om * t_ss
    v_y = om * q0 / (1.0 / math.tanh(half) + 0.5 * om * t_ds)
    k_y = v_y / (om * math.sinh(half))
    c2 = 0.5 * v_ss / om
    x_t0 = (-T / 2, -t_c / 2, 0.0, t_c / 2, T / 2)
    x_a = (-S / 2, -edge, 0.0, edge, S / 2)
    x_b = (v_ds, 0.0, v_ss, 0.0, v_ds)
    x_c2 = (0.0, c2, 0.0, c2, 0.0)
    y_t0 = (-T / 2, 0.0, 0.0, 0.0, T / 2)
    y_a = (0.0, q0, q0, q0, 0.0)
    y_b = (v_y, 0.0, 0.0, 0.0, -v_y)
    y_d2 = (0.0, -0.5 * k_y, -0.5 * k_y, -0.5 * k_y, 0.0)
    for j in range(_N_SEG):
        tab[0, j] = x_t0[j]
        tab[1, j] = x_a[j]
        tab[2, j] = x_b[j]
        tab[3, j] = x_c2[j]
        tab[4, j] = y_t0[j]
        tab[5, j] = y_a[j]
        tab[6, j] = y_b[j]
        tab[7, j] = y_d2[j]
    bnd[0] = -T / 2
    bnd[1] = -t_ss / 2
    bnd[2] = -t_c / 2
    bnd[3] = t_c / 2
    bnd[4] = t_ss / 2
    bnd[5] = T / 2
    tab[8, 0] = om
    tab[8, 1] = T
    tab[8, 2] = t_ss
    tab[8, 3] = t_ds
    # dx = x(T/2) - x(T_ss/2), x(T_ss/2) with the segment to its left (as pattern.segment).
    seg_l = 0
    for j in range(1, _N_BOUND - 1):
        if bnd[j] < t_ss / 2:
            seg_l += 1
    x_end = _com_x(tab, om, T / 2, _N_SEG - 1)
    tab[8, 4] = x_end - _com_x(tab, om, t_ss / 2, seg_l)
    return True


@nb.njit(cache=True, inline="always")
def _com_x(tab, om, t, seg):
    tau = t - tab[0, seg]
    e = math.exp(om * tau)
    return tab[2, seg] * tau + tab[1, seg] + tab[3, seg] * (e - 1.0 / e)


@nb.njit(cache=True, inline="always")
def _state(tab, om, t, seg, out):
    """COM and ZMP (x, y, xd, yd, xdd, ydd, p, q) at t with segment seg's formula."""
    w2 = om * om
    tau = t - tab[0, seg]
    e = math.exp(om * tau)
    ie = 1.0 / e
    b = tab[2, seg]
    p = b * tau + tab[1, seg]
    c2 = tab[3, seg]
    xs = (e - ie) * c2
    out[0] = p + xs
    out[4] = xs * w2
    out[2] = (e + ie) * c2 * om + b
    out[6] = p
    tau = t - tab[4, seg]
    e = math.exp(om * t)
    ie = 1.0 / e
    b = tab[6, seg]
    q = b * tau + tab[5, seg]
    d2 = tab[7, seg]
    yc = (e + ie) * d2
    out[1] = q + yc
    out[5] = yc * w2
    out[3] = (e - ie) * d2 * om + b
    out[7] = q


@nb.njit(cache=True, inline="always")
def _swing(S, C, t_ss, t, phase, out):
    """Swing sole (x, z, xd, zd, xdd, zdd) at t; phase 0 first DSP, 1 SSP, 2 last DSP."""
    if phase == 1:
        k = math.pi / t_ss
        u = k * t
        su = math.sin(u)
        cu = math.cos(u)
        out[0] = su * S
        out[1] = cu * cu * C
        out[2] = cu * (math.pi * S / t_ss)
        out[3] = su * cu * -(2.0 * math.pi * C / t_ss)
        out[4] = -S * k * k * su
        out[5] = -2.0 * C * k * k * (2.0 * cu * cu - 1.0)  # cos(2u)
    else:
        out[0] = -S if phase == 0 else S
        for i in range(1, 6):
            out[i] = 0.0


@nb.njit(cache=True, inline="always")
def _grid(bnd, n, t, seg):
    """pattern.sample_times(n): n uniform times plus inner boundaries twice, sorted.

    Fills t and seg (length n + 2 (N_BOUND - 2)); ties ordered by segment, then
    uniform before boundary (the numpy path's two stable argsorts).
    """
    _grid_impl(bnd, n, t, seg, seg, False)


@nb.njit(cache=True, inline="always")
def _grid_kind(bnd, n, t, seg, kind):
    """:func:`_grid`, and in kind what each sample is: iu >= 1 for the iu-th uniform time,
    -1 - j for the boundary bnd[j] (the sample loop takes its exponentials from tables)."""
    _grid_impl(bnd, n, t, seg, kind, True)


@nb.njit(cache=True, inline="always")
def _grid_impl(bnd, n, t, seg, kind, with_kind):
    """The merge of :func:`_grid` (kind written only where with_kind, a constant)."""
    nb_ = _N_BOUND
    t0 = bnd[0]
    span = bnd[nb_ - 1] - bnd[0]
    # Boundary samples in time order (inner boundaries are non-decreasing): the b-th is
    # bnd[(b + 1) // 2] in segment b // 2 (each inner boundary twice, ending one segment
    # and starting the next), computed where needed: this allocates nothing. Before each,
    # the interior uniform samples (u = linspace(0, 1, n)[1:-1]) that sort before it.
    m = 2 * (nb_ - 2) + 2
    n_u = n - 1
    iu = 1
    o = 0
    tu, su = _uniform_time(bnd, t0, span, n, iu)
    for ib in range(m):
        tb = bnd[(ib + 1) // 2]
        sb = ib // 2
        while iu < n_u and (tu < tb or (tu == tb and su <= sb)):
            t[o] = tu
            seg[o] = su
            if with_kind:
                kind[o] = iu
            o += 1
            iu += 1
            tu, su = _uniform_time(bnd, t0, span, n, iu)
        t[o] = tb
        seg[o] = sb
        if with_kind:
            kind[o] = -1 - (ib + 1) // 2
        o += 1
    while iu < n_u:
        t[o] = tu
        seg[o] = su
        if with_kind:
            kind[o] = iu
        o += 1
        iu += 1
        tu, su = _uniform_time(bnd, t0, span, n, iu)


@nb.njit(cache=True, inline="always")
def _uniform_time(bnd, t0, span, n, iu):
    """The iu-th uniform time of :func:`_grid` and its segment (boundaries at or before it)."""
    tu = t0 + (iu * (1.0 / (n - 1))) * span
    su = 0
    for j in range(1, _N_BOUND - 1):
        if tu >= bnd[j]:
            su += 1
    return tu, su


#: Layout of the per-candidate tables of the sample loop (``pre``, :func:`_tables`).
_P_XF, _P_XFI, _P_EB, _P_IEB, _P_CB, _P_SB = 0, 5, 10, 16, 22, 28
_P_E1, _P_IE1, _P_R, _P_IR, _P_C1, _P_S1, _P_CD, _P_SD = 34, 35, 36, 37, 38, 39, 40, 41
#: ... and the same 8 for the reach's bracketing grid.
_P_G = 42
_N_PRE = 50


@nb.njit(cache=True, inline="always")
def _tables(tab, bnd, om, t_ss, n, pre):
    """The exponentials and the swing's sin, cos the sample loops need, per candidate.

    On the uniform times t_i = t0 + (i / (n - 1)) span of :func:`_grid`, exp(om t_i) =
    exp(om t_1) R^(i - 1) with R = exp(om span / (n - 1)), and (cos, sin)(k t_i), k = pi /
    T_ss, advance by a rotation through k span / (n - 1): the loop multiplies instead of
    calling exp and sincos (the recurrences drift by about one ulp a step: 1e-14 relative
    over a step's 64 samples). At the boundaries they are evaluated directly. The x formula
    needs exp(om (t - t0_seg)) = exp(om t) exp(-om t0_seg): xf, xfi are exp(-+om t0_seg).
    The segments start at t0_seg = -T/2, -T_c/2, 0, T_c/2, T/2 (:func:`_setup`), which are
    bnd[0], bnd[2], 0, bnd[3] and bnd[5], and the boundaries are symmetric (bnd[5 - j] =
    -bnd[j], and -om t0 = om (-t0) exactly): xf and xfi are the boundaries' exponentials
    (exp(0) = 1), and the boundaries' cos and sin are those of the first half (cos even,
    sin odd; libm's are symmetric): 6 exp and 3 sincos instead of 16 and 6.
    """
    for j in range(_N_BOUND):
        e = math.exp(om * bnd[j])
        pre[_P_EB + j] = e
        pre[_P_IEB + j] = 1.0 / e
    for j, b in enumerate((0, 2, -1, 3, 5)):
        pre[_P_XFI + j] = 1.0 if b < 0 else pre[_P_EB + b]
        pre[_P_XF + j] = 1.0 if b < 0 else pre[_P_EB + _N_BOUND - 1 - b]
    k = math.pi / t_ss
    for j in range(_N_BOUND // 2):
        u = k * bnd[j]
        c = math.cos(u)
        s = math.sin(u)
        pre[_P_CB + j] = c
        pre[_P_SB + j] = s
        pre[_P_CB + _N_BOUND - 1 - j] = c
        pre[_P_SB + _N_BOUND - 1 - j] = -s
    _uniform_tables(bnd, om, k, n, pre, _P_E1)
    _uniform_tables(bnd, om, k, _N_BRACKET, pre, _P_G)


@nb.njit(cache=True, inline="always")
def _uniform_tables(bnd, om, k, n, pre, at):
    """The recurrences of :func:`_tables` on n uniform times into pre[at : at + 8]:
    exp(+-om t_1), exp(+-om dt), (cos, sin)(k t_1), (cos, sin)(k dt)."""
    span = bnd[_N_BOUND - 1] - bnd[0]
    t1 = bnd[0] + (1 * (1.0 / (n - 1))) * span
    step = (1.0 / (n - 1)) * span
    e = math.exp(om * t1)
    pre[at] = e
    pre[at + 1] = 1.0 / e
    e = math.exp(om * step)
    pre[at + 2] = e
    pre[at + 3] = 1.0 / e
    pre[at + 4] = math.cos(k * t1)
    pre[at + 5] = math.sin(k * t1)
    pre[at + 6] = math.cos(k * step)
    pre[at + 7] = math.sin(k * step)


@nb.njit(cache=True, inline="always")
def _sample_exps(kd, pre, e_u, ie_u, c_u, s_u, r_u, ir_u, cd, sd):
    """exp(+-om t) and the swing's (cos, sin)(k t) at a sample of kind kd (:func:`_grid_kind`):
    at the next uniform time the recurrences' values (e_u, ie_u, c_u, s_u), which advance by
    (r_u, ir_u) and the rotation (cd, sd); at boundary -1 - kd the tables of :func:`_tables`.
    Returns (ey, iey, cu, su) and the recurrences' values for the next sample."""
    if kd >= 0:
        c_n, s_n = c_u * cd - s_u * sd, s_u * cd + c_u * sd
        return e_u, ie_u, c_u, s_u, e_u * r_u, ie_u * ir_u, c_n, s_n
    b = -1 - kd
    return pre[_P_EB + b], pre[_P_IEB + b], pre[_P_CB + b], pre[_P_SB + b], e_u, ie_u, c_u, s_u


@nb.njit(cache=True, inline="always")
def _seg_coef(tab, pre, seg):
    """Segment seg's column of tab and its xf, xfi (:func:`_tables`) for :func:`_state_e`,
    which the sample loops read once a segment (their samples are in segment order): in
    the loop, a load of tab or pre reloads its row's address too (the scratch's views may
    alias the loop's stores, so LLVM keeps neither in registers)."""
    return (
        tab[0, seg], tab[1, seg], tab[2, seg], tab[3, seg],
        tab[4, seg], tab[5, seg], tab[6, seg], tab[7, seg],
        pre[_P_XF + seg], pre[_P_XFI + seg],
    )  # fmt: skip


@nb.njit(cache=True, inline="always")
def _state_e(co, om, t, ey, iey):
    """:func:`_state` given its segment's coefficients co (:func:`_seg_coef`) and the
    exponentials ey, iey = exp(+-om t) (those of x, exp(+-om (t - t0_seg)), are ey xf and
    iey xfi); returns (x, y, xd, yd, xdd, ydd, p, q)."""
    x_t0, x_a, x_b, x_c2, y_t0, y_a, y_b, y_d2, xf, xfi = co
    ex = ey * xf
    iex = iey * xfi
    w2 = om * om
    tau = t - x_t0
    p = x_b * tau + x_a
    xs = (ex - iex) * x_c2
    x = p + xs
    xdd = xs * w2
    xd = (ex + iex) * x_c2 * om + x_b
    tau = t - y_t0
    q = y_b * tau + y_a
    yc = (ey + iey) * y_d2
    y = q + yc
    ydd = yc * w2
    yd = (ey - iey) * y_d2 * om + y_b
    return x, y, xd, yd, xdd, ydd, p, q


@nb.njit(cache=True, inline="always")
def _phase(seg):
    return 0 if seg == 0 else (2 if seg == _N_SEG - 1 else 1)


@nb.njit(cache=True, inline="always")
def _dd(st, sw, ends, swing, zc):
    """(f, g, g') of one leg (its :func:`_leg_ends`) from the COM state st and the swing
    sole sw at one time."""
    return _dd_v(
        st[0], st[1], st[2], st[3], st[4], st[5],
        sw[0], sw[1], sw[2], sw[3], sw[4], sw[5], ends, swing, zc,
    )  # fmt: skip


@nb.njit(cache=True, inline="always")
def _leg_ends(sole, off):
    """What :func:`_dd_v` needs of a leg's sole and offset: (sole + off) per axis, and the
    offset's x and z (the swing leg's sole moves in x and z)."""
    return sole[0] + off[0], sole[1] + off[1], sole[2] + off[2], off[0], off[2]


@nb.njit(cache=True, inline="always")
def _dd_v(x, y, xd, yd, xdd, ydd, s0, s1, s2, s3, s4, s5, ends, swing, zc):
    """:func:`_dd` from the values of st (x .. ydd), sw (s0 .. s5) and the leg's
    :func:`_leg_ends`."""
    c0, c1, c2, o0, o2 = ends
    if swing:
        dx = s0 + o0 - x
        dz = s1 + o2 - zc
        vx = s2 - xd
        vz = s3
        ax = s4 - xdd
        az = s5
    else:
        dx = c0 - x
        dz = c2 - zc
        vx = -xd
        vz = 0.0
        ax = -xdd
        az = 0.0
    dy = c1 - y
    vy = -yd
    ay = -ydd
    f = dx * dx + dy * dy + dz * dz
    g = dx * vx + dy * vy + dz * vz
    gp = vx * vx + vy * vy + vz * vz + dx * ax + dy * ay + dz * az
    return f, g, gp


@nb.njit(cache=True, inline="always")
def _reach(tab, T, om, S, C, t_ss, zc, tg, sg, soles, offs, st, sw, fgg, res):
    """Longest and shortest |d| of both legs with their times into res (2, 4); robot/reach.py.

    soles, offs (2, 3): each leg's sole (the swing leg's x, z come from the swing
    foot) and offset; fgg (2, 3, n) scratch for f, g, g' on the grid tg, sg.
    """
    n = tg.shape[0]
    for i in range(n):
        _state(tab, om, tg[i], sg[i], st)
        _swing(S, C, t_ss, tg[i], _phase(sg[i]), sw)
        for leg in range(2):
            f, g, gp = _dd(st, sw, _leg_ends(soles[leg], offs[leg]), leg == 1, zc)
            fgg[leg, 0, i] = f
            fgg[leg, 1, i] = g
            fgg[leg, 2, i] = gp
    _reach_roots(tab, T, om, S, C, t_ss, zc, tg, sg, soles, offs, st, sw, fgg, res)


@nb.njit(cache=True, inline="always")
def _reach_grid_e(tab, om, S, C, t_ss, zc, tg, sg, kg, pre, soles, offs, fgg):
    """The grid pass of :func:`_reach` (f, g, g' of both legs into fgg) with the
    exponentials and the swing's sin, cos from :func:`_tables` (pre; the grid's kinds kg
    from :func:`_grid_kind`, its uniform recurrences at _P_G)."""
    e_u = pre[_P_G + 0]
    ie_u = pre[_P_G + 1]
    r_u = pre[_P_G + 2]
    ir_u = pre[_P_G + 3]
    c_u = pre[_P_G + 4]
    s_u = pre[_P_G + 5]
    cd = pre[_P_G + 6]
    sd = pre[_P_G + 7]
    k = math.pi / t_ss
    kx = math.pi * S / t_ss  # _swing's factors, in its order of operations
    kz = -(2.0 * math.pi * C / t_ss)
    kxx = -S * k * k
    kzz = -2.0 * C * k * k
    ends = (_leg_ends(soles[0], offs[0]), _leg_ends(soles[1], offs[1]))
    cur = 0
    co = _seg_coef(tab, pre, cur)
    for i in range(tg.shape[0]):
        t = tg[i]
        seg = sg[i]
        kd = kg[i]
        if seg != cur:
            cur = seg
            co = _seg_coef(tab, pre, cur)
        ey, iey, cu, su, e_u, ie_u, c_u, s_u = _sample_exps(
            kd, pre, e_u, ie_u, c_u, s_u, r_u, ir_u, cd, sd
        )
        x, y, xd, yd, xdd, ydd, _, _ = _state_e(co, om, t, ey, iey)
        ph = _phase(seg)
        if ph == 1:
            w0 = su * S
            w1 = cu * cu * C
            w2 = cu * kx
            w3 = su * cu * kz
            w4 = kxx * su
            w5 = kzz * (2.0 * cu * cu - 1.0)
        else:
            w0 = -S if ph == 0 else S
            w1 = w2 = w3 = w4 = w5 = 0.0
        for leg in range(2):
            f, g, gp = _dd_v(
                x, y, xd, yd, xdd, ydd, w0, w1, w2, w3, w4, w5,
                ends[leg], leg == 1, zc,
            )  # fmt: skip
            fgg[leg, 0, i] = f
            fgg[leg, 1, i] = g
            fgg[leg, 2, i] = gp


@nb.njit(cache=True, inline="always")
def _reach_roots(tab, T, om, S, C, t_ss, zc, tg, sg, soles, offs, st, sw, fgg, res):
    """:func:`_reach` after its grid pass (fgg filled): the extremes of |d| on the grid and
    at the roots of d . d' between its points, into res."""
    n = tg.shape[0]
    tol = _T_RTOL * T
    for leg in range(2):
        ends = _leg_ends(soles[leg], offs[leg])
        swing = leg == 1
        fmax = -np.inf
        fmin = np.inf
        tmax = 0.0
        tmin = 0.0
        for i in range(n):
            f = fgg[leg, 0, i]
            if f > fmax:
                fmax = f
                tmax = tg[i]
            if f < fmin:
                fmin = f
                tmin = tg[i]
        for i in range(n - 1):
            if sg[i] != sg[i + 1]:
                continue
            inward = 1e-6 * (tg[i + 1] - tg[i])
            g_lo = fgg[leg, 1, i] + fgg[leg, 2, i] * inward
            g_hi = fgg[leg, 1, i + 1] - fgg[leg, 2, i + 1] * inward
            if not g_lo * g_hi < 0.0:
                continue
            lo = tg[i] + inward
            hi = tg[i + 1] - inward
            t = lo - g_lo * (hi - lo) / (g_hi - g_lo)
            if not (t > lo and t < hi):
                t = 0.5 * (lo + hi)
            neg_lo = g_lo < 0.0
            seg = sg[i]
            ph = _phase(seg)
            converged = False
            for _ in range(_MAX_NEWTON):
                _state(tab, om, t, seg, st)
                if swing:
                    _swing(S, C, t_ss, t, ph, sw)
                f, g, gp = _dd(st, sw, ends, swing, zc)
                if (g < 0.0) == neg_lo:
                    lo = t
                else:
                    hi = t
                step = g / gp
                # Converged at t (f is its value there): g is zero, or Newton's step is
                # below the tolerance (its target can then fall a round-off outside the
                # bracket, which t has just become an end of: bisecting there would restart
                # from the bracket's middle), as robot/reach.py's _solve.
                if g == 0.0 or abs(step) <= tol:
                    converged = True
                    break
                t_new = t - step
                if not (t_new > lo and t_new < hi and math.isfinite(t_new)):
                    t_new = 0.5 * (lo + hi)
                done = abs(t_new - t) <= tol or hi - lo <= tol
                t = t_new
                if done:
                    break
            if not converged:
                _state(tab, om, t, seg, st)
                if swing:
                    _swing(S, C, t_ss, t, ph, sw)
                f, g, gp = _dd(st, sw, ends, swing, zc)
            if f > fmax:
                fmax = f
                tmax = t
            if f < fmin:
                fmin = f
                tmin = t
        res[leg, 0] = math.sqrt(fmax)
        res[leg, 1] = tmax
        res[leg, 2] = math.sqrt(fmin)
        res[leg, 3] = tmin


@nb.njit(cache=True, inline="always")
def _box_sdf(px, py, hx, hy):
    dx = abs(px) - hx
    dy = abs(py) - hy
    inside = min(max(dx, dy), 0.0)
    dx = max(dx, 0.0)
    dy = max(dy, 0.0)
    return math.sqrt(dx * dx + dy * dy) + inside


@nb.njit(cache=True, inline="always")
def _hull_vertices(S, W, hx, hy):
    """The DSP support hull's six vertices (x, y), in order around it: the two soles'
    rectangles (half sizes hx, hy) at (-S, -W/2) and (0, W/2) and the edges joining them."""
    ax = -S
    ay = -0.5 * W
    bx = 0.0
    by = 0.5 * W
    vx = (ax + hx, bx + hx, bx + hx, bx - hx, ax - hx, ax - hx)
    vy = (ay - hy, by - hy, by + hy, by + hy, ay + hy, ay - hy)
    return vx, vy


@nb.njit(cache=True, inline="always")
def _hull_sdf(px, py, S, W, hx, hy):
    vx, vy = _hull_vertices(S, W, hx, hy)
    dist = np.inf
    inside = True
    for i in range(6):
        x0 = vx[i]
        y0 = vy[i]
        x1 = vx[(i + 1) % 6]
        y1 = vy[(i + 1) % 6]
        ex = x1 - x0
        ey = y1 - y0
        rx = px - x0
        ry = py - y0
        len2 = ex * ex + ey * ey
        safe = len2 if len2 > 0 else 1.0
        u = min(max((rx * ex + ry * ey) / safe, 0.0), 1.0)
        fx = rx - u * ex
        fy = ry - u * ey
        d = math.sqrt(fx * fx + fy * fy)
        cross = ex * ry - ey * rx
        dist = min(dist, d)
        inside = inside and cross >= 0.0
    return -dist if inside else dist


@nb.njit(cache=True, inline="always")
def _hull_prep(S, W, hx, hy, hull):
    """The DSP hull's edges for :func:`_hull_sdf_pre` into hull (6, 5): per edge its start
    (x0, y0), its vector (ex, ey) and 1 / |e|^2 (1 where the edge is degenerate), as
    :func:`_hull_sdf` computes them at every sample."""
    vx, vy = _hull_vertices(S, W, hx, hy)
    for i in range(6):
        x0 = vx[i]
        y0 = vy[i]
        ex = vx[(i + 1) % 6] - x0
        ey = vy[(i + 1) % 6] - y0
        len2 = ex * ex + ey * ey
        hull[i, 0] = x0
        hull[i, 1] = y0
        hull[i, 2] = ex
        hull[i, 3] = ey
        hull[i, 4] = 1.0 / (len2 if len2 > 0 else 1.0)


@nb.njit(cache=True, inline="always")
def _hull_sdf_pre(px, py, hull):
    """:func:`_hull_sdf` with the edges of :func:`_hull_prep`: one sqrt (of the least
    squared distance; sqrt is monotone, so this is the least distance) and no division."""
    d2 = np.inf
    inside = True
    for i in range(6):
        ex = hull[i, 2]
        ey = hull[i, 3]
        rx = px - hull[i, 0]
        ry = py - hull[i, 1]
        u = min(max((rx * ex + ry * ey) * hull[i, 4], 0.0), 1.0)
        fx = rx - u * ex
        fy = ry - u * ey
        d2 = min(d2, fx * fx + fy * fy)
        inside = inside and ex * ry - ey * rx >= 0.0
    d = math.sqrt(d2)
    return -d if inside else d


@nb.njit(cache=True, inline="always")
def _leg_power(d0, d1, d2, v0, v1, v2, f0, f1, f2, geo, cf, floor):
    """Summed motor power [W] of one leg (closed form, robot/kinematics.py's _fast_motion,
    theta1 = 0), and what its joint angles are computed from: (power, s2, c2, Y, X, c4, s3,
    sin phi, cos phi) with theta2 = atan2(s2, c2), theta3 = atan2(Y, X), theta4 = acos(c4),
    phi = theta3 + theta4 (sin, cos by the sum formulas) and sin theta3 = s3.

    d: the trunk COM relative to the ankle, v its velocity, f the leg's force; geo: the
    leg's (L1, L2, r_h x, y, z, L1^2 + L2^2, 1 / (2 L1 L2), L1 L2, -1 / (L1 L2), L2^2);
    cf: a (6), b (6), c (6) of its joints, trunk to foot; floor: 0 without regeneration
    (negative powers count zero), else -inf. Out of reach (|c4| > 1) sqrt(1 - c4^2) is
    NaN, and so is the power (the caller stops there).
    """
    L1, L2, hx, hy, hz, l2sum, i2l, l12, m12, l22 = geo
    r2 = d1 * d1 + d2 * d2
    r = math.sqrt(r2)
    D2 = d0 * d0 + r2
    c4 = (D2 - l2sum) * i2l
    s4 = math.sqrt(1.0 - c4 * c4)  # NaN where |c4| > 1: the leg cannot reach
    ir = 1.0 / r
    c2 = -(d2 * ir)
    s2 = d1 * ir
    k1 = c4 * L2 + L1
    k2 = s4 * L2
    Y = -(d0 * k1 + r * k2)
    X = r * k1 - d0 * k2
    iD2 = 1.0 / D2
    s3 = Y * iD2  # |(X, Y)| = D2: (c3, s3) = (cos, sin) theta3
    c3 = X * iD2
    qd1 = (d1 * v2 - d2 * v1) * (ir * ir)
    rd = (d1 * v1 + d2 * v2) * ir
    a = rd * r + d0 * v0
    qd3 = a / s4 * m12
    a = rd * d0 - r * v0
    a -= (c4 * l12 + l22) * qd3
    qd2 = a * iD2
    qd4 = -(qd2 + qd3)
    qd5 = -qd1
    # tau = J^T F. Joints 2-4 (pitch axis (0, c2, s2) after the roll) carry -(k x F) . axis
    # = -k . g about a point k of the leg, g = axis x F: the hip r_h, the knee r_h + L1
    # (s3, -c3 s2, c3 c2) and the ankle r_h - d. With c2^2 + s2^2 = 1 and
    # d1 s2 - d2 c2 = r the knee's and ankle's torques follow from the hip's.
    gx = s2 * f1 - c2 * f2
    gy = -(s2 * f0)
    gz = c2 * f0
    t0 = f0 * hy - f1 * hx
    t1 = f1 * hz - f2 * hy
    t2 = -(hx * gx + hy * gy + hz * gz)
    t3 = t2 - L1 * (s3 * gx + c3 * f0)
    t4 = t2 + (d0 * gx - f0 * r)
    t5 = (hz - d2) * f1 - (hy - d1) * f2
    # joint 0 does not move (qd0 = 0): only its a tau^2 term
    p = cf[0] * t0 * t0
    total = 0.0 if p < floor else p
    total += _motor(cf[1], cf[7], cf[13], t1, qd1, floor)
    total += _motor(cf[2], cf[8], cf[14], t2, qd2, floor)
    total += _motor(cf[3], cf[9], cf[15], t3, qd3, floor)
    total += _motor(cf[4], cf[10], cf[16], t4, qd4, floor)
    total += _motor(cf[5], cf[11], cf[17], t5, qd5, floor)
    sphi = s3 * c4 + c3 * s4
    cphi = c3 * c4 - s3 * s4
    return total, s2, c2, Y, X, c4, s3, sphi, cphi


@nb.njit(cache=True, inline="always")
def _store_leg(ag, i, res):
    """The outputs res of :func:`_leg_power` at sample i into ag (9, n)."""
    for j in range(9):
        ag[j, i] = res[j]


@nb.njit(cache=True, inline="always")
def _motor(a, b, c, tq, w, floor):
    """Motor power a tau^2 + b tau qd + c qd^2 of a joint, zero below floor (0 or -inf;
    NaN stays NaN)."""
    p = a * tq * tq + b * tq * w + c * w * w
    return 0.0 if p < floor else p


@nb.njit(cache=True, inline="always")
def _leg_geo(geo):
    """The constants of one leg for :func:`_leg_power` from geo (L1, L2, r_h x, y, z)."""
    L1 = geo[0]
    L2 = geo[1]
    return (
        L1, L2, geo[2], geo[3], geo[4],
        L1 * L1 + L2 * L2, 1.0 / (2.0 * L1 * L2), L1 * L2, -1.0 / (L1 * L2), L2 * L2,
    )  # fmt: skip


@nb.njit(cache=True, inline="always")
def _leg_coef(c):
    """A leg's a (6), b (6), c (6) from its (3, 6) coefficients, as one tuple."""
    return (
        c[0, 0], c[0, 1], c[0, 2], c[0, 3], c[0, 4], c[0, 5],
        c[1, 0], c[1, 1], c[1, 2], c[1, 3], c[1, 4], c[1, 5],
        c[2, 0], c[2, 1], c[2, 2], c[2, 3], c[2, 4], c[2, 5],
    )  # fmt: skip


#: Angle trackers (``trk``): per leg (stride _TRK_LEG) and angle k (theta2, theta3, theta4,
#: phi; stride 10) the largest then the smallest value of a monotone surrogate of the
#: angle, each with (value, time, three numbers the angle is computed from); then
#: (_TRK_EXACT on) the same for the angles themselves at samples where a surrogate does
#: not apply (computed there with atan2).
_TRK_LEG = 40
_TRK_EXACT = 80
_N_TRK = 160


@nb.njit(cache=True, inline="always")
def _track(trk, o, v, t, a, b, c):
    """Record (v, t, a, b, c) at trk[o] if v is the largest so far, at trk[o + 5] if the
    smallest (first time on ties; NaN never)."""
    if v > trk[o]:
        trk[o] = v
        trk[o + 1] = t
        trk[o + 2] = a
        trk[o + 3] = b
        trk[o + 4] = c
    if v < trk[o + 5]:
        trk[o + 5] = v
        trk[o + 6] = t
        trk[o + 7] = a
        trk[o + 8] = b
        trk[o + 9] = c


@nb.njit(cache=True, inline="always")
def _track_leg(trk, leg, ts, ag, n):
    """Track one leg's joint angles over the samples (times ts, the IK pass's outputs ag)
    by surrogates, without atan2 or acos.

    theta2 = atan2(s2, c2) increases with s2 while c2 > 0 (|theta2| < pi/2), theta3 with
    s3 while X > 0, theta4 = acos(c4) decreases with c4, phi = theta3 + theta4 increases
    with sin phi while X > 0 and cos phi > 0 (then -pi/2 < phi < pi/2). The angles are
    computed at the extremes only (:func:`_leg_excess`); elsewhere exactly, with atan2,
    in a second loop that runs only where some sample needs it. The surrogates' extremes
    stay in registers with their samples (a call in the loop would spill them; in trk an
    update stores five numbers, and a surrogate moving monotonically updates at every
    sample) and are recorded in trk as :func:`_track` records them after the loop.
    """
    o = leg * _TRK_LEG
    hi0 = hi1 = hi2 = hi3 = -np.inf
    lo0 = lo1 = lo2 = lo3 = np.inf
    ih0 = ih1 = ih2 = ih3 = il0 = il1 = il2 = il3 = -1
    exact = False
    for i in range(n):
        s2 = ag[1, i]
        c4 = ag[5, i]
        if ag[2, i] > 0.0:
            if s2 > hi0:
                hi0, ih0 = s2, i
            if s2 < lo0:
                lo0, il0 = s2, i
        else:
            exact = True
        if -c4 > hi2:
            hi2, ih2 = -c4, i
        if -c4 < lo2:
            lo2, il2 = -c4, i
        if ag[4, i] > 0.0:
            s3 = ag[6, i]
            if s3 > hi1:
                hi1, ih1 = s3, i
            if s3 < lo1:
                lo1, il1 = s3, i
            if ag[8, i] > 0.0:
                sphi = ag[7, i]
                if sphi > hi3:
                    hi3, ih3 = sphi, i
                if sphi < lo3:
                    lo3, il3 = sphi, i
            else:
                exact = True
        else:
            exact = True
    _record(trk, o, hi0, ih0, ts, ag, True)
    _record(trk, o + 5, lo0, il0, ts, ag, True)
    _record(trk, o + 10, hi1, ih1, ts, ag, False)
    _record(trk, o + 15, lo1, il1, ts, ag, False)
    _record(trk, o + 20, hi2, ih2, ts, ag, False)
    _record(trk, o + 25, lo2, il2, ts, ag, False)
    _record(trk, o + 30, hi3, ih3, ts, ag, False)
    _record(trk, o + 35, lo3, il3, ts, ag, False)
    if not exact:
        return
    for i in range(n):
        t = ts[i]
        c2 = ag[2, i]
        X = ag[4, i]
        c4 = ag[5, i]
        if not c2 > 0.0:
            _track(trk, _TRK_EXACT + o, math.atan2(ag[1, i], c2), t, 0.0, 0.0, 0.0)
        if X > 0.0:
            if not ag[8, i] > 0.0:
                th = math.atan2(ag[3, i], X) + math.acos(c4)
                _track(trk, _TRK_EXACT + o + 30, th, t, 0.0, 0.0, 0.0)
        else:
            th3 = math.atan2(ag[3, i], X)
            _track(trk, _TRK_EXACT + o + 10, th3, t, 0.0, 0.0, 0.0)
            _track(trk, _TRK_EXACT + o + 30, th3 + math.acos(c4), t, 0.0, 0.0, 0.0)


@nb.njit(cache=True, inline="always")
def _record(trk, o, v, i, ts, ag, theta2):
    """Write the extreme v of a surrogate found at sample i (none where i < 0) into trk[o]
    as :func:`_track` records it: with its time and (s2, c2, 0) for theta2, else (Y, X, c4)."""
    if i < 0:
        return
    trk[o] = v
    trk[o + 1] = ts[i]
    if theta2:
        trk[o + 2] = ag[1, i]
        trk[o + 3] = ag[2, i]
        trk[o + 4] = 0.0
    else:
        trk[o + 2] = ag[3, i]
        trk[o + 3] = ag[4, i]
        trk[o + 4] = ag[5, i]


@nb.njit(cache=True, inline="always")
def _angle(trk, o, k):
    """The angle k recorded at trk[o] (its surrogate's extreme), as the numpy path computes it."""
    if k == 2:
        return math.acos(trk[o + 4])
    a = math.atan2(trk[o + 2], trk[o + 3])
    return a + math.acos(trk[o + 4]) if k == 3 else a


@nb.njit(cache=True, inline="always")
def _pick(v, t, bv, bt, larger):
    """The better of (v, t) and (bv, bt): the larger (or smaller) value, the earlier on ties."""
    if (v > bv if larger else v < bv) or (v == bv and t < bt):
        return v, t
    return bv, bt


@nb.njit(cache=True, inline="always")
def _extreme(trk, o, k, side, t0):
    """(angle, time) of angle k's largest (side 0) or smallest (side 1) value over the
    samples, from its surrogate's and its exact tracker (o: the leg's and angle's slot)."""
    larger = side == 0
    s = o + 5 * side
    v = -np.inf if larger else np.inf
    t = t0
    if trk[s] != v:  # the surrogate recorded a sample
        v = _angle(trk, s, k)
        t = trk[s + 1]
    e = _TRK_EXACT + s
    if trk[e] != (-np.inf if larger else np.inf):
        v, t = _pick(trk[e], trk[e + 1], v, t, larger)
    return v, t


@nb.njit(cache=True, inline="always")
def _joint_excess(a_hi, t_hi, a_lo, t_lo, neg, sign, lo, up):
    """(largest excursion, time) beyond [lo, up] over the samples of joint angle
    q = sign theta, theta = -angle if neg else the angle, whose largest value over the
    samples is a_hi (at t_hi) and smallest a_lo (at t_lo) (:func:`_extreme`).
    max over samples of q - up is max q - up exactly (rounding is monotone), and likewise
    lo - min q."""
    if neg:
        a_hi, t_hi, a_lo, t_lo = -a_lo, t_lo, -a_hi, t_hi
    if sign >= 0.0:
        q_hi, tq_hi, q_lo, tq_lo = sign * a_hi, t_hi, sign * a_lo, t_lo
    else:
        q_hi, tq_hi, q_lo, tq_lo = sign * a_lo, t_lo, sign * a_hi, t_hi
    return _pick(lo - q_lo, tq_lo, q_hi - up, tq_hi, True)


@nb.njit(cache=True, inline="always")
def _angle_excess(trk, o, k, neg, sign, lo, up, t0):
    """:func:`_joint_excess` of angle k (o: the leg's and angle's slot in trk)."""
    a_hi, t_hi = _extreme(trk, o, k, 0, t0)
    a_lo, t_lo = _extreme(trk, o, k, 1, t0)
    return _joint_excess(a_hi, t_hi, a_lo, t_lo, neg, sign, lo, up)


@nb.njit(cache=True, inline="always")
def _leg_excess(trk, leg, qlim, t0):
    """(largest excursion of one leg's joint angles beyond their ranges over the samples,
    its first time) as the numpy path's joint_position sees it; t0: the first sample's time.
    qlim (19,): the joints' signs (6), lower (6) and upper (6) bounds."""
    o = leg * _TRK_LEG
    q0 = qlim[0] * 0.0  # joint 0 does not move
    best = max(q0 - qlim[12], qlim[6] - q0)
    bt = t0
    # joints 1..5: theta2, theta3, theta4, -(theta3 + theta4), -theta2 (theta2's extremes
    # found once for joints 1 and 5)
    a_hi, t_hi = _extreme(trk, o, 0, 0, t0)
    a_lo, t_lo = _extreme(trk, o, 0, 1, t0)
    v, t = _joint_excess(a_hi, t_hi, a_lo, t_lo, False, qlim[1], qlim[7], qlim[13])
    best, bt = _pick(v, t, best, bt, True)
    v, t = _angle_excess(trk, o + 10, 1, False, qlim[2], qlim[8], qlim[14], t0)
    best, bt = _pick(v, t, best, bt, True)
    v, t = _angle_excess(trk, o + 20, 2, False, qlim[3], qlim[9], qlim[15], t0)
    best, bt = _pick(v, t, best, bt, True)
    v, t = _angle_excess(trk, o + 30, 3, True, qlim[4], qlim[10], qlim[16], t0)
    best, bt = _pick(v, t, best, bt, True)
    v, t = _joint_excess(a_hi, t_hi, a_lo, t_lo, True, qlim[5], qlim[11], qlim[17])
    best, bt = _pick(v, t, best, bt, True)
    return best, bt


@nb.njit(cache=True, inline="always")
def _view(buf, at, shape):
    """buf[at : at + prod(shape)] as an array of ``shape`` (a view), and the offset after it."""
    size = 1
    for d in shape:
        size *= d
    return buf[at : at + size].reshape(shape), at + size


@nb.njit(cache=True, error_model="numpy", _nrt=False, nogil=True)
def _score_all(V, S, zc, params, regen, n_samples, gc_only, out, work, iwork):
    """The loop of :func:`~gaitplan.kernels.paper_layout.score_batch` over its candidates,
    compiled without numba's reference counting: the views it takes per sample (of
    ``params`` and of the scratch arrays, all views of ``work`` and ``iwork``) would
    otherwise each cost an atomic increment and decrement (measured: 11 % of the kernel)."""
    scal = params[0:12]
    legs = params[12:40].reshape((2, 14))
    coef = params[40:76].reshape((2, 3, 6))
    lim = params[76:80]
    scale = params[80:84]
    tolerance = params[84]
    judge_q = params[85] != 0.0
    qlims = params[86:124].reshape((2, 19))
    lim_q = params[124]
    scale_q = params[125]
    W, C, dsp, grav = scal[0], scal[1], scal[2], scal[3]
    ea, eb, hx_azr, hy_azr = scal[4], scal[5], scal[6], scal[7]
    mass, fsign, gc_lo, gc_hi = scal[8], scal[9], scal[10], scal[11]
    n = n_samples + 2 * (_N_BOUND - 2)
    nbk = _N_BRACKET + 2 * (_N_BOUND - 2)
    tab, at = _view(work, 0, (9, _N_SEG))
    bnd, at = _view(work, at, (_N_BOUND,))
    ts, at = _view(work, at, (n,))
    tg, at = _view(work, at, (nbk,))
    st, at = _view(work, at, (8,))
    sw, at = _view(work, at, (6,))
    soles, at = _view(work, at, (2, 3))
    offs, at = _view(work, at, (2, 3))
    fgg, at = _view(work, at, (2, 3, nbk))
    res, at = _view(work, at, (2, 4))
    pre, at = _view(work, at, (_N_PRE,))
    hull, at = _view(work, at, (6, 5))
    trk, at = _view(work, at, (_N_TRK,))
    ss, iat = _view(iwork, 0, (n,))
    sg, iat = _view(iwork, iat, (nbk,))
    ks, iat = _view(iwork, iat, (n,))
    kg, iat = _view(iwork, iat, (nbk,))
    # the IK pass's inputs (per quantity) and outputs (per leg and quantity), contiguous
    # over the samples
    ps, at = _view(work, at, (11, n))
    la, at = _view(work, at, (2, 9, n))
    if at > work.shape[0] or iat > iwork.shape[0]:  # score_batch's sizes: never
        for k in range(S.shape[0]):
            out[k, STATUS] = INVALID
        return
    soles[0, 1] = 0.5 * W
    soles[1, 1] = -0.5 * W
    for leg in range(2):
        for a in range(3):
            offs[leg, a] = legs[leg, a]
    floor = -np.inf if regen else 0.0  # motor powers below count zero
    f2 = mass * grav
    # the parts of the legs' d that do not change (the numpy path's order of additions)
    dl1 = 0.5 * W + legs[0, 4]
    dr1 = -0.5 * W + legs[1, 4]
    lx = legs[0, 3]
    rx = legs[1, 3]
    rz = legs[1, 5]
    k_count = S.shape[0]
    for k in range(k_count):
        s = S[k]
        z = zc[k]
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
        dxh = tab[8, 4]
        # GC: the analytic reach of both legs (longest, then shortest; left, then right).
        _tables(tab, bnd, om, t_ss, n_samples, pre)
        _grid_kind(bnd, _N_BRACKET, tg, sg, kg)
        _reach_grid_e(tab, om, s, C, t_ss, z, tg, sg, kg, pre, soles, offs, fgg)
        _reach_roots(tab, T, om, s, C, t_ss, z, tg, sg, soles, offs, st, sw, fgg, res)
        gc_w = -np.inf
        gc_t = 0.0
        for leg in range(2):
            if res[leg, 0] - gc_hi > gc_w:
                gc_w = res[leg, 0] - gc_hi
                gc_t = res[leg, 1]
            if gc_lo - res[leg, 2] > gc_w:
                gc_w = gc_lo - res[leg, 2]
                gc_t = res[leg, 3]
        out[k, WORST + GEOMETRY] = gc_w
        out[k, TIME + GEOMETRY] = gc_t
        out[k, MARGIN + GEOMETRY] = (lim[GEOMETRY] - gc_w) / scale[GEOMETRY]
        out[k, STATUS] = OK
        if gc_only:
            continue
        reach = gc_w <= lim[GEOMETRY] + tolerance
        _grid_kind(bnd, n_samples, ts, ss, ks)
        _hull_prep(s, W, hx_azr, hy_azr, hull)
        for j in range(0, _N_TRK, 10):  # the angle trackers: largest -inf, smallest +inf
            for m in range(5):
                trk[j + m] = -np.inf
                trk[j + 5 + m] = np.inf
        zmp_w = -np.inf
        a2_w = -np.inf  # FFL tracks the squared acceleration (sqrt is monotone)
        yaw_w = -np.inf
        zmp_t = fr_t = yaw_t = 0.0
        e = 0.0
        p_prev = 0.0
        t_prev = 0.0
        ok_ik = True
        inv = 0.5 / dxh
        dl2 = legs[0, 5] - z
        kx = math.pi * s / t_ss  # the swing foot's speeds per (cos, sin) (_swing)
        kz = -(2.0 * math.pi * C / t_ss)
        # running exp(+-om t) and (cos, sin)(pi t / T_ss) on the uniform times (_tables)
        e_u = pre[_P_E1]
        ie_u = pre[_P_IE1]
        r_u = pre[_P_R]
        ir_u = pre[_P_IR]
        c_u = pre[_P_C1]
        s_u = pre[_P_S1]
        cd = pre[_P_CD]
        sd = pre[_P_SD]
        cur = 0
        co = _seg_coef(tab, pre, cur)
        for i in range(n):
            t = ts[i]
            seg = ss[i]
            kd = ks[i]
            if seg != cur:
                cur = seg
                co = _seg_coef(tab, pre, cur)
            ph = _phase(seg)
            ey, iey, cu, su, e_u, ie_u, c_u, s_u = _sample_exps(
                kd, pre, e_u, ie_u, c_u, s_u, r_u, ir_u, cd, sd
            )
            x, y, xd, yd, xdd, ydd, p, q = _state_e(co, om, t, ey, iey)
            # SC
            if ph == 1:
                d = _box_sdf(p, q - 0.5 * W, hx_azr, hy_azr)
            else:
                d = _hull_sdf_pre(-p if ph == 2 else p, q, hull)
            if d > zmp_w:
                zmp_w = d
                zmp_t = t
            # FFL
            a2 = xdd * xdd + ydd * ydd
            if a2 > a2_w:
                a2_w = a2
                fr_t = t
            # share and YML
            if ph == 0:
                w = 0.5 + (x + 0.5 * s) * inv
            elif ph == 2:
                w = 0.5 + (0.5 * s - x) * inv
            else:
                w = 1.0
            if ph != 1 and w < 0.5:
                cx = -s if ph == 0 else s
                cy = -0.5 * W
            else:
                cx = 0.0
                cy = 0.5 * W
            mz = abs(fsign * ((p - cx) * ydd - (q - cy) * xdd))
            if mz > yaw_w:
                yaw_w = mz
                yaw_t = t
            if reach:
                # what the IK pass computes the legs' inputs from: the COM's state, the
                # left leg's share, and the right (swinging) leg's ankle relative to the
                # COM and its rates, with the swing sole (_swing): x, z and their rates
                if ph == 1:
                    swx = su * s
                    swz = cu * cu * C
                    swxd = cu * kx
                    swzd = su * cu * kz
                else:
                    swx = -s if ph == 0 else s
                    swz = 0.0
                    swxd = 0.0
                    swzd = 0.0
                ps[0, i] = x
                ps[1, i] = y
                ps[2, i] = xd
                ps[3, i] = yd
                ps[4, i] = xdd
                ps[5, i] = ydd
                ps[6, i] = w
                ps[7, i] = swx + rx - x
                ps[8, i] = swz + rz - z
                ps[9, i] = swxd - xd
                ps[10, i] = swzd
        if reach:
            # The IK pass, a loop per leg (of its own: its values stay in registers),
            # branch-free over arrays contiguous in the samples: LLVM's loop vectoriser
            # runs it on four samples at once (the same operations, the same results). It
            # does so only where the loop reads at most nine arrays and no load in it (of
            # params) might alias its stores. Where a sample is out of reach the power is
            # NaN and the motion fails: the numpy path stops there, and nothing computed
            # after it is read.
            geo = _leg_geo(legs[0, 6:11])
            cf = _leg_coef(coef[0])
            ag = la[0]
            for i in range(n):
                w = ps[6, i]
                _store_leg(ag, i, _leg_power(
                    lx - ps[0, i], dl1 - ps[1, i], dl2, -ps[2, i], -ps[3, i], 0.0,
                    w * (fsign * ps[4, i]), w * (fsign * ps[5, i]), w * f2, geo, cf, floor,
                ))  # fmt: skip
            geo = _leg_geo(legs[1, 6:11])
            cf = _leg_coef(coef[1])
            ag = la[1]
            for i in range(n):
                w = 1 - ps[6, i]
                _store_leg(ag, i, _leg_power(
                    ps[7, i], dr1 - ps[1, i], ps[8, i], ps[9, i], -ps[3, i], ps[10, i],
                    w * (fsign * ps[4, i]), w * (fsign * ps[5, i]), w * f2, geo, cf, floor,
                ))  # fmt: skip
            for i in range(n):
                t = ts[i]
                pw = la[0, 0, i] + la[1, 0, i]
                if not math.isfinite(pw):
                    ok_ik = False
                    break
                if i > 0:
                    e += 0.5 * (t - t_prev) * (pw + p_prev)
                p_prev = pw
                t_prev = t
            if ok_ik and judge_q:
                for leg in range(2):
                    _track_leg(trk, leg, ts, la[leg], n)
        fr_w = math.sqrt(a2_w) / grav if a2_w >= 0.0 else -np.inf
        q_leg0, t_leg0 = _leg_excess(trk, 0, qlims[0], ts[0])
        q_leg1, t_leg1 = _leg_excess(trk, 1, qlims[1], ts[0])
        q_w, q_t = _pick(q_leg1, t_leg1, q_leg0, t_leg0, True)
        out[k, WORST + ZMP] = zmp_w
        out[k, TIME + ZMP] = zmp_t
        out[k, WORST + FRICTION] = fr_w
        out[k, TIME + FRICTION] = fr_t
        out[k, WORST + YAW] = yaw_w
        out[k, TIME + YAW] = yaw_t
        motion = reach and ok_ik
        out[k, ENERGY] = e if motion else np.nan
        out[k, STATUS] = UNREACHABLE if reach and not ok_ik else OK
        if motion and judge_q:
            for leg, e_leg in ((0, q_leg0), (1, q_leg1)):
                if e_leg > tolerance and qlims[leg, 18] != 0.0:
                    out[k, STATUS] = BRANCH  # the knee-backward branch may stay inside
        msr = e / (mass * grav * s) if motion else np.nan
        out[k, MSR] = msr
        feasible = motion and math.isfinite(msr)
        for c in range(4):
            w_c = out[k, WORST + c]
            ok_c = w_c <= lim[c] + tolerance
            m_c = (lim[c] - w_c) / scale[c]
            if c == GEOMETRY and ok_c and not motion:  # no motion although GC holds: it fails
                ok_c = False
                m_c = min(m_c, 0.0)
            out[k, OK_ + c] = 1.0 if ok_c else 0.0
            out[k, MARGIN + c] = m_c
            feasible = feasible and ok_c
        # joint_position: judged on the motion (none: not judged, as the numpy pipeline)
        if motion and judge_q:
            ok_q = q_w <= lim_q + tolerance
            out[k, WORST + JOINT_POSITION] = q_w
            out[k, TIME + JOINT_POSITION] = q_t
            out[k, MARGIN + JOINT_POSITION] = (lim_q - q_w) / scale_q
            out[k, OK_ + JOINT_POSITION] = 1.0 if ok_q else 0.0
            feasible = feasible and ok_q
        else:
            out[k, WORST + JOINT_POSITION] = np.nan if judge_q else -np.inf
            out[k, TIME + JOINT_POSITION] = np.nan
            out[k, MARGIN + JOINT_POSITION] = np.nan
            out[k, OK_ + JOINT_POSITION] = 1.0
        out[k, FEASIBLE] = 1.0 if feasible else 0.0


# numba keys each function's disk cache by this file alone: flush it where a file this module
# compiles in changed (aot.key_jit_cache).
aot.key_jit_cache(globals(), aot.jit_sources("paper"))
