"""The proposed variable-ZMP pattern and the fixed-ZMP baseline (MODEL.md sections 3-4)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, solve_ivp
from scipy.spatial import ConvexHull

from gaitplan.exceptions import ParameterError
from gaitplan.model.params import FootParams, GaitParams
from gaitplan.model.pattern import DSP_FIRST, DSP_LAST, SSP, GaitBatch
from gaitplan.model.proposed import FixedZMPPattern, ProposedPattern

G = 9.81
FOOT = FootParams()  # a = 0.1, b = 0.05, eta = 0.6

# (V, S, z_c, eta): ordinary dynamic gaits, the static case (V T_ss <= 2 eta a), eta = 0.
GRID = [
    (0.4, 0.3, 0.5, 0.6),
    (1.7, 0.6, 0.4, 0.8),
    (0.1, 0.05, 0.5, 0.6),  # static: V T_ss = 0.04 <= 2 eta a = 0.12
    (0.1, 0.15, 0.45, 0.6),  # static, just: V T_ss = 0.12
    (0.8, 0.4, 0.7, 0.0),  # eta = 0
    (2.0, 0.8, 0.3, 0.3),
    (0.25, 0.2, 0.9, 0.95),
]
PATTERNS = [ProposedPattern, FixedZMPPattern]


def _make(cls, v, s, z, eta, **kw):
    return cls(GaitParams(v, s, z, **kw), FootParams(eta=eta))


def _interior_times(pat, n=400, gap=1e-4):
    """Times inside segments, at least ``gap`` away from every boundary."""
    b = pat.boundaries
    t = np.linspace(b[0], b[-1], n)
    keep = np.min(np.abs(t[:, None] - b[None, :]), axis=1) > gap
    return t[keep]


@pytest.mark.parametrize("cls", PATTERNS)
@pytest.mark.parametrize(("v", "s", "z", "eta"), GRID)
def test_lipm_relation_with_numerical_derivatives(cls, v, s, z, eta):
    """p = x - (z_c/g) xdd and q = y - (z_c/g) ydd to 1e-9, with xdd, ydd taken by central
    differences of the pattern's own velocity (so the check does not trust its xdd)."""
    pat = _make(cls, v, s, z, eta)
    t = _interior_times(pat)
    h = 1e-6
    st0, sp, sm = pat.state(t), pat.state(t + h), pat.state(t - h)
    xdd = (sp.xd - sm.xd) / (2 * h)
    ydd = (sp.yd - sm.yd) / (2 * h)
    assert np.allclose(st0.p, st0.x - z / G * xdd, rtol=0, atol=1e-9)
    assert np.allclose(st0.q, st0.y - z / G * ydd, rtol=0, atol=1e-9)
    # and the velocity is the derivative of the position
    assert np.allclose(st0.xd, (sp.x - sm.x) / (2 * h), rtol=0, atol=1e-8)
    assert np.allclose(st0.yd, (sp.y - sm.y) / (2 * h), rtol=0, atol=1e-8)
    # the reported accelerations obey the LIPM too (on every sample, boundaries included)
    smp = pat.sample(101).state
    assert np.allclose(smp.p, smp.x - z / G * smp.xdd, rtol=0, atol=1e-9)
    assert np.allclose(smp.q, smp.y - z / G * smp.ydd, rtol=0, atol=1e-9)


