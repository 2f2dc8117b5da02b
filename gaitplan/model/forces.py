"""Leg force on the trunk and its sharing between the legs (docs/model.md section 5).

The legs hold the trunk COM at constant height z_c; the total force they exert on it is

    F = m (ddot r_com - g_vec) = m (xdd, ydd, g)            ("physical", default)
    F = m (-xdd, -ydd, g)                                     ("as_printed": the paper's
                                                               F_com = m (g - ddot r))

The support leg carries w(t) F and the other leg (1 - w(t)) F, with

    w = 1/2 ((x + S/2)/dx + 1)   first half DSP   (0.5 -> 1)
    w = 1                        SSP
    w = 1/2 ((S/2 - x)/dx + 1)   last half DSP    (1 -> 0.5)
    dx = x(T/2) - x(T_ss/2)      COM travel in half a DSP [m]
"""

from __future__ import annotations

import numpy as np

from gaitplan.exceptions import ParameterError
from gaitplan.model.pattern import DSP_FIRST, DSP_LAST, COMState, StepPattern, StepSamples

#: Accepted values of the ``force_convention`` option.
FORCE_CONVENTIONS = ("physical", "as_printed")


def half_dsp_travel(pattern: StepPattern) -> np.ndarray:
    """dx = x(T/2) - x(T_ss/2), the COM's forward travel in half a DSP [m], (K, 1)."""
    g = pattern.gait
    t = np.hstack([g.t_ss / 2, g.period / 2])
    st = pattern._evaluate(t, pattern.segment(t, side="left"))
    return st.x[:, 1:2] - st.x[:, 0:1]


def support_share(
    pattern: StepPattern, samples: StepSamples, dx: np.ndarray | None = None
) -> np.ndarray:
    """Share w(t) of the total leg force carried by the support leg, (K, N) [-].

    Args:
        pattern: The step's pattern (gives S and, unless ``dx`` is given, dx).
        samples: The sampled step (K, N).
        dx: Half-DSP COM travel (K, 1) [m]; computed from the pattern if None.

    Returns:
        w in [0.5, 1]: 0.5 -> 1 over the first half DSP, 1 in SSP, 1 -> 0.5 over the last.
        The other leg carries 1 - w.
    """
    if dx is None:
        dx = half_dsp_travel(pattern)
    half_s = 0.5 * pattern.gait.step_length
    x = samples.state.x
    inv = 0.5 / dx
    w = np.where(
        samples.phase == DSP_FIRST,
        0.5 + (x + half_s) * inv,
        np.where(samples.phase == DSP_LAST, 0.5 + (half_s - x) * inv, 1.0),
    )
    return w


def support_share_rate(
    pattern: StepPattern, samples: StepSamples, dx: np.ndarray | None = None
) -> np.ndarray:
    """dw/dt of :func:`support_share`, (K, N) [1/s]: +xd/(2 dx), 0, -xd/(2 dx) by phase."""
    if dx is None:
        dx = half_dsp_travel(pattern)
    xd = samples.state.xd
    inv = 0.5 / dx
    return np.where(
        samples.phase == DSP_FIRST,
        xd * inv,
        np.where(samples.phase == DSP_LAST, -xd * inv, 0.0),
    )


def check_convention(convention: str) -> str:
    """Return ``convention`` if it is a known ``force_convention``, else raise ParameterError."""
    if convention not in FORCE_CONVENTIONS:
        raise ParameterError("force_convention", convention, '"physical" or "as_printed"')
    return convention


def check_mass(mass: float) -> float:
    """Return ``mass`` [kg] if it is finite and > 0, else raise ParameterError naming mass."""
    if not (np.isfinite(mass) and mass > 0):
        raise ParameterError("mass", mass, "> 0 and finite")
    return mass


def com_force(
    state: COMState, mass: float, gravity: float, convention: str = "physical"
) -> np.ndarray:
    """Total leg force on the trunk COM, shape (..., 3) [N], world axes.

    Args:
        state: COM state (any shape; only xdd, ydd are used).
        mass: Total mass m lumped at the trunk COM [kg].
        gravity: g [m/s^2].
        convention: ``force_convention``: "physical" gives m (xdd, ydd, g),
            "as_printed" m (-xdd, -ydd, g) (docs/model.md section 5).

    Raises:
        ParameterError: unknown ``force_convention``, or mass / gravity not > 0.
    """
    check_convention(convention)
    check_mass(mass)
    if not (np.isfinite(gravity) and gravity > 0):
        raise ParameterError("gravity", gravity, "> 0 and finite")
    sign = mass if convention == "physical" else -mass
    xdd = np.asarray(state.xdd, dtype=float)
    ydd = np.asarray(state.ydd, dtype=float)
    out = np.empty((*xdd.shape, 3))
    out[..., 0] = sign * xdd
    out[..., 1] = sign * ydd
    out[..., 2] = mass * gravity
    return out
