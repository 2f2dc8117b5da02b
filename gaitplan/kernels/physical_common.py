"""What the physical kernel's two whole-body passes share: the indices of its packed
inputs, its tolerances and the small compiled helpers of the scalar pass
(:mod:`gaitplan.kernels.physical`) and of the lanes' pass
(:mod:`gaitplan.kernels.physical_lanes`), which both import this module.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from gaitplan.kernels import aot, paper
from gaitplan.kernels.physical_layout import N_JR

#: Indices of the scalars (``scal``).
(
    S_W,
    S_C,
    S_DSP,
    S_G,
    S_EA,
    S_EB,
    S_HX,
    S_HY,
    S_MASS,
    S_BODY_MASS,
    S_UPPER_MASS,
    S_UPPER_COM,  # 3
) = (*range(11), 11)
S_REF_COM = 14  # 3
S_GC_LO, S_GC_HI, S_GC_LIMIT, S_TOL, S_EPS = 17, 18, 19, 20, 21
N_SCAL = 22
#: Indices of a leg's geometry (``legf``, one row per leg).
L_GC_OFF = 0  # 3: ankle + com_offset - hip (joint origins), the analytic reach
L_CF_HIP = 3  # 3: where the hip axes meet, trunk frame
L_CF_ANKLE = 6  # 3: where the ankle axes meet, sole frame
L_L1, L_L2 = 9, 10
L_SIGNS = 11  # 6
L_SOLE = 17  # 3: sole centre in the last joint's frame
L_HIP = 20  # 3: the hip joint origin (leg.hip), trunk frame
L_ANKLE = 23  # 3: leg.ankle, sole frame
L_MASS = 26  # the leg's mass
L_CANONICAL = 27  # 1: the chain of _fk_canonical
L_BACKWARD = 28  # 1: the IK may take the knee-backward branch (kinematics.py)
N_LEGF = 29
#: Per-joint parameters (``jp``, one row each, columns in joint order).
(
    J_N,
    J_ETA,
    J_JM,
    J_TC,
    J_FV,
    J_KT,
    J_RA,
    J_KB,
    J_LOWER,
    J_UPPER,
    J_VEL,
    J_EFFORT,
    J_OMEGA,
    J_U,
    J_IPEAK,
    J_ICONT,
) = range(16)
N_JP = 16

_COM_TOL = 1e-11  # [m], the placement's convergence (numpy: 0.01 COM_TOLERANCE)
_COM_MAX_ITER = 30
_QD_TOL = 1e-9  # [rad/s], drive.QD_TOLERANCE

#: Rows of the per-joint reciprocals (``jr``): 1 / (n eta_g) (motoring), eta_g / n
#: (braking), 1 / K_t, and 1 / limit of the velocity, effort, motor speed, voltage and
#: peak current limits (0 where a joint has none: its utilisation reads 0, below any
#: joint's with the limit, of which the fused path requires one).
R_MOTOR, R_BRAKE, R_KT, R_VEL, R_EFFORT, R_OMEGA, R_U, R_IPEAK = range(N_JR)


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _phase(seg):
    return paper._phase(seg)


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _state(tab, om, t, seg, out):
    paper._state(tab, om, t, seg, out)


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _swing(S, C, t_ss, t, phase, out):
    paper._swing(S, C, t_ss, t, phase, out)


@nb.njit(cache=True, error_model="numpy", _nrt=False)
def _zmp_distance(p, q, ph, S, W, hx, hy):
    """Signed distance of the ZMP (p, q) outside its region in phase ph (model/azr.py)."""
    if ph == 1:
        return paper._box_sdf(p, q - 0.5 * W, hx, hy)
    return paper._hull_sdf(-p if ph == 2 else p, q, S, W, hx, hy)


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _better(worst, when, v, t):
    """(worst, time) after a sample of value v at t: np.argmax's first maximum, NaN first.
    Inlined, as the per-sample helpers below: it runs for every judged kind at every sample.
    Selects, no branch: the lanes' pass calls it in a loop LLVM vectorises."""
    keep = math.isnan(worst) or not (math.isnan(v) or v > worst)
    return (worst if keep else v), (when if keep else t)


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _contact_ratio(fx, fy, fz):
    """|f_xy| / f_z of a sole's ground force (CONTACT_FRICTION): inf where f_z <= 0 carries
    a force, 0 where there is none. Selects, no branch (as :func:`_better`)."""
    fxy = math.sqrt(fx * fx + fy * fy)
    r = fxy / fz if fz > 0.0 else np.inf
    return r if (fz != 0.0 or fxy != 0.0) else 0.0


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _rxry(s2, c2, sb, cb, v0, v1, v2):
    """Rx(t2) Ry(b) v from the sines and cosines (b = 0: sb = 0, cb = 1, Rx(t2) v)."""
    u0 = cb * v0 + sb * v2
    u2 = cb * v2 - sb * v0
    return u0, c2 * v1 - s2 * u2, s2 * v1 + c2 * u2


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _link_sc(i, s2, c2, s3, c3, s34, c34):
    """Link i's rotation Rx(t2 if 1 <= i <= 4 else 0) Ry(b_i) as (s_x, c_x, s_b, c_b), b_i
    theta3 for link 2, theta3 + theta4 for link 3, else 0 (:func:`_canonical_sc`)."""
    sx = s2 if 1 <= i <= 4 else 0.0
    cx = c2 if 1 <= i <= 4 else 1.0
    sb = s3 if i == 2 else (s34 if i == 3 else 0.0)
    cb = c3 if i == 2 else (c34 if i == 3 else 1.0)
    return sx, cx, sb, cb


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _ik_closed(d0, d1, d2, L1, L2):
    """The closed-form IK (robot/kinematics.py) of d = ankle - hip that both passes compute
    (physical._ik, physical_lanes._ik): (c4, s4, s2, c2, s3, c3, X, Y) and the rows 1-3 of H,
    the joint speeds per unit ankle velocity relative to the hip, before the joints' signs:
    (h11, h12, h20, h21, h22, h30, h31, h32) (h10 = 0). s4 and what follows it are NaN
    where |c4| > 1 (the leg cannot reach)."""
    r2 = d1 * d1 + d2 * d2
    r = math.sqrt(r2)
    D2 = d0 * d0 + r2
    l12 = L1 * L2
    c4 = (D2 - (L1 * L1 + L2 * L2)) * (1.0 / (2.0 * l12))
    s4 = math.sqrt(1.0 - c4 * c4)
    ir = 1.0 / r
    c2 = -(d2 * ir)
    s2 = d1 * ir
    k1 = c4 * L2 + L1
    k2 = s4 * L2
    Y = -(d0 * k1 + r * k2)
    X = r * k1 - d0 * k2
    iD2 = 1.0 / D2
    s3 = Y * iD2
    c3 = X * iD2
    # theta2' = (d1 v2 - d2 v1) / r2; theta4' = -(d . v) / (L1 L2 s4);
    # theta3' = (d0 r' - r v0 - N theta4') / D2 with r' = (d1 v1 + d2 v2) / r, N = L2^2 + L1 L2 c4
    h4 = -1.0 / (l12 * s4)
    N = L2 * L2 + l12 * c4
    ir2 = ir * ir
    h11 = -d2 * ir2
    h12 = d1 * ir2
    h30 = h4 * d0
    h31 = h4 * d1
    h32 = h4 * d2
    h20 = (-r - N * h30) * iD2
    h21 = (d0 * d1 * ir - N * h31) * iD2
    h22 = (d0 * d2 * ir - N * h32) * iD2
    return c4, s4, s2, c2, s3, c3, X, Y, h11, h12, h20, h21, h22, h30, h31, h32


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _qdd_angles(dx, dy, dz, c4, s4, v0, v1, v2, a0, a1, a2, L1, L2):
    """The canonical angles' accelerations (theta2'', theta3'', theta4'') of the closed form
    for the ankle's velocity v and acceleration a relative to the hip
    (dynamics.closed_form_qdd; physical._qdd_closed, physical_lanes._qdd_closed), d = ankle -
    hip and cos, sin theta_4 from the IK. The divisors' reciprocals are taken once."""
    r2 = dy * dy + dz * dz
    r = math.sqrt(r2)
    D2 = r2 + dx * dx
    l12 = L1 * L2
    ir = 1.0 / r
    ir2 = ir * ir
    iD2 = 1.0 / D2
    il12 = 1.0 / l12
    is4 = 1.0 / s4
    th2d = (dy * v2 - dz * v1) * ir2
    rd = (dy * v1 + dz * v2) * ir
    th2dd = (dy * a2 - dz * a1) * ir2 - 2.0 * th2d * rd * ir
    rdd = (v1 * v1 + v2 * v2 + dy * a1 + dz * a2 - rd * rd) * ir
    D2d = 2.0 * (dx * v0 + r * rd)
    c4d = 0.5 * D2d * il12
    c4dd = (v0 * v0 + v1 * v1 + v2 * v2 + dx * a0 + dy * a1 + dz * a2) * il12
    th4d = -c4d * is4
    th4dd = -(c4dd + c4 * th4d * th4d) * is4
    psid = (dx * rd - r * v0) * iD2
    psidd = (dx * rdd - r * a0 - psid * D2d) * iD2
    N = L2 * L2 + l12 * c4
    phid = N * th4d * iD2
    phidd = (l12 * c4d * th4d + N * th4dd - phid * D2d) * iD2
    return th2dd, psidd - phidd, th4dd