@pytest.mark.parametrize("cls", PATTERNS)
@pytest.mark.parametrize(("v", "s", "z", "eta"), GRID)
def test_integrating_the_lipm_reproduces_the_com(cls, v, s, z, eta):
    """solve_ivp of xdd = omega^2 (x - p(t)), ydd = omega^2 (y - q(t)) from the step's initial
    state, segment by segment through the ZMP jumps, reproduces x(t), y(t) to 1e-6 and ends at
    x(T/2) = S/2, y(T/2) = 0."""
    pat = _make(cls, v, s, z, eta)
    w2 = G / z
    b = pat.boundaries
    s0 = pat.state(b[0])
    state = np.array([s0.x, s0.xd, s0.y, s0.yd], dtype=float)
    for j in range(len(b) - 1):
        t0, t1 = b[j], b[j + 1]
        if t1 <= t0:
            continue  # zero-length segment (static case, eta = 0)

        def rhs(t, u, j=j):
            zmp = pat._evaluate(np.array([[t]]), np.array([[j]]))
            return [u[1], w2 * (u[0] - zmp.p[0, 0]), u[3], w2 * (u[2] - zmp.q[0, 0])]

        ts = np.linspace(t0, t1, 7)
        sol = solve_ivp(rhs, (t0, t1), state, t_eval=ts, rtol=1e-12, atol=1e-14, method="DOP853")
        ref = pat._evaluate(ts[None, :], np.full((1, ts.size), j))
        assert np.allclose(sol.y[0], ref.x[0], rtol=0, atol=1e-6)
        assert np.allclose(sol.y[2], ref.y[0], rtol=0, atol=1e-6)
        state = sol.y[:, -1]
    assert state[0] == pytest.approx(s / 2, abs=1e-6)
    assert state[2] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("cls", PATTERNS)
@pytest.mark.parametrize(("v", "s", "z", "eta"), GRID)
def test_boundary_conditions_and_periodicity(cls, v, s, z, eta):
    """x(-T/2) = -S/2, x(T/2) = S/2, y(+-T/2) = 0; the step is periodic: the forward velocity at
    the end equals the start, the lateral one is mirrored (the next step is y -> -y)."""
    pat = _make(cls, v, s, z, eta)
    period = s / v
    a, e = pat.state(-period / 2), pat.state(period / 2, side="left")
    assert a.x == pytest.approx(-s / 2, abs=1e-12)
    assert e.x == pytest.approx(s / 2, abs=1e-12)
    assert abs(a.y) < 1e-12 and abs(e.y) < 1e-12
    assert e.xd == pytest.approx(a.xd, rel=1e-12)
    assert e.yd == pytest.approx(-a.yd, rel=1e-12)
    assert a.yd > 0  # the COM heads towards the support foot at +W/2


@pytest.mark.parametrize("cls", PATTERNS)
@pytest.mark.parametrize(("v", "s", "z", "eta"), GRID)
def test_position_and_velocity_continuous_at_boundaries(cls, v, s, z, eta):
    """At every phase boundary the left and right limits of x, y, xd, yd agree (1e-12 relative)."""
    pat = _make(cls, v, s, z, eta)
    b = pat.boundaries[1:-1]
    left, right = pat.state(b, side="left"), pat.state(b, side="right")
    for name, tol in (("x", 1e-12), ("y", 1e-12), ("xd", 1e-11), ("yd", 1e-11)):
        lv, rv = getattr(left, name), getattr(right, name)
        assert np.allclose(lv, rv, rtol=0, atol=tol), name


@pytest.mark.parametrize("cls", PATTERNS)
@pytest.mark.parametrize(("v", "s", "z", "eta"), GRID)
def test_mean_forward_speed_is_v(cls, v, s, z, eta):
    """(1/T) integral of xd over the step (adaptive quadrature per segment) equals V."""
    pat = _make(cls, v, s, z, eta)
    assert _mean_speed(pat) == pytest.approx(v, rel=1e-10)


def _mean_speed(pat):
    """(1/T) integral of xd dt by adaptive quadrature, segment by segment."""
    b = pat.boundaries
    total = 0.0
    for j in range(len(b) - 1):
        if b[j + 1] > b[j]:
            total += quad(
                lambda t, j=j: pat._evaluate(np.array([[t]]), np.array([[j]])).xd[0, 0],
                b[j],
                b[j + 1],
                epsabs=1e-14,
                epsrel=1e-13,
            )[0]
    return total / (b[-1] - b[0])


def _hull_margin(points, corners):
    """Largest signed distance of ``points`` outside the convex hull of ``corners`` (scipy)."""
    hull = ConvexHull(corners)
    return np.max(points @ hull.equations[:, :2].T + hull.equations[:, 2], axis=1)


def _corners(cx, cy, hx, hy):
    return np.array([[cx + sx * hx, cy + sy * hy] for sx in (-1, 1) for sy in (-1, 1)])


