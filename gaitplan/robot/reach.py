"""The geometric reach of a step: longest and shortest hip-ankle distance of each leg.

docs/model.md, "Geometric reach". For each leg the hip-ankle vector of docs/model.md
section 7 is

    d(t) = (sole(t) + ankle) - (com(t) - com_offset + hip)

with the trunk upright, the support (left) sole fixed at (0, W/2, 0) and the
swing (right) sole on the curve of section 5. The geometric constraint needs
the largest and the smallest |d| over the step. Every signal is smooth inside
a segment of the pattern (between two of its boundaries: the phase changes and
the single-support kinks), so |d| peaks only

- at a segment's ends, taken as one-sided limits (positions are continuous, so
  both limits give the same distance), or
- where f = |d|^2 is stationary inside a segment: f'/2 = d . d' = 0.

The roots of d . d' are bracketed on a coarse grid of each segment (sign
changes of d . d' between neighbouring grid points of one segment) and each
bracket is solved by safeguarded Newton with the analytic derivative
(d . d')' = d' . d' + d . d'' (COM acceleration from the pattern, swing-sole
acceleration in closed form). The grid only has to separate the roots, not
resolve the peaks: 24 intervals a step for the piecewise-hyperbolic patterns
(proposed, fixed) and 48 for the Fourier-series natural-ZMP patterns, whose
COM the LIPM low-passes (harmonic j divided by 1 + (j Omega / omega)^2).
Every grid value is a candidate too, so the result is never worse than the
grid; tests/test_reach.py checks it against dense sampling to 1e-9 m over the
search box.

Everything is vectorised over the K candidates of a batched pattern; the
Newton iterations run only on the brackets that hold a root.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gaitplan.model.pattern import SSP, StepPattern
from gaitplan.model.swing import swing_foot
from gaitplan.robot.biped import Robot

#: Uniform bracketing samples a step for piecewise-hyperbolic patterns (plus every
#: boundary as left and right limit).
BRACKET_SAMPLES = 24
#: The same for Fourier-series patterns (natural ZMP): smooth, but with more wiggles.
#: The LIPM divides harmonic j of the COM by 1 + (j Omega / omega)^2, so only the few
#: harmonics below omega move d . d' by more than round-off.
FOURIER_BRACKET_SAMPLES = 48
#: Relative tolerance of a stationary time (of the step period T).
_T_RTOL = 1e-14
_MAX_NEWTON = 60


@dataclass(frozen=True)
class LegReach:
    """Extremes of |hip - ankle| of one leg over the step; arrays (K,).

    Attributes:
        longest: max over the step of |d| [m].
        t_longest: when it is reached [s].
        shortest: min over the step of |d| [m].
        t_shortest: when it is reached [s].
    """

    longest: np.ndarray  # [m]
    t_longest: np.ndarray  # [s]
    shortest: np.ndarray  # [m]
    t_shortest: np.ndarray  # [s]


def bracket_samples(pattern: StepPattern) -> int:
    """Uniform samples a step of the bracketing grid for ``pattern`` (module docstring)."""
    if getattr(pattern, "harmonics", None) is None:
        return BRACKET_SAMPLES
    return FOURIER_BRACKET_SAMPLES


class _LegGeometry:
    """f = |d|^2, f'/2 = d . d' and f''/2 of both legs at given times and segments."""

    def __init__(self, robot: Robot, pattern: StepPattern):
        self.pattern = pattern
        self.gait = gait = pattern.gait
        half_w = 0.5 * gait.step_width
        # d = sole + c with c = ankle + com_offset - hip - com.
        self.offset = {
            name: robot.legs[name].ankle + robot.com_offset - robot.legs[name].hip
            for name in ("left", "right")
        }
        self.support_sole = np.array([0.0, half_w, 0.0])
        self.swing_y = -half_w

    def __call__(self, t: np.ndarray, seg: np.ndarray, leg: np.ndarray):
        """(f, g, g') at times ``t`` (K, N), segments ``seg``, ``leg`` (0 left, 1 right)."""
        gait, pattern = self.gait, self.pattern
        st = pattern._evaluate(t, seg)  # the formula of segment seg: one-sided at its ends
        phase = pattern.phase_of_segment(seg)
        sw = swing_foot(gait, t, phase)
        k = math.pi / gait.t_ss  # (K, 1)
        ssp = phase == SSP
        u = k * t
        xf_dd = np.where(ssp, -gait.step_length * k * k * np.sin(u), 0.0)
        zf_dd = np.where(ssp, -2.0 * gait.clearance * k * k * np.cos(2.0 * u), 0.0)
        right = leg == 1
        ol, orr = self.offset["left"], self.offset["right"]
        sl = self.support_sole
        # Components of d, d' and d'' per sample (trunk at constant height z_c).
        dx = np.where(right, sw.x + orr[0], sl[0] + ol[0]) - st.x
        dy = np.where(right, self.swing_y + orr[1], sl[1] + ol[1]) - st.y
        dz = np.where(right, sw.z + orr[2], sl[2] + ol[2]) - gait.com_height
        vx = np.where(right, sw.xd, 0.0) - st.xd
        vy = -st.yd
        vz = np.where(right, sw.zd, 0.0)
        ax = np.where(right, xf_dd, 0.0) - st.xdd
        ay = -st.ydd
        az = np.where(right, zf_dd, 0.0)
        f = dx * dx + dy * dy + dz * dz
        g = dx * vx + dy * vy + dz * vz
        gp = vx * vx + vy * vy + vz * vz + dx * ax + dy * ay + dz * az
        return f, g, gp


def leg_reach(robot: Robot, pattern: StepPattern, n_bracket: int | None = None) -> dict:
    """Longest and shortest |hip - ankle| of each leg over the step (module docstring).

    Args:
        robot: The robot (legs' hip and ankle points, trunk COM offset).
        pattern: A COM/ZMP pattern of K candidates (its gait gives W, C, T_ss).
        n_bracket: Uniform bracketing samples a step (default :func:`bracket_samples`).

    Returns:
        ``{"left": LegReach, "right": LegReach}``, arrays (K,).
    """
    n = bracket_samples(pattern) if n_bracket is None else int(n_bracket)
    t, seg = pattern.sample_times(n)  # (K, N), every boundary as left and right limit
    k_count, n_t = t.shape
    geom = _LegGeometry(robot, pattern)
    # Both legs in one evaluation: columns [0, N) left, [N, 2N) right.
    tt = np.concatenate([t, t], axis=1)
    ss = np.concatenate([seg, seg], axis=1)
    leg = np.concatenate([np.zeros_like(seg), np.ones_like(seg)], axis=1)
    f, g, gp = geom(tt, ss, leg)
    # Brackets: neighbouring grid points of one segment (a boundary's two limits are not),
    # per leg, where d . d' changes sign strictly inside. Its sign just inside each end
    # (a first-order step of 1e-6 of the bracket inwards) decides, so that a root at an
    # end (e.g. at a symmetric step's middle) does not hide another one inside.
    same = ss[:, 1:] == ss[:, :-1]
    same[:, n_t - 1] = False  # the junction between the legs' blocks
    inward = 1e-6 * (tt[:, 1:] - tt[:, :-1])
    g_lo = g[:, :-1] + gp[:, :-1] * inward
    g_hi = g[:, 1:] - gp[:, 1:] * inward
    root = same & (g_lo * g_hi < 0.0)
    t_val, f_val, leg_val = tt, f, leg
    n_root = root.sum(axis=1)
    r = int(n_root.max()) if k_count else 0
    if r:
        # Compress to (K, R) brackets, padding rows that have fewer with a copy (masked).
        order = np.argsort(~root, axis=1, kind="stable")[:, :r]
        valid = np.arange(r)[None, :] < n_root[:, None]
        step_in = _take(inward, order)
        lo, hi = _take(tt[:, :-1], order) + step_in, _take(tt[:, 1:], order) - step_in
        g_lo, g_hi = _take(g_lo, order), _take(g_hi, order)
        b_seg, b_leg = _take(ss[:, :-1], order), _take(leg[:, :-1], order)
        t_r = _solve(geom, lo, hi, g_lo, g_hi, b_seg, b_leg, valid)
        f_r, _, _ = geom(t_r, b_seg, b_leg)
        f_r = np.where(valid, f_r, np.nan)
        t_val = np.concatenate([tt, t_r], axis=1)
        f_val = np.concatenate([f, f_r], axis=1)
        leg_val = np.concatenate([leg, b_leg], axis=1)
    out = {}
    rows = np.arange(k_count)
    for name, code in (("left", 0), ("right", 1)):
        mine = leg_val == code
        hi_f = np.where(mine & ~np.isnan(f_val), f_val, -np.inf)
        lo_f = np.where(mine & ~np.isnan(f_val), f_val, np.inf)
        i_hi, i_lo = np.argmax(hi_f, axis=1), np.argmin(lo_f, axis=1)
        out[name] = LegReach(
            longest=np.sqrt(hi_f[rows, i_hi]),
            t_longest=t_val[rows, i_hi],
            shortest=np.sqrt(lo_f[rows, i_lo]),
            t_shortest=t_val[rows, i_lo],
        )
    return out


def _take(a: np.ndarray, order: np.ndarray) -> np.ndarray:
    return np.take_along_axis(a, order, axis=1)


def _solve(geom, lo, hi, g_lo, g_hi, seg, leg, valid) -> np.ndarray:
    """Roots of d . d' in the brackets (lo, hi) by Newton, bisecting where it leaves them.

    ``g_lo`` and ``g_hi`` are d . d' at the bracket's ends (of opposite signs); the
    brackets of ``valid`` False are padding and left alone.
    """
    period = geom.gait.period  # (K, 1)
    tol = _T_RTOL * period
    # Start from the secant through the bracket's ends.
    t = lo - g_lo * (hi - lo) / (g_hi - g_lo)
    t = np.where(valid & (t > lo) & (t < hi), t, 0.5 * (lo + hi))
    neg_lo = g_lo < 0.0
    todo = valid.copy()
    for _ in range(_MAX_NEWTON):
        _, g, gp = geom(t, seg, leg)
        below = (g < 0.0) == neg_lo  # same sign as at lo: the root is above t
        lo = np.where(todo & below, t, lo)
        hi = np.where(todo & ~below, t, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = g / gp
        t_new = t - step
        inside = (t_new > lo) & (t_new < hi) & np.isfinite(t_new)
        t_new = np.where(inside, t_new, 0.5 * (lo + hi))
        # Converged at t: g is zero, or Newton's step is below the tolerance (its target
        # can then fall a round-off outside the bracket, which t has just become an end of:
        # bisecting there would restart from the bracket's middle).
        converged = (g == 0.0) | (np.abs(step) <= tol)
        t_new = np.where(converged, t, t_new)
        done = converged | (np.abs(t_new - t) <= tol) | (hi - lo <= tol)
        t = np.where(todo, t_new, t)
        todo &= ~done
        if not todo.any():
            break
    return t
