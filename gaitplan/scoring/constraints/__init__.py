"""Constraints on a sampled step (MODEL.md sections 7 and 9), batched over candidates.

Each function returns a :class:`ConstraintResult`: whether the constraint holds at
every sample, the worst value over the step, the time at which it occurs, and the
limit it is compared with (``ok = worst <= limit``).

- SC (stability), :func:`zmp_stability`: the signed distance of the ZMP outside the
  allowed region, the AZR of the support sole in SSP and the convex hull of both
  soles' AZRs in DSP [m]; negative inside (a margin); limit 0.
- FFL (friction), :func:`friction`: sqrt(xdd^2 + ydd^2) / g; limit mu.
- YML (yaw), :func:`yaw_moment`: |M_z|, M_z = ((r_zmp - c) x F) . z [N m], c the centre
  of the sole of the support leg (in DSP: of the leg with the larger share); limit Y_max.
- GC (geometry), :func:`geometry_result`: max |hip - ankle| [m] given by the
  kinematics layer; limit (1 - leg_margin) (l_thigh + l_shank).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitplan.model.forces import check_convention, check_mass, support_share
from gaitplan.model.params import FootParams, Limits
from gaitplan.model.pattern import DSP_FIRST, DSP_LAST, SSP, StepPattern, StepSamples


@dataclass(frozen=True)
class ConstraintResult:
    """Outcome of one constraint over a step.

    For a batch, ``ok``, ``worst`` and ``time`` are (K,) arrays; for a single
    candidate a bool and floats.

    Attributes:
        name: "SC", "FFL", "YML" or "GC".
        ok: worst <= limit.
        worst: The worst value over the step (unit of the constraint).
        time: Time of the worst sample in the step [s].
        limit: The limit compared with.
    """

    name: str
    ok: np.ndarray | bool
    worst: np.ndarray | float
    time: np.ndarray | float
    limit: float


#: Absolute tolerance of every verdict (in the constraint's unit: m, -, N m).
_TOL = 1e-9


def _result(
    name: str, value: np.ndarray, t: np.ndarray, limit: float, single: bool
) -> ConstraintResult:
    """Worst (max) of ``value`` (K, N) per row, with its time and the verdict."""
    value = np.asarray(value, dtype=float)
    t = np.broadcast_to(np.asarray(t, dtype=float), value.shape)
    idx = np.argmax(value, axis=-1)
    worst = np.take_along_axis(value, idx[..., None], axis=-1)[..., 0]
    time = np.take_along_axis(t, idx[..., None], axis=-1)[..., 0]
    ok = worst <= limit + _TOL  # round-off of a pattern that sits exactly on a limit
    if single:
        return ConstraintResult(
            name,
            bool(ok.reshape(-1)[0]),
            float(worst.reshape(-1)[0]),
            float(time.reshape(-1)[0]),
            float(limit),
        )
    return ConstraintResult(name, ok, worst, time, float(limit))


def geometry_result(extension: np.ndarray, t: np.ndarray, limit: float) -> ConstraintResult:
    """GC in the common result shape: worst = max |hip - ankle| over the step [m].

    Args:
        extension: |hip - ankle| per sample, (K, N) for a batch or (N,) for one gait [m]
            (the larger of the two legs, or stack both legs along the last axis).
        t: Sample times, same shape (or broadcastable) [s].
        limit: (1 - leg_margin) (l_thigh + l_shank) [m].
    """
    extension = np.asarray(extension, dtype=float)
    single = extension.ndim == 1
    ext2 = extension.reshape(1, -1) if single else extension
    t2 = np.asarray(t, dtype=float)
    t2 = t2.reshape(1, -1) if t2.ndim == 1 else t2
    return _result("GC", ext2, t2, limit, single)


def _box_sdf(px: np.ndarray, py: np.ndarray, hx: float, hy: float) -> np.ndarray:
    """Signed distance of (px, py) from the box |x| <= hx, |y| <= hy [m]."""
    dx = np.abs(px)
    dx -= hx
    dy = np.abs(py)
    dy -= hy
    inside = np.maximum(dx, dy)
    np.minimum(inside, 0.0, out=inside)
    np.maximum(dx, 0.0, out=dx)
    np.maximum(dy, 0.0, out=dy)
    dx *= dx
    dy *= dy
    dx += dy
    np.sqrt(dx, out=dx)
    dx += inside
    return dx


def _hull_sdf(
    px: np.ndarray, py: np.ndarray, s: np.ndarray, w: float, hx: float, hy: float
) -> np.ndarray:
    """Signed distance from the hull of two AZRs centred at (-S, -W/2) and (0, W/2) [m].

    The hull is the box |x| <= hx, |y| <= hy swept along the segment between the
    centres: a hexagon, counter-clockwise (D = (S, W) with S > 0, W >= 0)
    A+(hx,-hy), B+(hx,-hy), B+(hx,hy), B+(-hx,hy), A+(-hx,hy), A+(-hx,-hy).
    Its signed distance is -+ the distance to the nearest edge, negative when the
    point is on the inner side of every edge. Degenerate edges (eta = 0) are points.
    """
    ax, ay = -s, -0.5 * w
    bx, by = np.zeros_like(s), 0.5 * w
    vx = [ax + hx, bx + hx, bx + hx, bx - hx, ax - hx, ax - hx]
    vy = [ay - hy, by - hy, by + hy, by + hy, ay + hy, ay - hy]
    dist = None
    inside = None
    for i in range(6):
        x0, y0 = vx[i], vy[i]
        x1, y1 = vx[(i + 1) % 6], vy[(i + 1) % 6]
        ex, ey = x1 - x0, y1 - y0
        rx, ry = px - x0, py - y0
        len2 = ex * ex + ey * ey
        safe = np.where(len2 > 0, len2, 1.0)
        u = np.clip((rx * ex + ry * ey) / safe, 0.0, 1.0)
        fx, fy = rx - u * ex, ry - u * ey
        d = np.sqrt(fx * fx + fy * fy)
        cross = ex * ry - ey * rx  # >= 0 on the inner (left) side of a CCW edge
        dist = d if dist is None else np.minimum(dist, d)
        inner = cross >= 0.0
        inside = inner if inside is None else inside & inner
    return np.where(inside, -dist, dist)


def zmp_distance(
    samples: StepSamples, pattern: StepPattern, foot: FootParams | None = None
) -> np.ndarray:
    """Signed distance of the ZMP outside its allowed region at every sample, (K, N) [m].

    SSP: the AZR of the support (left) sole, centred at (0, W/2), half sizes
    (eta a, eta b). DSP: the convex hull of the AZRs of both soles, the other foot
    at (-S, -W/2) in the first half DSP and (+S, -W/2) in the last (mapped onto the
    first by x -> -x).

    Args:
        samples: The sampled step.
        pattern: Its pattern (gives S, W).
        foot: The sole and AZR to check against; default ``pattern.foot`` (the
            robot's AZR, also for the fixed-ZMP baseline).
    """
    foot = pattern.foot if foot is None else foot
    hx, hy = foot.azr_half_length, foot.azr_half_width
    w = pattern.gait.step_width
    st = samples.state
    p, q = st.p, st.q
    out = _box_sdf(p, q - 0.5 * w, hx, hy)
    # The hull only where it is needed (about T_ds / T of the samples).
    dsp = np.flatnonzero(samples.phase != SSP)
    flat = out.reshape(-1)
    pd = p.reshape(-1).take(dsp)
    last = samples.phase.reshape(-1).take(dsp) == DSP_LAST
    np.negative(pd, out=pd, where=last)
    s = np.asarray(pattern.gait.step_length).reshape(-1).take(dsp // p.shape[-1])
    flat[dsp] = _hull_sdf(pd, q.reshape(-1).take(dsp), s, w, hx, hy)
    return out


def zmp_stability(
    samples: StepSamples, pattern: StepPattern, foot: FootParams | None = None
) -> ConstraintResult:
    """SC: the ZMP in the AZR in SSP and in the hull of both AZRs in DSP.

    worst = the largest signed distance of the ZMP outside its allowed region over
    the step [m] (negative: the smallest margin inside); limit 0. See
    :func:`zmp_distance`.
    """
    d = zmp_distance(samples, pattern, foot)
    return _result("SC", d, samples.t, 0.0, pattern.single)


def friction(
    samples: StepSamples, pattern: StepPattern, limits: Limits | None = None
) -> ConstraintResult:
    """FFL: worst = max sqrt(xdd^2 + ydd^2) / g over the step [-]; limit mu.

    The horizontal over vertical leg force ratio, |F_h| / F_z, for F = m (xdd, ydd, g).
    """
    limits = Limits() if limits is None else limits
    st = samples.state
    ratio = st.xdd * st.xdd
    tmp = st.ydd * st.ydd
    ratio += tmp
    np.sqrt(ratio, out=ratio)
    ratio /= pattern.gait.gravity
    return _result("FFL", ratio, samples.t, limits.mu, pattern.single)


def yaw_moment_values(
    samples: StepSamples,
    pattern: StepPattern,
    mass: float,
    convention: str = "physical",
    share: np.ndarray | None = None,
) -> np.ndarray:
    """M_z = ((r_zmp - c) x F) . z = (p - c_x) F_y - (q - c_y) F_x at every sample [N m].

    c is the support sole's centre (0, W/2) in SSP; in DSP it is the centre of the
    sole of the leg with the larger share (the support leg when w >= 1/2, otherwise
    the other foot at (-+S, -W/2)). F is :func:`~gaitplan.model.forces.com_force` with
    ``convention`` (the two conventions give M_z of opposite signs, equal |M_z|).
    """
    g = pattern.gait
    st = samples.state
    check_convention(convention)
    check_mass(mass)
    # F_x, F_y = sign (xdd, ydd): com_force without building the (K, N, 3) array.
    sign = mass if convention == "physical" else -mass
    if share is None:
        share = support_share(pattern, samples)
    other = (samples.phase != SSP) & (share < 0.5)
    half_w = 0.5 * g.step_width
    if not other.any():  # c = (0, W/2) at every sample (always so when w >= 1/2)
        mz = st.p * st.ydd
        lever_y = st.q - half_w
        lever_y *= st.xdd
        mz -= lever_y
        mz *= sign
        return mz
    s = g.step_length
    cx = np.where(other, np.where(samples.phase == DSP_FIRST, -s, s), 0.0)
    cy = np.where(other, -half_w, half_w)
    return sign * ((st.p - cx) * st.ydd - (st.q - cy) * st.xdd)


def yaw_moment(
    samples: StepSamples,
    pattern: StepPattern,
    mass: float,
    limits: Limits | None = None,
    convention: str = "physical",
    share: np.ndarray | None = None,
) -> ConstraintResult:
    """YML (MODEL.md section 9): worst = max |M_z| over the step [N m]; limit Y_max.

    Args:
        samples: The sampled step.
        pattern: Its pattern.
        mass: Total mass m [kg].
        limits: Y_max (default :class:`~gaitplan.model.params.Limits`).
        convention: ``force_convention`` of the leg force ("physical" or "as_printed").
        share: The support share w (K, N) if already computed.
    """
    limits = Limits() if limits is None else limits
    mz = yaw_moment_values(samples, pattern, mass, convention, share)
    return _result("YML", np.abs(mz), samples.t, limits.yaw_max, pattern.single)