#: Cephes' atan on |u| <= 0.66: atan(u) = u + u z P(z) / Q(z), z = u^2 (Q monic).
_ATAN_P = (
    -8.750608600031904122785e-1,
    -1.615753718733365076637e1,
    -7.500855792314704667340e1,
    -1.228866684490136173410e2,
    -6.485021904942025371773e1,
)
_ATAN_Q = (
    2.485846490142306297962e1,
    1.650270098316988542046e2,
    4.328810604912902668951e2,
    4.853903996359136964868e2,
    1.945506571482613964425e2,
)
_PI_LO = 1.2246467991473532e-16  # pi - float(pi)


@nb.njit(cache=True, error_model="numpy", _nrt=False, forceinline=True)
def _atan2(y, x):
    """atan2(y, x) within 2 ulp of libm's for finite (y, x), 0 at (0, 0), NaN for a NaN,
    with no branch LLVM cannot make a select: both passes take the joint angles from it,
    so the lanes' pass computes them four at a time (libm's atan2 is a call per lane).

    Reduced to a = min / max of |x|, |y| in [0, 1], then to |u| <= 0.66 by
    atan(a) = pi/4 + atan((a - 1) / (a + 1)) above 0.66 (Cephes' atan), and back through
    the octant: pi/2 - r where |y| > |x|, pi - r where x < 0, the sign of y."""
    P0, P1, P2, P3, P4 = _ATAN_P
    Q0, Q1, Q2, Q3, Q4 = _ATAN_Q
    ax = abs(x)
    ay = abs(y)
    swap = ay > ax
    num = ax if swap else ay
    den = ay if swap else ax
    a = num / den if den > 0.0 else num
    red = a > 0.66
    u = (a - 1.0) / (a + 1.0) if red else a
    z = u * u
    p = (((P0 * z + P1) * z + P2) * z + P3) * z + P4
    q = ((((z + Q0) * z + Q1) * z + Q2) * z + Q3) * z + Q4
    r = u * (z * p / q) + u
    r = 0.25 * math.pi + (r + 0.25 * _PI_LO) if red else r
    r = 0.5 * math.pi - (r - 0.5 * _PI_LO) if swap else r
    r = math.pi - (r - _PI_LO) if x < 0.0 else r
    return math.copysign(r, y)


@nb.njit(cache=True, error_model="numpy", _nrt=False, forceinline=True)
def _acos(c):
    """acos(c) within 2 ulp of libm's on [-1, 1] (NaN outside) as :func:`_atan2` of
    (sqrt((1 - c)(1 + c)), c): 1 - c and 1 + c are exact near the ends."""
    return _atan2(math.sqrt((1.0 - c) * (1.0 + c)), c)


@nb.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _leg_angles(s2, c2, Y, X, c4):
    """The canonical angles theta2, theta3, theta4 from the IK's (s2, c2), (Y, X) and c4."""
    return _atan2(s2, c2), _atan2(Y, X), _acos(c4)


# numba keys each function's disk cache by this file alone (aot.key_jit_cache).
aot.key_jit_cache(globals(), aot.jit_sources("physical"))
