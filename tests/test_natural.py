"""Natural-ZMP baselines (MODEL.md section 11): LIPM, boundary conditions, convergence."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gaitplan.exceptions import ParameterError
from gaitplan.model.azr import zmp_distance
from gaitplan.model.natural import (
    HARMONICS_MAX,
    Natural1Pattern,
    Natural2Pattern,
    NaturalZMPPattern,
    azr_excursion,
)
from gaitplan.model.params import FootParams, GaitParams
from gaitplan.model.pattern import SSP, GaitBatch

CLASSES = (Natural1Pattern, Natural2Pattern)


def grid_batch(n_v: int = 5, n_s: int = 5, n_z: int = 3) -> GaitBatch:
    """Speeds 0.1 .. 2 m/s, steps 0.05 .. 1 m, COM heights 0.3 .. 0.9 m."""
    v, s, z = np.meshgrid(
        np.linspace(0.1, 2.0, n_v),
        np.linspace(0.05, 1.0, n_s),
        np.linspace(0.3, 0.9, n_z),
        indexing="ij",
    )
    return GaitBatch(v.ravel(), s.ravel(), z.ravel())


def step_times(batch: GaitBatch, n: int = 401) -> np.ndarray:
    """Uniform times over each candidate's step [-T/2, T/2], (K, n)."""
    return np.linspace(-0.5, 0.5, n)[None, :] * batch.period


@pytest.mark.parametrize("cls", CLASSES)
def test_lipm_relation_holds_with_followed_zmp(cls):
    """p = x - xdd/omega^2 and q = y - ydd/omega^2 to 1e-9 m over a grid of (V, S, z_c)."""
    batch = grid_batch()
    pat = cls(batch)
    st = pat.state(step_times(batch))
    w2 = batch.omega**2
    assert np.abs(st.x - st.xdd / w2 - st.p).max() < 1e-9
    assert np.abs(st.y - st.ydd / w2 - st.q).max() < 1e-9


@pytest.mark.parametrize("cls", CLASSES)
def test_boundary_conditions_and_mirrored_periodicity(cls):
    """x(-+T/2) = -+S/2 and y(-+T/2) = 0 exactly (every sine term vanishes at j pi, every
    odd cosine at k pi/2: only round-off, 1e-12 m); the next step is this one shifted by
    S and mirrored in y: x(t+T) = x(t) + S, y(t+T) = -y(t), same for the ZMP and speeds."""
    batch = grid_batch()
    pat = cls(batch)
    half = batch.period / 2
    ends = pat.state(np.hstack([-half, half]))
    s = batch.step_length[:, 0]
    np.testing.assert_allclose(ends.x[:, 0], -s / 2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ends.x[:, 1], s / 2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ends.y, 0.0, rtol=0, atol=1e-12)
    t = step_times(batch, 101)
    a, b = pat.state(t), pat.state(t + batch.period)
    np.testing.assert_allclose(b.x, a.x + batch.step_length, rtol=0, atol=1e-11)
    np.testing.assert_allclose(b.p, a.p + batch.step_length, rtol=0, atol=1e-11)
    np.testing.assert_allclose(b.y, -a.y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.q, -a.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.xd, a.xd, rtol=0, atol=1e-10)
    np.testing.assert_allclose(b.yd, -a.yd, rtol=0, atol=1e-10)


@pytest.mark.parametrize("cls", CLASSES)
def test_position_velocity_continuous_by_finite_differences(cls):
    """Position and velocity are continuous and consistent over the whole step, across
    the phase boundaries and into the next step: central differences of x, y match xd,
    yd, and those of xd, yd match xdd, ydd (error O(dt^2))."""
    gait = GaitParams(0.6, 0.3, 0.5)
    pat = cls(gait)
    dt = 1e-5
    t = np.linspace(-0.6, 0.6, 241) * gait.period  # beyond both ends of the step
    st, up, dn = pat.state(t), pat.state(t + dt), pat.state(t - dt)
    for vel, acc, vel_up, vel_dn, pos_up, pos_dn in (
        (st.xd, st.xdd, up.xd, dn.xd, up.x, dn.x),
        (st.yd, st.ydd, up.yd, dn.yd, up.y, dn.y),
    ):
        assert np.abs((pos_up - pos_dn) / (2 * dt) - vel).max() < 1e-6
        assert np.abs((vel_up - vel_dn) / (2 * dt) - acc).max() < 1e-4