def _assert_zmp_allowed(pat, tol=1e-12):
    g, foot = pat.gait.params(0), pat.foot
    hx, hy = foot.azr_half_length, foot.azr_half_width
    smp = pat.sample(301)
    st0, ph = smp.state, smp.phase[0]
    p, q = st0.p[0], st0.q[0]
    ssp = ph == SSP
    assert np.all(np.abs(p[ssp]) <= hx + tol)
    assert np.all(np.abs(q[ssp] - g.step_width / 2) <= hy + tol)
    support = _corners(0.0, g.step_width / 2, hx, hy)
    for phase, other_x in ((DSP_FIRST, -g.step_length), (DSP_LAST, g.step_length)):
        sel = ph == phase
        corners = np.vstack([support, _corners(other_x, -g.step_width / 2, hx, hy)])
        pts = np.stack([p[sel], q[sel]], axis=1)
        assert np.all(_hull_margin(pts, corners) <= tol)


@pytest.mark.parametrize(("v", "s", "z", "eta"), [g for g in GRID if g[3] > 0])
def test_proposed_zmp_in_azr_and_dsp_hull(v, s, z, eta):
    """The proposed pattern's ZMP stays in the support AZR in SSP and in the convex hull of
    both feet's AZRs in DSP (hull from scipy), to 1e-12 (paper defaults W, C, DSP ratio)."""
    _assert_zmp_allowed(_make(ProposedPattern, v, s, z, eta))


def test_proposed_zmp_on_the_edges_and_fixed_at_the_centre():
    """Proposed: in SSP the ZMP is at the rear edge -eta a while decelerating, follows the COM
    across, then sits at the front edge +eta a; laterally at the inner edge W/2 - eta b. Fixed:
    the ZMP is at the sole centre (0, W/2) throughout SSP."""
    g = GaitParams(0.5, 0.3, 0.5)
    pro, fix = ProposedPattern(g, FOOT), FixedZMPPattern(g, FOOT)
    ea, eb = FOOT.azr_half_length, FOOT.azr_half_width
    tc = float(pro.t_c[0, 0])
    assert 0 < tc < g.t_ss
    t_dec = np.linspace(-g.t_ss / 2, -tc / 2, 9)[1:-1]
    t_acc = np.linspace(tc / 2, g.t_ss / 2, 9)[1:-1]
    t_cross = np.linspace(-tc / 2, tc / 2, 9)[1:-1]
    assert np.allclose(pro.zmp(t_dec)[:, 0], -ea, atol=1e-15)
    assert np.allclose(pro.zmp(t_acc)[:, 0], ea, atol=1e-15)
    assert np.allclose(pro.zmp(t_cross)[:, 0], pro.pos(t_cross)[:, 0], atol=1e-15)
    t_ssp = np.linspace(-g.t_ss / 2, g.t_ss / 2, 21)[1:-1]
    assert np.allclose(pro.zmp(t_ssp)[:, 1], g.step_width / 2 - eb, atol=1e-15)
    assert np.allclose(fix.zmp(t_ssp), [0.0, g.step_width / 2], atol=1e-15)
    # constant COM speed across the AZR, and in DSP
    assert np.allclose(pro.vel(t_cross)[:, 0], pro.v_ss[0, 0], rtol=1e-13)
    t_ds = np.linspace(-g.period / 2, -g.t_ss / 2, 5)
    assert np.allclose(pro.vel(t_ds)[:, 0], pro.v_ds[0, 0], rtol=1e-13)


