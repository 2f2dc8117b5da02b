"""A whole walk: N steps built from one step by mirroring and shifting (docs/model.md section 1).

Step k (k = 0 .. N-1) is step 0 mirrored (y -> -y, left and right swapped) when k is
odd, shifted by k S in x and by k T in time:

    t_world = k T + t,   x_world = k S + x,   y_world = (-1)^k y.

In step k the supporting sole is the left one when k is even, centred at (k S, +W/2),
and the right one when k is odd, at (k S, -W/2); the other sole swings from
((k-1) S, -+W/2) to ((k+1) S, -+W/2) (docs/model.md section 4). Because one step ends in the
middle of a DSP with the COM at x = S/2, y = 0 and the next starts there, and the
lateral velocity is mirrored, position and velocity are continuous across steps.

The sample grid of each step is :meth:`~gaitplan.model.pattern.StepPattern.sample_times`:
every phase boundary appears twice (left and right limits), and so does each join
between two steps (the end of one, the start of the next).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitplan.exceptions import ParameterError
from gaitplan.model.pattern import StepPattern
from gaitplan.model.swing import swing_foot

#: Codes of :attr:`Walk.support`.
LEFT, RIGHT = 0, 1


@dataclass(frozen=True)
class Footprint:
    """One placement of a sole on the ground (world frame).

    Attributes:
        x, y: Sole centre [m].
        side: "left" or "right".
        half_length, half_width: Sole half sizes a, b [m].
        azr_half_length, azr_half_width: AZR half sizes eta a, eta b [m].
    """

    x: float  # [m]
    y: float  # [m]
    side: str
    half_length: float  # a [m]
    half_width: float  # b [m]
    azr_half_length: float  # eta a [m]
    azr_half_width: float  # eta b [m]


@dataclass(frozen=True)
class Walk:
    """A walk of N steps sampled on M times (world frame: x forward, y left, z up).

    Attributes:
        t: Global time, non-decreasing, (M,) [s]; the walk starts at -T/2.
        step: Step index of each sample, (M,).
        phase: DSP_FIRST, SSP or DSP_LAST within its step, (M,).
        support: Leg supporting the step, LEFT (0) or RIGHT (1), (M,); in DSP both
            soles are on the ground and this is the leg of the step's single support.
        com: Trunk COM (x, y, z_c), (M, 3) [m].
        com_vel: COM velocity, (M, 3) [m/s].
        zmp: ZMP (p, q, 0), (M, 3) [m].
        left_foot, right_foot: Sole centres, (M, 3) [m].
        left_foot_vel, right_foot_vel: Sole velocities, (M, 3) [m/s].
        footprints: Every placement of a sole, in order (the right foot's start, then
            each step's support, then the last landing), N + 2 of them.
        step_length, period: S [m] and T [s] of the steps.
        leg_q: {"left": (M, 6), "right": (M, 6)} joint angles of each leg at each
            sample (chain order) when known, e.g. from a saved result [rad];
            None: the viewer solves the IK.
    """

    t: np.ndarray
    step: np.ndarray
    phase: np.ndarray
    support: np.ndarray
    com: np.ndarray
    com_vel: np.ndarray
    zmp: np.ndarray
    left_foot: np.ndarray
    right_foot: np.ndarray
    left_foot_vel: np.ndarray
    right_foot_vel: np.ndarray
    footprints: tuple[Footprint, ...]
    step_length: float
    period: float
    leg_q: dict[str, np.ndarray] | None = None


def walk(pattern: StepPattern, n_steps: int = 6, n_samples: int = 200) -> Walk:
    """The walk of ``n_steps`` steps of ``pattern`` (a single gait), sampled per step.

    Args:
        pattern: A pattern built from one :class:`~gaitplan.model.params.GaitParams`.
        n_steps: Number of steps N >= 1.
        n_samples: Uniform samples per step (plus the phase boundaries), >= 2.

    Raises:
        ParameterError: ``pattern`` is a batch, or ``n_steps`` < 1, or ``n_samples`` < 2.
    """
    if not pattern.single:
        raise ParameterError("pattern", f"batch of {len(pattern.gait)}", "a single gait")
    if isinstance(n_steps, bool) or int(n_steps) != n_steps or n_steps < 1:
        raise ParameterError("n_steps", n_steps, "an integer >= 1")
    n_steps = int(n_steps)
    g = pattern.gait.params(0)
    s, period, w = g.step_length, g.period, g.step_width
    smp = pattern.sample(n_samples)
    t0, phase0 = smp.t[0], smp.phase[0]
    st = smp.state
    sw = swing_foot(g, smp.t, smp.phase)
    n = t0.shape[0]

    k = np.arange(n_steps)
    sign = np.where(k % 2 == 0, 1.0, -1.0)[:, None]  # (N, 1) mirror factor
    shift = (k * s)[:, None]

    def tile(a: np.ndarray) -> np.ndarray:
        return np.broadcast_to(a[0], (n_steps, n))

    t = (k * period)[:, None] + t0[None, :]
    t[:-1, -1] = t[1:, 0]  # each step ends exactly when the next starts (no rounding gap)
    cx, cy = shift + tile(st.x), sign * tile(st.y)
    vx, vy = tile(st.xd), sign * tile(st.yd)
    zp, zq = shift + tile(st.p), sign * tile(st.q)
    zeros = np.zeros((n_steps, n))
    # Support sole (fixed) and swing sole of every step.
    sup = np.stack([shift + zeros, sign * (0.5 * w) + zeros, zeros], axis=-1)
    swg = np.stack([shift + tile(sw.x), sign * tile(sw.y), tile(sw.z)], axis=-1)
    sup_v = np.zeros_like(sup)
    swg_v = np.stack([tile(sw.xd), sign * tile(sw.yd), tile(sw.zd)], axis=-1)
    even = (k % 2 == 0)[:, None, None]
    left, right = np.where(even, sup, swg), np.where(even, swg, sup)
    left_v, right_v = np.where(even, sup_v, swg_v), np.where(even, swg_v, sup_v)

    def flat(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a).reshape(n_steps * n, *a.shape[2:])

    foot = pattern.foot
    prints = tuple(
        Footprint(
            x=j * s,
            y=0.5 * w if j % 2 == 0 else -0.5 * w,
            side="left" if j % 2 == 0 else "right",
            half_length=foot.half_length,
            half_width=foot.half_width,
            azr_half_length=foot.azr_half_length,
            azr_half_width=foot.azr_half_width,
        )
        for j in range(-1, n_steps + 1)
    )
    return Walk(
        t=flat(t),
        step=np.repeat(k, n),
        phase=np.tile(phase0, n_steps),
        support=np.repeat(np.where(k % 2 == 0, LEFT, RIGHT), n),
        com=flat(np.stack([cx, cy, np.full_like(cx, g.com_height)], axis=-1)),
        com_vel=flat(np.stack([vx, vy, zeros], axis=-1)),
        zmp=flat(np.stack([zp, zq, zeros], axis=-1)),
        left_foot=flat(left),
        right_foot=flat(right),
        left_foot_vel=flat(left_v),
        right_foot_vel=flat(right_v),
        footprints=prints,
        step_length=s,
        period=period,
    )