@pytest.mark.parametrize("cls", CLASSES)
def test_mean_forward_speed_is_v(cls):
    """The time average of xd over a step (trapezoidal rule on a fine grid) equals V."""
    batch = grid_batch()
    pat = cls(batch)
    t = step_times(batch, 4001)
    xd = pat.state(t).xd
    mean = np.trapezoid(xd, t, axis=1) / batch.period[:, 0]
    np.testing.assert_allclose(mean, batch.speed[:, 0], rtol=1e-9)


@pytest.mark.parametrize("cls", CLASSES)
def test_fourier_com_converges_doubling_harmonics(cls):
    """With the default (automatic) harmonics, doubling N changes the COM by < 1e-4 m, over
    V 0.1 .. 2 m/s, S 0.05 .. 1 m, z_c 0.3 .. 0.9 m (the range the choice is made for)."""
    batch = grid_batch(6, 6, 3)
    pat = cls(batch)
    n = pat.harmonics
    assert n.max() <= HARMONICS_MAX // 2  # the doubled N is really used, not clipped
    fine = cls(batch, harmonics=2 * n)
    t = step_times(batch, 801)
    a, b = pat.state(t), fine.state(t)
    assert np.abs(a.x - b.x).max() < 1e-4
    assert np.abs(a.y - b.y).max() < 1e-4


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize("gait", [GaitParams(0.4, 0.25, 0.55), GaitParams(1.7, 0.5, 0.4)])
def test_solve_ivp_reproduces_com(cls, gait):
    """Integrating xdd = omega^2 (x - p), ydd = omega^2 (y - q) with the followed ZMP from
    the state at -T/2 reproduces the COM over the step to 1e-6 m."""
    pat = cls(gait)
    half, w2 = gait.period / 2, gait.omega**2

    def rhs(t, z):
        s = pat.state(t)
        return [z[1], w2 * (z[0] - s.p), z[3], w2 * (z[2] - s.q)]

    s0 = pat.state(-half)
    t_eval = np.linspace(-half, half, 51)
    sol = solve_ivp(
        rhs,
        (-half, half),
        [s0.x, s0.xd, s0.y, s0.yd],
        t_eval=t_eval,
        rtol=1e-11,
        atol=1e-13,
        method="DOP853",
    )
    st = pat.state(t_eval)
    assert np.abs(sol.y[0] - st.x).max() < 1e-6
    assert np.abs(sol.y[2] - st.y).max() < 1e-6


@pytest.mark.parametrize("cls", CLASSES)
def test_batch_equals_single(cls):
    """Each candidate of a batch (with its own automatic N) equals the same gait alone."""
    batch = grid_batch(3, 3, 2)
    pat = cls(batch)
    t_b, _ = pat.sample_times(60)
    sb = pat.sample(60).state
    assert len(set(pat.harmonics.tolist())) > 1  # the batch mixes different N
    for k in range(len(batch)):
        single = cls(batch.params(k))
        assert single.harmonics == pat.harmonics[k]
        ss = single.state(t_b[k])
        for name in ("x", "y", "xd", "yd", "xdd", "ydd", "p", "q"):
            np.testing.assert_allclose(
                getattr(sb, name)[k], getattr(ss, name), rtol=1e-12, atol=1e-12
            )


@pytest.mark.parametrize("cls", CLASSES)
def test_shared_phase_fast_path_equals_general_path(cls):
    """Sampling every candidate at the same phases t/T (one basis, one matrix product) and
    at per-candidate phases (one basis per candidate) gives the same trajectories."""
    batch = grid_batch(3, 3, 2)
    pat = cls(batch)
    t = step_times(batch, 31)  # shared phases
    jitter = 1e-3 * np.arange(len(batch))[:, None] * batch.period  # distinct phases
    a = pat.state(t + jitter)
    b = np.stack([pat.state(t[k] + jitter[k]).x[k] for k in range(len(batch))])
    np.testing.assert_allclose(a.x, b, rtol=0, atol=1e-12)


