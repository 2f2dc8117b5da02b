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
    nb_ = _N_BOUND
    t0 = bnd[0]
    span = bnd[nb_ - 1] - bnd[0]
    # Boundary samples in time order (inner boundaries are non-decreasing): the b-th is
    # bnd[(b + 1) // 2] in segment b // 2 (each inner boundary twice, ending one segment
    # and starting the next), computed where needed: this allocates nothing.
    m = 2 * (nb_ - 2) + 2
    # Merge with the interior uniform samples (u = linspace(0, 1, n)[1:-1]).
    iu = 1
    ib = 0
    o = 0
    n_u = n - 1
    tu = 0.0
    su = 0
    have_u = False
    while ib < m or iu < n_u:
        if iu < n_u and not have_u:
            tu = t0 + (iu * (1.0 / (n - 1))) * span
            su = 0
            for j in range(1, nb_ - 1):
                if tu >= bnd[j]:
                    su += 1
            have_u = True
        take_u = False
        tb = bnd[(ib + 1) // 2] if ib < m else 0.0
        if ib >= m:
            take_u = True
        elif iu < n_u:
            if tu < tb or (tu == tb and su <= ib // 2):
                take_u = True
        if take_u:
            t[o] = tu
            seg[o] = su
            iu += 1
            have_u = False
        else:
            t[o] = tb
            seg[o] = ib // 2
            ib += 1
        o += 1


@nb.njit(cache=True, inline="always")
def _phase(seg):
    return 0 if seg == 0 else (2 if seg == _N_SEG - 1 else 1)


@nb.njit(cache=True, inline="always")
def _dd(st, sw, sole, off, swing, zc):
    """(f, g, g') of one leg from the COM state st and the swing sole sw at one time."""
    if swing:
        dx = sw[0] + off[0] - st[0]
        dz = sw[1] + off[2] - zc
        vx = sw[2] - st[2]
        vz = sw[3]
        ax = sw[4] - st[4]
        az = sw[5]
    else:
        dx = sole[0] + off[0] - st[0]
        dz = sole[2] + off[2] - zc
        vx = -st[2]
        vz = 0.0
        ax = -st[4]
        az = 0.0
    dy = sole[1] + off[1] - st[1]
    vy = -st[3]
    ay = -st[5]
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
            f, g, gp = _dd(st, sw, soles[leg], offs[leg], leg == 1, zc)
            fgg[leg, 0, i] = f
            fgg[leg, 1, i] = g
            fgg[leg, 2, i] = gp
    tol = _T_RTOL * T
    for leg in range(2):
        sole = soles[leg]
        off = offs[leg]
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
            for _ in range(_MAX_NEWTON):
                _state(tab, om, t, seg, st)
                if swing:
                    _swing(S, C, t_ss, t, ph, sw)
                f, g, gp = _dd(st, sw, sole, off, swing, zc)
                if (g < 0.0) == neg_lo:
                    lo = t
                else:
                    hi = t
                if g == 0.0:
                    break
                t_new = t - g / gp
                if not (t_new > lo and t_new < hi and math.isfinite(t_new)):
                    t_new = 0.5 * (lo + hi)
                done = abs(t_new - t) <= tol or hi - lo <= tol
                t = t_new
                if done:
                    break
            _state(tab, om, t, seg, st)
            if swing:
                _swing(S, C, t_ss, t, ph, sw)
            f, g, gp = _dd(st, sw, sole, off, swing, zc)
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
def _hull_sdf(px, py, S, W, hx, hy):
    ax = -S
    ay = -0.5 * W
    bx = 0.0
    by = 0.5 * W
    vx = (ax + hx, bx + hx, bx + hx, bx - hx, ax - hx, ax - hx)
    vy = (ay - hy, by - hy, by + hy, by + hy, ay + hy, ay - hy)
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
def _leg_power(d0, d1, d2, v0, v1, v2, f0, f1, f2, geo, coef, regen, qlim):
    """(summed motor power [W], largest excursion of a joint angle beyond its range [rad])
    of one leg (closed form, robot/kinematics.py); (NaN, NaN) if unreachable.

    geo: (L1, L2, r_h x, y, z); coef (3, 6): a, b, c of the leg's joints, trunk to foot;
    qlim (19,): the joints' signs (6), lower (6) and upper (6) bounds [rad] (-inf, +inf:
    none), and the knee-backward flag.
    """
    L1 = geo[0]
    L2 = geo[1]
    hx = geo[2]
    hy = geo[3]
    hz = geo[4]
    r2 = d1 * d1 + d2 * d2
    r = math.sqrt(r2)
    D2 = d0 * d0 + r2
    c4 = (D2 - (L1 * L1 + L2 * L2)) * (1.0 / (2.0 * L1 * L2))
    if abs(c4) > 1.0:
        return np.nan, np.nan
    s4 = math.sqrt(1.0 - c4 * c4)
    ir = 1.0 / r
    c2 = -(d2 * ir)
    s2 = d1 * ir
    k1 = c4 * L2 + L1
    k2 = s4 * L2
    Y = -(d0 * k1 + r * k2)
    X = r * k1 - d0 * k2
    iD2 = 1.0 / D2
    # Joint angles as robot/kinematics.py's _fast_motion (theta1 = 0), then q = sign theta.
    th2 = math.atan2(s2, c2)
    th3 = math.atan2(Y, X)
    th4 = math.acos(c4)
    ths = (0.0, th2, th3, th4, -(th3 + th4), -th2)
    excess = -np.inf
    for i in range(6):
        qi = qlim[i] * ths[i]
        e_i = max(qi - qlim[12 + i], qlim[6 + i] - qi)
        if e_i > excess:
            excess = e_i
    s3 = Y * iD2
    c3 = X * iD2
    qd1 = (d1 * v2 - d2 * v1) / r2
    rd = (d1 * v1 + d2 * v2) * ir
    a = rd * r + d0 * v0
    qd3 = a / s4 * (-1.0 / (L1 * L2))
    a = rd * d0 - r * v0
    a -= (c4 * (L1 * L2) + L2 * L2) * qd3
    qd2 = a * iD2
    qd4 = -(qd2 + qd3)
    qd5 = -qd1
    t0 = f0 * hy - f1 * hx
    t1 = f1 * hz - f2 * hy
    t2 = -((hz * f0 - hx * f2) * c2 + (hx * f1 - hy * f0) * s2)
    kx = s3 * L1 + hx
    ky = -(c3 * s2) * L1 + hy
    kz = c3 * c2 * L1 + hz
    t3 = -((kz * f0 - kx * f2) * c2 + (kx * f1 - ky * f0) * s2)
    kx = hx - d0
    ky = hy - d1
    kz = hz - d2
    t4 = -((kz * f0 - kx * f2) * c2 + (kx * f1 - ky * f0) * s2)
    t5 = kz * f1 - ky * f2
    taus = (t0, t1, t2, t3, t4, t5)
    qds = (0.0, qd1, qd2, qd3, qd4, qd5)
    total = 0.0
    for i in range(6):
        tq = taus[i]
        w = qds[i]
        p = coef[0, i] * tq * tq + coef[1, i] * tq * w + coef[2, i] * w * w
        if not regen and p < 0.0:
            p = 0.0
        total += p
    return total, excess


@nb.njit(cache=True, inline="always")
def _view(buf, at, shape):
    """buf[at : at + prod(shape)] as an array of ``shape`` (a view), and the offset after it."""
    size = 1
    for d in shape:
        size *= d
    return buf[at : at + size].reshape(shape), at + size


@nb.njit(cache=True, _nrt=False)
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
    ss, iat = _view(iwork, 0, (n,))
    sg, iat = _view(iwork, iat, (nbk,))
    if at > work.shape[0] or iat > iwork.shape[0]:  # score_batch's sizes: never
        for k in range(S.shape[0]):
            out[k, STATUS] = INVALID
        return
    soles[0, 1] = 0.5 * W
    soles[1, 1] = -0.5 * W
    for leg in range(2):
        for a in range(3):
            offs[leg, a] = legs[leg, a]
    geo_l = legs[0, 6:11]
    geo_r = legs[1, 6:11]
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
        _grid(bnd, _N_BRACKET, tg, sg)
        _reach(tab, T, om, s, C, t_ss, z, tg, sg, soles, offs, st, sw, fgg, res)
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
        _grid(bnd, n_samples, ts, ss)
        zmp_w = -np.inf
        fr_w = -np.inf
        yaw_w = -np.inf
        zmp_t = fr_t = yaw_t = 0.0
        e = 0.0
        p_prev = 0.0
        t_prev = 0.0
        ok_ik = True
        inv = 0.5 / dxh
        q_w = -np.inf
        q_t = ts[0]
        q_leg0 = -np.inf
        q_leg1 = -np.inf
        for i in range(n):
            t = ts[i]
            seg = ss[i]
            ph = _phase(seg)
            _state(tab, om, t, seg, st)
            x, y, xd, yd, xdd, ydd, p, q = st[0], st[1], st[2], st[3], st[4], st[5], st[6], st[7]
            # SC
            if ph == 1:
                d = _box_sdf(p, q - 0.5 * W, hx_azr, hy_azr)
            else:
                d = _hull_sdf(-p if ph == 2 else p, q, s, W, hx_azr, hy_azr)
            if d > zmp_w:
                zmp_w = d
                zmp_t = t
            # FFL
            fr = math.sqrt(xdd * xdd + ydd * ydd) / grav
            if fr > fr_w:
                fr_w = fr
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
            if reach and ok_ik:
                f0 = fsign * xdd
                f1 = fsign * ydd
                f2 = mass * grav
                _swing(s, C, t_ss, t, ph, sw)
                pl, el = _leg_power(
                    legs[0, 3] - x, 0.5 * W + legs[0, 4] - y, legs[0, 5] - z,
                    -xd, -yd, 0.0, w * f0, w * f1, w * f2, geo_l, coef[0], regen, qlims[0],
                )  # fmt: skip
                pr, er = _leg_power(
                    sw[0] + legs[1, 3] - x, -0.5 * W + legs[1, 4] - y, sw[1] + legs[1, 5] - z,
                    sw[2] - xd, -yd, sw[3], (1 - w) * f0, (1 - w) * f1, (1 - w) * f2,
                    geo_r, coef[1], regen, qlims[1],
                )  # fmt: skip
                pw = pl + pr
                q_leg0 = max(q_leg0, el)
                q_leg1 = max(q_leg1, er)
                e_q = max(el, er)
                if e_q > q_w:
                    q_w = e_q
                    q_t = t
                if not math.isfinite(pw):
                    ok_ik = False
                if i > 0:
                    e += 0.5 * (t - t_prev) * (pw + p_prev)
                p_prev = pw
                t_prev = t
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
