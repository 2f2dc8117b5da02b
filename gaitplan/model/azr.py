"""The ZMP's allowed region (AZR) and the signed distance of a ZMP from it.

docs/model.md, "The allowable ZMP region": in single support the AZR of the
support sole (the sole shrunk about its centre by eta), in double support the
convex hull of both soles' AZRs. The SC constraint and the natural-ZMP
baselines both measure ZMP excursions with :func:`zmp_distance`.
"""

from __future__ import annotations

import numpy as np

from gaitplan.model.params import FootParams
from gaitplan.model.pattern import DSP_LAST, SSP, StepPattern, StepSamples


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