@pytest.mark.parametrize("cls", CLASSES)
def test_sigma_series_converges_to_reference_away_from_kinks(cls):
    """The sigma-weighted ZMP series tends to the piecewise reference as N grows, at
    times farther than 5 % of T from the reference's kinks (+-T_ss/2): the error falls
    with every doubling of N and is below 0.1 mm at N = 256."""
    batch = grid_batch(3, 3, 2)
    t = step_times(batch, 1001)
    far = np.abs(np.abs(t) - batch.t_ss / 2) > 0.05 * batch.period
    errors = []
    for n in (16, 32, 64, 128, 256):
        pat = cls(batch, harmonics=n)
        st = pat.state(t)
        p_ref, q_ref = pat.reference_zmp(t)
        errors.append(max(np.abs(st.p - p_ref)[far].max(), np.abs(st.q - q_ref)[far].max()))
    assert all(b < a for a, b in itertools.pairwise(errors))
    assert errors[-1] < 1e-4


@pytest.mark.parametrize("method", [1, 2])
def test_closed_form_coefficients_match_quadrature(method):
    """The closed-form Fourier coefficients of r = p_ref - V t and q_ref equal their
    definitions B_j = (2/T) int r sin(2 pi j t/T), A_k = (2/T) int q_ref cos(pi k t/T)
    over one step, by Simpson quadrature of the exact reference (error < 1e-9 m)."""
    from scipy.integrate import simpson

    gait = GaitParams(0.8, 0.35, 0.5)
    pat = NaturalZMPPattern(gait, lateral_method=method, harmonics=12)
    b_cf, a_cf = pat.reference_coefficients()
    period = gait.period
    # Simpson on each smooth piece separately (the kinks are at -+T_ss/2).
    edges = [-period / 2, -gait.t_ss / 2, gait.t_ss / 2, period / 2]
    j = np.arange(1, 13)[:, None]
    k = np.arange(1, 26, 2)[:, None]
    b_num = np.zeros(12)
    a_num = np.zeros(13)
    for lo, hi in itertools.pairwise(edges):
        t = np.linspace(lo, hi, 4001)
        p_ref, q_ref = pat.reference_zmp(t)
        r = p_ref - gait.speed * t
        b_num += simpson(r * np.sin(2 * np.pi * j * t / period), x=t, axis=1) * 2 / period
        a_num += simpson(q_ref * np.cos(np.pi * k * t / period), x=t, axis=1) * 2 / period
    np.testing.assert_allclose(b_cf[0], b_num, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a_cf[0], a_num, rtol=0, atol=1e-9)


def test_references_follow_model_section_11():
    """The references pass through MODEL.md's corner values: p_ref = -S/2, -eta a, +eta a,
    +S/2 at -T/2, -T_ss/2, T_ss/2, T/2; q_ref = 0, W/2, W/2, 0 (method 1), and the arc
    (method 2) is at the centre W/2 at touch-down/lift-off and at the inner AZR edge
    W/2 - eta b at mid-stance."""
    gait, foot = GaitParams(0.5, 0.3, 0.5), FootParams()
    ea, eb, s, w = foot.azr_half_length, foot.azr_half_width, 0.3, gait.step_width
    corners = np.array([-gait.period / 2, -gait.t_ss / 2, gait.t_ss / 2, gait.period / 2])
    p1, q1 = Natural1Pattern(gait, foot).reference_zmp(corners)
    np.testing.assert_allclose(p1, [-s / 2, -ea, ea, s / 2], atol=1e-15)
    np.testing.assert_allclose(q1, [0, w / 2, w / 2, 0], atol=1e-15)
    _, q2 = Natural2Pattern(gait, foot).reference_zmp(np.append(corners, 0.0))
    np.testing.assert_allclose(q2, [0, w / 2, w / 2, 0, w / 2 - eb], atol=1e-15)


