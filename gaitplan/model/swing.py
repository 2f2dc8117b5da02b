"""The swing foot of one step (docs/model.md section 4).

Sole centre of the swing (right) foot in the step's frame, the support (left) sole
centred at (0, +W/2, 0):

    SSP, |t| <= T_ss/2:  x_f = S sin(pi t / T_ss),  z_f = (C/2) (1 + cos(2 pi t / T_ss))
    first half DSP:      x_f = -S,  z_f = 0
    last half DSP:       x_f = +S,  z_f = 0
    y_f = -W/2 throughout.

Velocities x_f' = (pi S / T_ss) cos(pi t / T_ss), z_f' = -(pi C / T_ss) sin(2 pi t / T_ss)
vanish at lift-off and touch-down, so position and velocity are continuous.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitplan.model.params import GaitParams
from gaitplan.model.pattern import DSP_FIRST, DSP_LAST, SSP, GaitBatch


@dataclass(frozen=True)
class SwingFootState:
    """Swing-sole centre and its velocity in the step frame; arrays of the times' shape.

    Attributes:
        x, y, z: Position [m].
        xd, yd, zd: Velocity [m/s].
    """

    x: np.ndarray  # [m]
    y: np.ndarray  # [m]
    z: np.ndarray  # [m]
    xd: np.ndarray  # [m/s]
    yd: np.ndarray  # [m/s]
    zd: np.ndarray  # [m/s]


def swing_foot(gait: GaitParams | GaitBatch, t: np.ndarray, phase: np.ndarray) -> SwingFootState:
    """Swing foot of docs/model.md section 4 at times ``t`` [s] with phase codes ``phase``.

    Args:
        gait: One gait, or a batch of K (arrays (K, 1) broadcast against ``t``).
        t: Times [s], e.g. ``StepSamples.t`` (K, N).
        phase: DSP_FIRST, SSP or DSP_LAST for each time (same shape as ``t``), e.g.
            ``StepSamples.phase``; it decides the formula at a phase boundary (both
            give the same position and velocity there).

    Returns:
        The swing sole centre (x, y, z) and velocity in the step frame.
    """
    s, t_ss = gait.step_length, gait.t_ss
    t = np.asarray(t, dtype=float)
    phase = np.asarray(phase)
    c = gait.clearance
    first = phase == DSP_FIRST
    last = phase == DSP_LAST
    dsp = first | last
    # One output block, arithmetic in place: for a big batch, page faults on fresh arrays
    # cost more than the arithmetic (numpy backs blocks of >= 4 MB with huge pages).
    shape = np.broadcast_shapes(t.shape, np.shape(s), np.shape(t_ss))
    out = np.empty((6, *shape))
    x, y, z, xd, yd, zd = out
    np.multiply(np.pi / t_ss, t, out=xd)  # u = pi t / T_ss
    np.sin(xd, out=x)
    np.cos(xd, out=xd)
    # (C/2)(1 + cos 2u) = C cos^2 u;  d/dt = -(pi C / T_ss) sin 2u = -(2 pi C / T_ss) sin u cos u
    np.multiply(xd, xd, out=z)
    z *= c
    np.multiply(x, xd, out=zd)
    zd *= -(2.0 * np.pi * c / t_ss)
    x *= s
    xd *= np.pi * s / t_ss
    np.copyto(x, np.negative(s), where=first)
    np.copyto(x, s, where=last)
    for v in (xd, z, zd):
        np.copyto(v, 0.0, where=dsp)
    y.fill(-0.5 * gait.step_width)
    yd.fill(0.0)
    return SwingFootState(x=x, y=y, z=z, xd=xd, yd=yd, zd=zd)


def swing_foot_acceleration(
    gait: GaitParams | GaitBatch, t: np.ndarray, phase: np.ndarray
) -> np.ndarray:
    """Acceleration of the swing-sole centre [m/s^2], shape (*t.shape, 3), step frame.

    Twice the time derivative of :func:`swing_foot`: in SSP, with u = pi t / T_ss,

        x_f'' = -S (pi / T_ss)^2 sin(u),   z_f'' = -2 C (pi / T_ss)^2 cos(2 u),

    zero in DSP (the foot rests) and y_f'' = 0. It jumps at lift-off and
    touch-down, where ``phase`` picks the side.
    """
    t = np.asarray(t, dtype=float)
    dsp = np.asarray(phase) != SSP
    k = np.pi / gait.t_ss
    u = k * t
    out = np.zeros((*np.broadcast_shapes(t.shape, np.shape(k)), 3))
    out[..., 0] = -gait.step_length * k**2 * np.sin(u)
    out[..., 2] = -2.0 * gait.clearance * k**2 * np.cos(2.0 * u)
    out[dsp] = 0.0
    return out