@pytest.mark.parametrize(("v", "s", "z", "eta"), GRID)
def test_v_ss_solves_the_boundary_equation(v, s, z, eta):
    """In the dynamic case V_ss solves eta a + (V_ss/omega) sinh(omega h) + (T_ds/2) V_ss
    cosh(omega h) = S/2 with h = T_ss/2 - eta a / V_ss to ~1e-14 relative; in the static case
    (V T_ss <= 2 eta a) the COM moves at V throughout."""
    g, foot = GaitParams(v, s, z), FootParams(eta=eta)
    pat = ProposedPattern(g, foot)
    ea = foot.azr_half_length
    static = v * g.t_ss <= 2 * ea
    assert bool(pat.static[0, 0]) == static
    if static:
        t = np.linspace(-g.period / 2, g.period / 2, 51)
        assert np.allclose(pat.vel(t)[:, 0], v, rtol=1e-14)
        assert np.all(np.abs(pat.zmp(t)[:, 0]) <= s / 2 + 1e-15)
        return
    vss = float(pat.v_ss[0, 0])
    h = g.t_ss / 2 - ea / vss
    w = g.omega
    lhs = ea + vss / w * math.sinh(w * h) + g.t_ds / 2 * vss * math.cosh(w * h)
    assert lhs == pytest.approx(s / 2, rel=1e-14, abs=0)
    assert float(pat.h[0, 0]) == pytest.approx(h, rel=1e-13)
    assert float(pat.v_ds[0, 0]) == pytest.approx(vss * math.cosh(w * h), rel=1e-14)
    assert vss < v < float(pat.v_ds[0, 0])  # slowest over the foot, fastest in DSP


@pytest.mark.parametrize(("v", "s", "z"), [(0.4, 0.3, 0.5), (1.7, 0.6, 0.4), (0.1, 0.05, 0.9)])
def test_eta_zero_closed_form_and_fixed_baseline(v, s, z):
    """With eta = 0, t_c = 0 and V_ss = (S/2) / (sinh(omega T_ss/2)/omega + (T_ds/2)
    cosh(omega T_ss/2)) (eq. 21 corrected); the fixed-ZMP pattern is that pattern whatever
    foot.eta says, and its lateral speed is
    V_y = omega (W/2) / (coth(omega T_ss/2) + omega T_ds/2)."""
    g = GaitParams(v, s, z)
    w, half = g.omega, g.omega * g.t_ss / 2
    vss = (s / 2) / (math.sinh(half) / w + g.t_ds / 2 * math.cosh(half))
    zero = ProposedPattern(g, FootParams(eta=0.0))
    fixed = FixedZMPPattern(g, FootParams(eta=0.9))
    vy = w * (g.step_width / 2) / (1 / math.tanh(half) + w * g.t_ds / 2)
    for pat in (zero, fixed):
        assert float(pat.t_c[0, 0]) == 0.0
        assert float(pat.v_ss[0, 0]) == pytest.approx(vss, rel=1e-13)
        assert float(pat.v_y[0, 0]) == pytest.approx(vy, rel=1e-13)
    assert fixed.eta == 0.0 and fixed.foot.eta == 0.9
    t = np.linspace(-g.period / 2, g.period / 2, 77)
    assert np.allclose(zero.pos(t), fixed.pos(t), rtol=0, atol=1e-15)


def test_batch_equals_single_candidates():
    """A batch of K candidates gives, candidate by candidate, the same coefficients and samples
    as K single-gait patterns (static, dynamic and limit cases mixed)."""
    gaits = [GaitParams(v, s, z) for v, s, z, _ in GRID]
    batch = GaitBatch(
        np.array([g.speed for g in gaits]),
        np.array([g.step_length for g in gaits]),
        np.array([g.com_height for g in gaits]),
    )
    for cls in PATTERNS:
        pb = cls(batch, FOOT)
        sb = pb.sample(60)
        assert sb.t.shape[0] == len(gaits)
        for k, g in enumerate(gaits):
            ps = cls(g, FOOT)
            ss = ps.sample(60)
            for name in ("v_ss", "v_ds", "t_c", "h", "v_y", "k_y", "static"):
                assert np.array_equal(getattr(pb, name)[k], getattr(ps, name)[0]), name
            assert np.allclose(sb.t[k], ss.t[0], rtol=0, atol=1e-15)
            assert np.array_equal(sb.seg[k], ss.seg[0])
            for name in ("x", "y", "xd", "yd", "xdd", "ydd", "p", "q"):
                assert np.allclose(
                    getattr(sb.state, name)[k], getattr(ss.state, name)[0], rtol=1e-14, atol=1e-15
                ), name