@pytest.mark.parametrize("cls", CLASSES)
def test_excursion_bounded_by_smoothing_error(cls):
    """The reference ZMP lies in the allowed region (AZR in SSP, hull in DSP), so the
    followed ZMP leaves it by at most its distance from the reference; the report's
    worst sample is a sample of the step with the ZMP the pattern gives there."""
    batch = grid_batch(3, 3, 2)
    pat = cls(batch)
    samples = pat.sample(400)
    p_ref, q_ref = pat.reference_zmp(samples.t)
    ref = dataclasses.replace(samples, state=dataclasses.replace(samples.state, p=p_ref, q=q_ref))
    assert zmp_distance(ref, pat).max() <= 1e-12
    exc = azr_excursion(pat, 400)
    smoothing = np.hypot(samples.state.p - p_ref, samples.state.q - q_ref).max(axis=1)
    assert np.all(exc.worst <= smoothing + 1e-12)
    st = pat.state(exc.time[:, None])
    np.testing.assert_allclose(st.p[:, 0], exc.p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(st.q[:, 0], exc.q, rtol=0, atol=1e-12)


def test_excursion_single_gait_reports_scalars_in_ssp_at_touch_down():
    """At the paper's defaults the smoothed sagittal ZMP cuts the concave corner of the
    reference at touch-down (-T_ss/2), so it crosses the AZR's rear edge there: worst > 0,
    in single support, p < -eta a."""
    gait, foot = GaitParams(0.4, 0.25, 0.55), FootParams()
    exc = azr_excursion(Natural1Pattern(gait, foot))
    assert isinstance(exc.worst, float)
    assert exc.worst > 0
    assert exc.phase == SSP
    assert exc.time == pytest.approx(-gait.t_ss / 2, abs=gait.period / 100)
    assert exc.p < -foot.azr_half_length


@pytest.mark.parametrize("cls", CLASSES)
def test_excursion_sign_follows_the_touch_down_corner(cls):
    """The smoothed ZMP cuts the reference's corner at touch-down: it leaves the AZR when
    the DSP transfer is faster than the SSP travel (concave corner, S > 2 eta a / (1 - d),
    d = T_ds/T) and stays inside when it is slower (convex corner)."""
    foot = FootParams()
    threshold = 2 * foot.azr_half_length / (1 - 0.2)
    above = azr_excursion(cls(GaitParams(0.4, 1.1 * threshold, 0.5), foot))
    below = azr_excursion(cls(GaitParams(0.4, 0.9 * threshold, 0.5), foot))
    assert above.worst > 0
    assert below.worst < 0


def test_names_and_no_ssp_kinks():
    """The command-line names are natural1 and natural2, and the pattern has no kink
    inside single support (boundaries: -T/2, -T_ss/2, T_ss/2, T/2 only)."""
    gait = GaitParams(0.5, 0.3, 0.5)
    assert Natural1Pattern.name == "natural1"
    assert Natural2Pattern.name == "natural2"
    assert NaturalZMPPattern(gait, lateral_method=2).name == "natural2"
    pat = Natural2Pattern(gait)
    np.testing.assert_allclose(
        pat.boundaries, [-gait.period / 2, -gait.t_ss / 2, gait.t_ss / 2, gait.period / 2]
    )


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"lateral_method": 3}, "lateral_method"),
        ({"lateral_method": True}, "lateral_method"),
        ({"harmonics": 0}, "harmonics"),
        ({"harmonics": 2.5}, "harmonics"),
        ({"harmonics": True}, "harmonics"),
        ({"harmonics": [8, 8]}, "harmonics"),
    ],
)
def test_bad_options_raise_parameter_error_naming_field(kwargs, field):
    """A bad option raises ParameterError naming the option."""
    with pytest.raises(ParameterError) as err:
        NaturalZMPPattern(GaitParams(0.5, 0.3, 0.5), **kwargs)
    assert err.value.field == field
    assert field in str(err.value)
