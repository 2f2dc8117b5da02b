"""The proposed variable-ZMP pattern and the fixed-ZMP baseline (docs/model.md section 3).

Sagittal plane, one step t in [-T/2, T/2] with the left foot supporting at x = 0:

    first half DSP, -T/2 <= t < -T_ss/2:  x = -S/2 + V_ds (t + T/2),        p = x
    decelerate, -T_ss/2 <= t < -t_c/2:    x = -e + (V_ss/omega) sinh(omega (t + t_c/2)), p = -e
    cross,      -t_c/2 <= t <= t_c/2:     x = V_ss t,                        p = x
    accelerate,  t_c/2 < t <= T_ss/2:     x = +e + (V_ss/omega) sinh(omega (t - t_c/2)), p = +e
    last half DSP, T_ss/2 < t <= T/2:     x = S/2 + V_ds (t - T/2),          p = x

with V_ds = V_ss cosh(omega h), h = (T_ss - t_c)/2 and e = V_ss t_c / 2. In the dynamic
case (V T_ss > 2 eta a) e = eta a, t_c = 2 eta a / V_ss and V_ss is the root of

    eta a + (V_ss/omega) sinh(omega h) + (T_ds/2) V_ss cosh(omega h) = S/2,

found by a vectorised safeguarded Newton iteration inside [2 eta a / T_ss, S / T_ds]. In
the static case (V T_ss <= 2 eta a) the COM moves at V throughout: V_ss = V_ds = V,
t_c = T_ss, h = 0 and e = V T_ss / 2 <= eta a (the decelerate and accelerate segments
have zero length). eta = 0 gives t_c = 0 (the cross segment has zero length).

Lateral plane: in SSP the ZMP sits at the AZR's inner edge q0 = W/2 - eta b,

    SSP:  y = q0 - K cosh(omega t),   K = V_y / (omega sinh(omega T_ss/2))
    DSP:  y = V_y (t + T/2) before,   y = -V_y (t - T/2) after,   q = y
    V_y = omega q0 / (coth(omega T_ss/2) + omega T_ds/2)

Every segment has the form x = a + b (t - t0) + c sinh(omega (t - t0)) (sagittal) and
y = a + b (t - t0) + d cosh(omega t) (lateral), so that the ZMP of the LIPM,
p = x - xdd/omega^2, is a + b (t - t0) exactly. The coefficients are tabulated per
segment, shape (K, 5), and gathered by segment index: one copy of the maths serves one
gait and a batch of thousands.
"""

from __future__ import annotations

import math

import numpy as np

from gaitplan.exceptions import GaitplanError, ParameterError
from gaitplan.model.pattern import COMState, GaitBatch, StepPattern

#: Relative tolerance of the V_ss root.
_RTOL = 1e-14
_MAX_ITER = 100


