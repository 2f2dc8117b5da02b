"""Whole walks of N mirrored, shifted steps (MODEL.md section 1)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitplan.exceptions import ParameterError
from gaitplan.model.params import FootParams, GaitParams
from gaitplan.model.pattern import SSP, GaitBatch
from gaitplan.model.proposed import FixedZMPPattern, ProposedPattern
from gaitplan.model.walk import LEFT, RIGHT, walk

GAIT = GaitParams(0.4, 0.3, 0.5)


@pytest.fixture(params=[ProposedPattern, FixedZMPPattern], ids=["proposed", "fixed"])
def wk(request):
    return walk(request.param(GAIT, FootParams()), n_steps=5, n_samples=120)


def _joins(w):
    """Indices i where sample i ends a step and i + 1 starts the next."""
    return np.flatnonzero(np.diff(w.step) == 1)


def test_walk_is_continuous_across_steps(wk):
    """At each join of two steps (same global time) the COM position and velocity, the ZMP and
    both soles' positions and velocities agree."""
    joins = _joins(wk)
    assert len(joins) == 4
    assert np.array_equal(wk.t[joins], wk.t[joins + 1])
    for name in (
        "com",
        "com_vel",
        "zmp",
        "left_foot",
        "right_foot",
        "left_foot_vel",
        "right_foot_vel",
    ):
        a = getattr(wk, name)
        assert np.allclose(a[joins], a[joins + 1], rtol=0, atol=1e-12), name


def test_walk_signals_have_no_jumps(wk):
    """Along the whole sample grid, every position moves between samples no more than its
    sampled peak speed (+1 %, the peak may fall between samples) allows: nothing jumps, inside
    steps or across them."""
    dt = np.diff(wk.t)
    assert np.all(dt >= 0)
    for pos, vel in (
        ("com", "com_vel"),
        ("left_foot", "left_foot_vel"),
        ("right_foot", "right_foot_vel"),
    ):
        p, v = getattr(wk, pos), getattr(wk, vel)
        vmax = np.abs(v).max(axis=0)
        assert np.all(np.abs(np.diff(p, axis=0)) <= vmax * dt[:, None] * 1.01 + 1e-12), pos


def test_walk_advances_s_per_step_at_mean_speed_v(wk):
    """Global time runs from -T/2 to (N - 1/2) T; the COM goes from -S/2 to (N - 1/2) S at the
    constant height z_c, so its mean forward speed is V; laterally it ends at y = 0."""
    n, s, period = 5, GAIT.step_length, GAIT.period
    assert wk.t[0] == pytest.approx(-period / 2) and wk.t[-1] == pytest.approx((n - 0.5) * period)
    assert wk.com[0, 0] == pytest.approx(-s / 2) and wk.com[-1, 0] == pytest.approx((n - 0.5) * s)
    assert abs(wk.com[0, 1]) < 1e-12 and abs(wk.com[-1, 1]) < 1e-12
    assert np.all(wk.com[:, 2] == GAIT.com_height)
    travel = np.trapezoid(wk.com_vel[:, 0], wk.t)
    assert travel / (wk.t[-1] - wk.t[0]) == pytest.approx(GAIT.speed, rel=1e-4)


def test_steps_alternate_mirrored(wk):
    """Odd steps are the even ones mirrored (y -> -y) and shifted by S, T: the COM sways towards
    the supporting foot's side, which alternates left (even steps) and right (odd steps)."""
    s, period = GAIT.step_length, GAIT.period
    for k in range(5):
        sel = wk.step == k
        assert np.all(wk.support[sel] == (LEFT if k % 2 == 0 else RIGHT))
        side = 1.0 if k % 2 == 0 else -1.0
        assert np.all(side * wk.com[sel, 1] >= -1e-12)
    e0, e1 = wk.step == 0, wk.step == 1
    assert np.allclose(wk.t[e1], wk.t[e0] + period)
    assert np.allclose(wk.com[e1, 0], wk.com[e0, 0] + s)
    assert np.allclose(wk.com[e1, 1], -wk.com[e0, 1])
    assert np.allclose(wk.left_foot[e1] - [s, 0, 0], wk.right_foot[e0] * [1, -1, 1])


def test_feet_stay_on_their_footprints(wk):
    """The support sole rests on its footprint; the swing sole lifts from one footprint and lands
    on the next one of its side; footprints alternate sides, S apart, at y = +-W/2, N + 2 of them,
    with the sole and AZR half sizes."""
    fp = wk.footprints
    s, w = GAIT.step_length, GAIT.step_width
    assert len(fp) == 7
    assert [f.side for f in fp] == ["right", "left"] * 3 + ["right"]
    assert np.allclose([f.x for f in fp], np.arange(-1, 6) * s)
    assert np.allclose([f.y for f in fp], [(w / 2 if f.side == "left" else -w / 2) for f in fp])
    foot = FootParams()
    assert all(
        f.half_length == foot.half_length and f.azr_half_width == foot.azr_half_width for f in fp
    )
    for k in range(5):
        sel = np.flatnonzero(wk.step == k)
        sup = wk.left_foot if k % 2 == 0 else wk.right_foot
        swg = wk.right_foot if k % 2 == 0 else wk.left_foot
        here, before, after = fp[k + 1], fp[k], fp[k + 2]
        assert np.allclose(sup[sel], [here.x, here.y, 0.0], atol=1e-15)
        assert np.allclose(swg[sel[0]], [before.x, before.y, 0.0], atol=1e-12)
        assert np.allclose(swg[sel[-1]], [after.x, after.y, 0.0], atol=1e-12)
        assert swg[sel, 2].max() == pytest.approx(GAIT.clearance, rel=1e-3)


def test_both_feet_on_the_ground_outside_single_support(wk):
    """In DSP both soles are on the ground and still; in SSP exactly one sole is in the air."""
    dsp = wk.phase != SSP
    for foot, vel in ((wk.left_foot, wk.left_foot_vel), (wk.right_foot, wk.right_foot_vel)):
        assert np.all(foot[dsp, 2] == 0) and np.all(vel[dsp] == 0)
    inner = (wk.phase == SSP) & (np.abs(wk.left_foot[:, 2] - wk.right_foot[:, 2]) > 0)
    assert inner.sum() > 0.5 * (wk.phase == SSP).sum()
    assert np.all(np.minimum(wk.left_foot[:, 2], wk.right_foot[:, 2]) == 0)


def test_walk_rejects_a_batch_and_bad_step_counts():
    """A batch pattern or n_steps < 1 (or not an integer) raises ParameterError naming it."""
    batch = GaitBatch(np.array([0.4, 0.5]), np.array([0.3, 0.3]), np.array([0.5, 0.5]))
    with pytest.raises(ParameterError) as exc:
        walk(ProposedPattern(batch))
    assert exc.value.field == "pattern"
    for n in (0, -2, 1.5):
        with pytest.raises(ParameterError) as exc:
            walk(ProposedPattern(GAIT), n_steps=n)
        assert exc.value.field == "n_steps"


def test_default_walk_has_six_steps():
    """The default walk is 6 steps long, ending at (6 - 1/2) S."""
    w = walk(ProposedPattern(GAIT))
    assert set(w.step.tolist()) == set(range(6))
    assert w.com[-1, 0] == pytest.approx(5.5 * GAIT.step_length)