def test_sample_grid_holds_every_boundary_twice():
    """Each inner phase boundary (incl. the kinks +-t_c/2) is sampled as a left and a right limit;
    integrating xd with the trapezoidal rule on a fine grid converges to S (the COM advance)."""
    g = GaitParams(0.4, 0.3, 0.5)
    pat = ProposedPattern(g, FOOT)
    smp = pat.sample(2001)
    for bd in pat.boundaries[1:-1]:
        assert np.count_nonzero(smp.t[0] == bd) >= 2
    travel = np.trapezoid(smp.state.xd[0], smp.t[0])
    assert travel == pytest.approx(g.step_length, rel=1e-6)


# -- property-based -------------------------------------------------------------

valid = st.fixed_dictionaries(
    {
        "v": st.floats(0.05, 2.5),
        "s": st.floats(0.02, 1.0),
        "z": st.floats(0.15, 1.5),
        "eta": st.floats(0.0, 0.95),
        "w": st.floats(0.0, 0.3),
        "r": st.floats(0.05, 0.9),
    }
)


@settings(max_examples=40, deadline=None)
@given(valid)
# a slow, low gait (omega T_ss / 2 = 43) whose V_ss is 1e-18 of the bracket: found by hypothesis
@example({"v": 0.0625, "s": 1.0, "z": 0.1875, "eta": 0.0, "w": 0.0, "r": 0.25})
@example({"v": 0.0625, "s": 1.0, "z": 0.1875, "eta": 0.5, "w": 0.1, "r": 0.25})
def test_property_continuity_lipm_speed_and_ssp_zmp(prm):
    """For random valid parameters: continuity of position and velocity at every boundary,
    x(+-T/2) = +-S/2, y(+-T/2) = 0, the LIPM relation on every sample, mean speed V
    (quadrature), and the SSP ZMP inside the support AZR."""
    g = GaitParams(prm["v"], prm["s"], prm["z"], step_width=prm["w"], dsp_ratio=prm["r"])
    foot = FootParams(eta=prm["eta"])
    for cls in PATTERNS:
        pat = cls(g, foot)
        b = pat.boundaries
        left, right = pat.state(b[1:-1], side="left"), pat.state(b[1:-1])
        for name in ("x", "y", "xd", "yd"):
            lv, rv = getattr(left, name), getattr(right, name)
            assert np.allclose(lv, rv, rtol=1e-9, atol=1e-12), name
        ends = pat.state(np.array([b[0], b[-1]]))
        assert np.allclose(ends.x, [-g.step_length / 2, g.step_length / 2], atol=1e-12)
        assert np.allclose(ends.y, 0.0, atol=1e-12)
        smp = pat.sample(1001)
        s0 = smp.state
        assert np.allclose(s0.p, s0.x - s0.xdd / g.omega**2, rtol=0, atol=1e-9)
        assert np.allclose(s0.q, s0.y - s0.ydd / g.omega**2, rtol=0, atol=1e-9)
        assert _mean_speed(pat) == pytest.approx(g.speed, rel=1e-9)
        ssp = smp.phase[0] == SSP
        eta = pat.eta
        assert np.all(np.abs(s0.p[0, ssp]) <= eta * foot.half_length + 1e-12)
        assert np.all(np.abs(s0.q[0, ssp] - g.step_width / 2) <= eta * foot.half_width + 1e-12)


@settings(max_examples=25, deadline=None)
@given(st.floats(0.05, 2.0), st.floats(0.05, 0.8), st.floats(0.2, 1.2), st.floats(0.3, 0.95))
def test_property_proposed_zmp_in_dsp_hull_at_paper_geometry(v, s, z, eta):
    """At the paper's W = 0.12 m and DSP ratio 0.2, for random V, S, z_c and eta >= 0.3, the
    proposed pattern's ZMP is in the AZR in SSP and in the two-AZR hull in DSP (1e-12).
    (It is not for every geometry: with small eta, wide steps or long DSPs the DSP ZMP,
    which equals the COM, can leave the hull; SC must be evaluated, not assumed.)"""
    _assert_zmp_allowed(ProposedPattern(GaitParams(v, s, z), FootParams(eta=eta)))