class ProposedPattern(StepPattern):
    """Shin and Kim's variable-ZMP pattern (docs/model.md section 3), batched over candidates.

    Attributes (all (K, 1) arrays, [m], [s], [m/s]):
        v_ss: V_ss, COM speed while crossing the AZR in SSP (the slowest) [m/s].
        v_ds: V_ds = V_ss cosh(omega h), constant COM speed in DSP [m/s].
        t_c: t_c, duration of the constant-speed crossing [s].
        h: h = (T_ss - t_c)/2, duration of the deceleration (and acceleration) [s].
        edge: e = V_ss t_c / 2, the sagittal ZMP position while decelerating (-e) and
            accelerating (+e); equals eta a in the dynamic case [m].
        static: True where V T_ss <= 2 eta a (the COM moves at V throughout).
        q0: W/2 - eta b, the lateral ZMP in SSP [m].
        v_y: V_y, lateral COM speed in DSP [m/s].
        k_y: K = V_y / (omega sinh(omega T_ss/2)), lateral cosh amplitude [m].
        newton_iterations: iterations the V_ss root finder used (an int).
    """

    name = "proposed"

    # -- setup ----------------------------------------------------------------
    def _setup(self) -> None:
        g = self.gait
        omega = g.omega
        period, t_ss, t_ds = g.period, g.t_ss, g.t_ds
        v, s = g.speed, g.step_length
        ea = self.eta * self.foot.half_length  # eta a [m]
        eb = self.eta * self.foot.half_width  # eta b [m]

        _check_range(g)
        static = v * t_ss <= 2.0 * ea
        v_ss, n_iter = _solve_v_ss(ea, s, omega, t_ss, t_ds, ~static)
        v_ss = np.where(static, v, v_ss)
        t_c = np.where(static, t_ss, 2.0 * ea / v_ss)
        h = np.where(static, 0.0, np.maximum(0.5 * (t_ss - t_c), 0.0))
        v_ds = v_ss * np.cosh(omega * h)
        edge = np.where(static, 0.5 * v * t_ss, ea)

        q0 = 0.5 * g.step_width - eb
        half = 0.5 * omega * t_ss
        v_y = omega * q0 / (1.0 / np.tanh(half) + 0.5 * omega * t_ds)
        k_y = v_y / (omega * np.sinh(half))

        self.v_ss, self.v_ds, self.t_c, self.h, self.edge = v_ss, v_ds, t_c, h, edge
        self.static = static
        self.q0, self.v_y, self.k_y = np.broadcast_to(q0, v.shape).copy(), v_y, k_y
        self.newton_iterations = n_iter

        zero = np.zeros_like(v)
        # Sagittal x = a + b (t - t0) + c sinh(omega (t - t0)), per segment 0..4.
        self._x_t0 = np.hstack([-period / 2, -t_c / 2, zero, t_c / 2, period / 2])
        self._x_a = np.hstack([-s / 2, -edge, zero, edge, s / 2])
        self._x_b = np.hstack([v_ds, zero, v_ss, zero, v_ds])
        c2 = 0.5 * v_ss / omega  # half the sinh amplitude V_ss / omega
        self._x_c2 = np.hstack([zero, c2, zero, c2, zero])
        # Lateral y = a + b (t - t0) + d cosh(omega t), per segment 0..4.
        q0k = self.q0
        self._y_t0 = np.hstack([-period / 2, zero, zero, zero, period / 2])
        self._y_a = np.hstack([zero, q0k, q0k, q0k, zero])
        self._y_b = np.hstack([v_y, zero, zero, zero, -v_y])
        self._y_d2 = 0.5 * np.hstack([zero, -k_y, -k_y, -k_y, zero])  # half of d

    def _ssp_kinks(self) -> np.ndarray:
        """-t_c/2 and +t_c/2 (equal to -+T_ss/2 in the static case, 0 for eta = 0)."""
        return np.hstack([-self.t_c / 2, self.t_c / 2])

    # -- evaluation -----------------------------------------------------------
    def _evaluate(self, t: np.ndarray, seg: np.ndarray) -> COMState:
        omega = self.gait.omega
        w2 = omega * omega

        # Flat gather from the (K, 5) tables: row k, column seg[k, n]. The outputs and the
        # scratch arrays are slices of two blocks and all arithmetic is in place: for a big
        # batch, page faults on fresh arrays cost more than the arithmetic, and numpy backs
        # blocks of >= 4 MB with huge pages.
        shape = np.broadcast_shapes(np.shape(t), seg.shape)
        out = np.empty((8, *shape))
        x, y, xd, yd, xdd, ydd, p, q = out
        scratch = np.empty((4, *shape))
        tau, iex, b = scratch[0], scratch[1], scratch[2]
        idx = scratch[3].view(np.int64)
        np.add(seg, 5 * np.arange(seg.shape[0])[:, None], out=idx)

        def take(table: np.ndarray, dest: np.ndarray) -> np.ndarray:
            return table.take(idx, out=dest, mode="clip")

        # Sagittal: x = a + b tau + c sinh(omega tau), tau = t - t0.
        take(self._x_t0, tau)
        np.subtract(t, tau, out=tau)
        np.multiply(omega, tau, out=xd)
        np.exp(xd, out=xd)  # e^(omega tau)
        np.reciprocal(xd, out=iex)
        take(self._x_b, b)
        np.multiply(b, tau, out=p)
        p += take(self._x_a, tau)
        c2 = take(self._x_c2, tau)  # c / 2
        np.subtract(xd, iex, out=xdd)  # 2 sinh
        xdd *= c2  # c sinh = x - p
        np.add(p, xdd, out=x)
        xdd *= w2
        xd += iex  # 2 cosh
        xd *= c2
        xd *= omega
        xd += b
        # Lateral: y = a + b (t - t0) + d cosh(omega t).
        take(self._y_t0, tau)
        np.subtract(t, tau, out=tau)
        np.multiply(omega, t, out=yd)
        np.exp(yd, out=yd)  # e^(omega t)
        np.reciprocal(yd, out=iex)
        take(self._y_b, b)
        np.multiply(b, tau, out=q)
        q += take(self._y_a, tau)
        d2 = take(self._y_d2, tau)  # d / 2
        np.add(yd, iex, out=ydd)  # 2 cosh
        ydd *= d2  # d cosh = y - q
        np.add(q, ydd, out=y)
        ydd *= w2
        yd -= iex  # 2 sinh
        yd *= d2
        yd *= omega
        yd += b
        return COMState(x=x, y=y, xd=xd, yd=yd, xdd=xdd, ydd=ydd, p=p, q=q)


class FixedZMPPattern(ProposedPattern):
    """The fixed-ZMP baseline (Kajita's 3D-LIPM): the proposed pattern with eta = 0.

    The ZMP sits at the support sole's centre in SSP in both planes, whatever
    ``foot.eta`` says; ``foot`` is kept as given, so constraints still check the
    robot's real AZR.
    """

    name = "fixed"
    uses_eta = False


#: Largest omega T / 2 for which cosh and exp stay finite in float64 (e^709 ~ 8e307).
_MAX_OMEGA_HALF_PERIOD = 700.0


