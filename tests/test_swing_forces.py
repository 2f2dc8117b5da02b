"""Swing foot (MODEL.md section 5), load sharing and the leg force (section 6)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitplan.exceptions import ParameterError
from gaitplan.model.forces import (
    com_force,
    half_dsp_travel,
    support_share,
    support_share_rate,
)
from gaitplan.model.params import FootParams, GaitParams
from gaitplan.model.pattern import DSP_FIRST, DSP_LAST, SSP, GaitBatch
from gaitplan.model.proposed import FixedZMPPattern, ProposedPattern
from gaitplan.model.swing import swing_foot

G = 9.81
GAIT = GaitParams(0.4, 0.3, 0.5)


def _phase_at(g, t):
    return np.where(t < -g.t_ss / 2, DSP_FIRST, np.where(t > g.t_ss / 2, DSP_LAST, SSP))


@pytest.mark.parametrize(
    "g", [GAIT, GaitParams(1.7, 0.6, 0.4, clearance=0.05, step_width=0.2, dsp_ratio=0.4)]
)
def test_swing_foot_lifts_off_at_minus_s_and_lands_at_plus_s(g):
    """The swing sole starts at x = -S and lands at +S with zero velocity at both ends (both
    phase-side limits), its height peaks at C at t = 0, z >= 0, y = -W/2 throughout, and it rests
    on the ground in DSP."""
    s, c = g.step_length, g.clearance
    ends = np.array([-g.t_ss / 2, -g.t_ss / 2, g.t_ss / 2, g.t_ss / 2])
    sw = swing_foot(g, ends, np.array([DSP_FIRST, SSP, SSP, DSP_LAST]))
    assert np.allclose(sw.x, [-s, -s, s, s], rtol=0, atol=1e-15)
    assert np.allclose(sw.z, 0.0, atol=1e-15)
    for v in (sw.xd, sw.yd, sw.zd):
        assert np.allclose(v, 0.0, atol=1e-14)
    t = np.linspace(-g.period / 2, g.period / 2, 2001)
    sw = swing_foot(g, t, _phase_at(g, t))
    k = np.argmax(sw.z)
    assert t[k] == pytest.approx(0.0, abs=1e-12)
    assert sw.z[k] == pytest.approx(c, rel=1e-14)
    assert np.all(sw.z >= 0) and np.all(sw.z <= c * (1 + 1e-15))
    assert np.all(sw.y == -g.step_width / 2)
    dsp = _phase_at(g, t) != SSP
    assert np.all(sw.z[dsp] == 0) and np.all(np.abs(sw.x[dsp]) == s)
    assert np.all(np.diff(sw.x) >= 0)  # moves forward only


def test_swing_foot_velocity_is_the_derivative_of_position():
    """xd, zd equal central differences of x, z inside SSP (1e-7)."""
    g = GAIT
    t = np.linspace(-g.t_ss / 2, g.t_ss / 2, 101)[1:-1]
    ph = np.full(t.shape, SSP)
    h = 1e-6
    a, p, m = swing_foot(g, t, ph), swing_foot(g, t + h, ph), swing_foot(g, t - h, ph)
    assert np.allclose(a.xd, (p.x - m.x) / (2 * h), rtol=0, atol=1e-7)
    assert np.allclose(a.zd, (p.z - m.z) / (2 * h), rtol=0, atol=1e-7)


def test_swing_foot_broadcasts_over_a_batch():
    """For a batch (K, 1) and samples (K, N) the swing foot equals the per-candidate result."""
    batch = GaitBatch(np.array([0.4, 1.0]), np.array([0.3, 0.5]), np.array([0.5, 0.6]))
    pat = ProposedPattern(batch)
    smp = pat.sample(50)
    sw = swing_foot(batch, smp.t, smp.phase)
    assert sw.x.shape == smp.t.shape
    for k in range(2):
        one = swing_foot(batch.params(k), smp.t[k], smp.phase[k])
        assert np.array_equal(sw.x[k], one.x) and np.array_equal(sw.zd[k], one.zd)


@pytest.mark.parametrize("cls", [ProposedPattern, FixedZMPPattern])
def test_support_share_runs_half_one_one_half_continuously(cls):
    """w(t) = 0.5 at t = -T/2, rises monotonically to 1 at -T_ss/2, stays 1 in SSP, falls back to
    0.5 at T/2; it is continuous at each phase boundary (left and right limits agree)."""
    pat = cls(GAIT, FootParams())
    smp = pat.sample(400)
    w, t, ph = support_share(pat, smp)[0], smp.t[0], smp.phase[0]
    assert w[0] == pytest.approx(0.5, abs=1e-12) and w[-1] == pytest.approx(0.5, abs=1e-12)
    assert np.all(w[ph == SSP] == 1.0)
    for bd in (-GAIT.t_ss / 2, GAIT.t_ss / 2):
        assert np.allclose(w[t == bd], 1.0, atol=1e-12)
    first, last = ph == DSP_FIRST, ph == DSP_LAST
    assert np.all(np.diff(w[first]) >= 0) and np.all(np.diff(w[last]) <= 0)
    assert np.all((w >= 0.5 - 1e-12) & (w <= 1 + 1e-12))
    # continuity on the grid: no jumps bigger than the slope allows
    dw = np.abs(np.diff(w))
    rate = np.abs(support_share_rate(pat, smp)[0])
    assert np.all(dw <= np.maximum(rate[:-1], rate[1:]) * np.diff(t) + 1e-12)


def test_share_rate_and_half_dsp_travel():
    """dx = x(T/2) - x(T_ss/2) equals V_ds T_ds/2 for the proposed pattern (constant DSP speed),
    and dw/dt equals the finite difference of w in DSP."""
    pat = ProposedPattern(GAIT)
    dx = half_dsp_travel(pat)
    assert dx[0, 0] == pytest.approx(pat.v_ds[0, 0] * GAIT.t_ds / 2, rel=1e-13)
    smp = pat.sample(2000)
    w, wd, t = support_share(pat, smp)[0], support_share_rate(pat, smp)[0], smp.t[0]
    sel = (smp.phase[0] == DSP_FIRST)[1:-1] & (np.diff(t)[1:] > 0) & (np.diff(t)[:-1] > 0)
    fd = (w[2:] - w[:-2]) / (t[2:] - t[:-2])
    assert np.allclose(wd[1:-1][sel], fd[sel], rtol=1e-9)


def test_physical_force_points_from_zmp_to_com():
    """For the LIPM, F = m (xdd, ydd, g) is parallel to (x - p, y - q, z_c): the force on the
    trunk points from the ZMP to the COM; its vertical part is m g."""
    pat = ProposedPattern(GAIT)
    smp = pat.sample(200)
    s0 = smp.state
    f = com_force(s0, 60.0, G)
    r = np.stack([s0.x - s0.p, s0.y - s0.q, np.full_like(s0.x, GAIT.com_height)], axis=-1)
    assert f.shape == (*s0.x.shape, 3)
    assert np.allclose(np.cross(f, r), 0.0, atol=1e-9)
    assert np.all(np.einsum("...i,...i", f, r) > 0)
    assert np.allclose(f[..., 2], 60.0 * G)


def test_as_printed_force_reverses_the_horizontal_inertial_term():
    """The "as_printed" force m (-xdd, -ydd, g) is "physical" with horizontal parts negated."""
    smp = ProposedPattern(GAIT).sample(100)
    phys, printed = com_force(smp.state, 60.0, G), com_force(smp.state, 60.0, G, "as_printed")
    assert np.array_equal(printed[..., :2], -phys[..., :2])
    assert np.array_equal(printed[..., 2], phys[..., 2])
    assert np.abs(phys[..., 0]).max() > 1.0  # there is a horizontal force to reverse


@settings(max_examples=20, deadline=None)
@given(st.text(min_size=0, max_size=12).filter(lambda s: s not in ("physical", "as_printed")))
def test_unknown_force_convention_is_rejected(name):
    """Any convention other than "physical" / "as_printed" raises ParameterError naming
    force_convention."""
    smp = ProposedPattern(GAIT).sample(10)
    with pytest.raises(ParameterError) as exc:
        com_force(smp.state, 60.0, G, name)
    assert exc.value.field == "force_convention"


@pytest.mark.parametrize("mass", [0.0, -1.0, float("nan")])
def test_bad_mass_is_rejected(mass):
    """A non-positive or non-finite mass raises ParameterError naming mass."""
    smp = ProposedPattern(GAIT).sample(10)
    with pytest.raises(ParameterError) as exc:
        com_force(smp.state, mass, G)
    assert exc.value.field == "mass"