def test_dsp_zmp_can_leave_the_hull_for_a_small_allowance():
    """With eta = 0.05, W = 0.3 m and a long DSP, the DSP ZMP (= COM) is outside the hull of the
    two small AZRs: the region is a property of the geometry, not guaranteed by the pattern."""
    g = GaitParams(2.0, 0.6, 1.2, step_width=0.3, dsp_ratio=0.6)
    pat = ProposedPattern(g, FootParams(eta=0.05))
    with pytest.raises(AssertionError):
        _assert_zmp_allowed(pat)


bad_values = st.one_of(st.floats(max_value=0.0), st.just(float("nan")), st.just(float("inf")))


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(["speed", "step_length", "com_height"]), bad_values)
def test_property_invalid_gait_raises_naming_the_field(field, value):
    """V <= 0, S <= 0 or z_c <= 0 (or not finite) raise ParameterError naming the field, for
    a single gait and for a batch."""
    kw = {"speed": 0.4, "step_length": 0.3, "com_height": 0.5, field: value}
    with pytest.raises(ParameterError) as exc:
        ProposedPattern(GaitParams(**kw))
    assert exc.value.field == field
    arrays = {k: np.array([v_, 0.4]) for k, v_ in kw.items()}
    with pytest.raises(ParameterError) as exc:
        FixedZMPPattern(GaitBatch(**arrays))
    assert exc.value.field == field


@settings(max_examples=30, deadline=None)
@given(st.one_of(st.floats(max_value=-1e-12), st.floats(min_value=1.0), st.just(float("nan"))))
def test_property_invalid_eta_raises(eta):
    """eta outside [0, 1) raises ParameterError naming eta."""
    with pytest.raises(ParameterError) as exc:
        ProposedPattern(GaitParams(0.4, 0.3, 0.5), FootParams(eta=eta))
    assert exc.value.field == "eta"


@settings(max_examples=30, deadline=None)
@given(st.one_of(st.floats(max_value=0.0), st.floats(min_value=1.0), st.just(float("nan"))))
def test_property_invalid_dsp_ratio_raises(r):
    """A DSP ratio outside (0, 1) raises ParameterError naming dsp_ratio (single and batch)."""
    with pytest.raises(ParameterError) as exc:
        ProposedPattern(GaitParams(0.4, 0.3, 0.5, dsp_ratio=r))
    assert exc.value.field == "dsp_ratio"
    with pytest.raises(ParameterError) as exc:
        ProposedPattern(GaitBatch(np.array([0.4]), np.array([0.3]), np.array([0.5]), dsp_ratio=r))
    assert exc.value.field == "dsp_ratio"


def test_grid_covers_static_dynamic_and_eta_zero():
    """The test grid really contains static, dynamic and eta = 0 gaits (guards the grid)."""
    kinds = set()
    for v, s, z, eta in GRID:
        pat = _make(ProposedPattern, v, s, z, eta)
        kinds.add("eta0" if eta == 0 else ("static" if pat.static[0, 0] else "dynamic"))
    assert kinds == {"eta0", "static", "dynamic"}


def test_gait_whose_cosh_would_overflow_is_rejected():
    """A step so long that omega T/2 > 700 (cosh overflows float64) raises ParameterError naming
    speed, rather than returning inf/nan trajectories."""
    with pytest.raises(ParameterError) as exc:
        ProposedPattern(GaitParams(0.001, 0.5, 0.05))
    assert exc.value.field == "speed"


def test_v_ss_solver_converges_over_the_whole_search_box_at_slow_speed():
    """At 0.02 m/s (steps up to 60 s, f growing like e^(omega h)) V_ss converges for every
    (S, z_c) of the optimiser's box, in few iterations, and meets x(T/2) = S/2."""
    S, z = np.meshgrid(np.linspace(0.05, 1.2, 40), np.linspace(0.35, 0.85, 30))
    p = ProposedPattern(GaitBatch(np.full(S.size, 0.02), S.ravel(), z.ravel()), FootParams())
    assert p.newton_iterations <= 30
    x_end = p.sample(8).state.x[:, -1]
    np.testing.assert_allclose(x_end, S.ravel() / 2, atol=1e-9)