def _check_range(g: GaitBatch) -> None:
    """Reject candidates whose omega T / 2 would overflow cosh: the pattern is not representable.

    omega T / 2 = sqrt(g / z_c) S / (2 V); the error names the factor further from a walk's
    scale (|log10| of V [m/s], S [m] or z_c [m]), as :func:`~gaitplan.model.params.check_period`
    does: ``--speed 1e-300`` names the speed, ``--z-min 1e-300`` the COM height.
    """
    wt = g.omega * g.period / 2
    bad = ~(wt <= _MAX_OMEGA_HALF_PERIOD)
    if bad.any():
        k = int(np.flatnonzero(bad.reshape(-1))[0])
        v, s = float(g.speed[k, 0]), float(g.step_length[k, 0])
        z, omega = float(g.com_height[k, 0]), float(g.omega[k, 0])
        why = f"(omega T/2 would exceed {_MAX_OMEGA_HALF_PERIOD:g} and cosh overflow)"
        scale = {"speed": abs(math.log10(v)), "step_length": abs(math.log10(s)),
                 "com_height": abs(math.log10(z))}  # fmt: skip
        named = max(scale, key=scale.get)
        if named == "com_height":
            z_min = g.gravity * (s / (2 * _MAX_OMEGA_HALF_PERIOD * v)) ** 2
            raise ParameterError("com_height", z, f"> {z_min:.3g} m for V = {v:g} m/s, "
                                 f"S = {s:g} m {why}")  # fmt: skip
        if named == "step_length":
            s_max = 2 * _MAX_OMEGA_HALF_PERIOD * v / omega
            raise ParameterError("step_length", s, f"< {s_max:.3g} m for V = {v:g} m/s, "
                                 f"z_c = {z:g} m {why}")  # fmt: skip
        v_min = s * omega / (2 * _MAX_OMEGA_HALF_PERIOD)
        raise ParameterError("speed", v, f"> {v_min:.3g} m/s for S = {s:g} m, z_c = {z:g} m {why}")


def _solve_v_ss(
    ea: float,
    s: np.ndarray,
    omega: np.ndarray,
    t_ss: np.ndarray,
    t_ds: np.ndarray,
    active: np.ndarray,
) -> tuple[np.ndarray, int]:
    """Root V_ss of f(V) = eta a + (V/omega) sinh(omega h) + (T_ds/2) V cosh(omega h) - S/2.

    h = T_ss/2 - eta a / V. f grows with V; on the bracket [2 eta a / T_ss, S / T_ds]
    f(lo) = eta a T / T_ss - S/2 < 0 in the dynamic case and f(hi) >= eta a > 0 or
    S/2 (cosh - 1) >= 0. Safeguarded Newton on the logarithm of the growing part
    (see the loop): a step leaving the current bracket is replaced by bisection;
    the bracket shrinks with the sign of f.

    Args:
        ea: eta a [m].
        s, omega, t_ss, t_ds: (K, 1) arrays [m], [1/s], [s], [s].
        active: (K, 1) bool, the dynamic candidates (others are returned as NaN).

    Returns:
        (V_ss (K, 1) [m/s], iterations used).
    """
    lo = np.where(active, 2.0 * ea / t_ss, np.nan)
    hi = np.where(active, s / t_ds, np.nan)
    half_ds = 0.5 * t_ds
    half_ss = 0.5 * t_ss
    # Start from the root with h replaced by its upper bound T_ss/2 (exact for eta = 0):
    # f <= 0 there, so it lies at or below the root; keep it inside the bracket.
    w_half = omega * half_ss
    v0 = (0.5 * s - ea) / (np.sinh(w_half) / omega + half_ds * np.cosh(w_half))
    v = np.where(active, np.clip(v0, lo, hi), np.nan)
    todo = active.copy()
    n_iter = 0
    if not todo.any():
        return v, 0
    for n_iter in range(1, _MAX_ITER + 1):  # noqa: B007 (n_iter is returned)
        inv_v = 1.0 / v
        h = half_ss - ea * inv_v
        wh = omega * h
        sh, ch = np.sinh(wh), np.cosh(wh)
        g = v * sh / omega + half_ds * v * ch  # f = ea + g - S/2, g > 0
        f = ea + g - 0.5 * s
        dh = ea * inv_v * inv_v
        fp = sh / omega + v * ch * dh + half_ds * (ch + v * omega * sh * dh)
        neg = f < 0
        lo = np.where(neg, v, lo)
        hi = np.where(neg, hi, v)
        # Newton on ln g = ln(S/2 - eta a) (same root and sign): g grows about
        # exponentially with V at slow speeds, where plain Newton creeps down from
        # above by about one e-fold a step; in the logarithm it is nearly linear.
        dv = np.log(g / (0.5 * s - ea)) * g / fp
        converged = np.abs(dv) <= _RTOL * np.abs(v)
        v_new = v - dv
        outside = ~((v_new > lo) & (v_new < hi)) & ~converged
        v_new = np.where(outside, 0.5 * (lo + hi), v_new)
        v = np.where(todo, v_new, v)
        todo &= ~converged
        if not todo.any():
            break
    else:  # pragma: no cover - the bracket halves at worst, so 100 steps always suffice
        raise GaitplanError("V_ss root finder did not converge")
    return v, n_iter
