"""Constraints: SC, FFL, YML on a sampled step, and the constraint interface (docs/model.md)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from gaitplan.exceptions import ParameterError
from gaitplan.model.azr import zmp_distance
from gaitplan.model.forces import com_force
from gaitplan.model.params import FootParams, GaitParams, Limits
from gaitplan.model.pattern import DSP_FIRST, DSP_LAST, SSP, COMState, GaitBatch, StepSamples
from gaitplan.model.proposed import FixedZMPPattern, ProposedPattern
from gaitplan.scoring.constraints import (
    CONSTRAINT_NAMES,
    DEFAULT_CONSTRAINTS,
    Constraint,
    ConstraintResult,
    JointPositionLimit,
    worst_over_step,
)
from gaitplan.scoring.constraints.base import TOLERANCE
from gaitplan.scoring.constraints.friction import friction
from gaitplan.scoring.constraints.yaw import yaw_moment, yaw_moment_values
from gaitplan.scoring.constraints.zmp import zmp_stability
from gaitplan.scoring.options import ModelOptions
from gaitplan.scoring.problem import Problem
from gaitplan.search.optimizer import optimize

G = 9.81
GAIT = GaitParams(0.4, 0.3, 0.5)
FOOT = FootParams()
MASS = 60.0

#: The paper's model (these tests check its constraints and pipeline).
PAPER = ModelOptions(model="paper")


def _with_zmp(pat, p, q, phase, xdd=None, ydd=None):
    """Synthetic samples (1, N) of ``pat`` with a given ZMP, phase and acceleration."""
    p = np.atleast_2d(np.asarray(p, float))
    z = np.zeros_like(p)
    state = COMState(
        x=z, y=z, xd=z, yd=z,
        xdd=z if xdd is None else np.atleast_2d(xdd), ydd=z if ydd is None else np.atleast_2d(ydd),
        p=p, q=np.atleast_2d(np.asarray(q, float)),
    )  # fmt: skip
    t = np.atleast_2d(np.linspace(0.0, 1.0, p.shape[1]))
    return StepSamples(t=t, seg=np.zeros_like(p, int), phase=np.atleast_2d(phase), state=state)


def _corners(cx, cy, hx, hy):
    return np.array([[cx + sx * hx, cy + sy * hy] for sx in (-1, 1) for sy in (-1, 1)])


def _ref_sdf(points, corners):
    """Signed distance from the convex hull of ``corners``: scipy's hull facets, and for outside
    points the distance to the nearest hull edge (segment)."""
    hull = ConvexHull(corners)
    lines = points @ hull.equations[:, :2].T + hull.equations[:, 2]
    inside = np.all(lines <= 0, axis=1)
    ring = corners[hull.vertices]
    dist = np.full(len(points), np.inf)
    for a, b in zip(ring, np.roll(ring, -1, axis=0), strict=True):
        e = b - a
        u = np.clip(((points - a) @ e) / (e @ e), 0, 1)
        dist = np.minimum(dist, np.linalg.norm(points - a - u[:, None] * e, axis=1))
    return np.where(inside, np.max(lines, axis=1), dist)


@pytest.mark.parametrize("phase", [DSP_FIRST, DSP_LAST, SSP])
@pytest.mark.parametrize(("s", "w", "eta"), [(0.3, 0.12, 0.6), (0.05, 0.0, 0.3), (0.8, 0.3, 0.95)])
def test_zmp_distance_matches_a_scipy_hull(phase, s, w, eta):
    """The signed distance outside the allowed region (support AZR in SSP, the two AZRs' hull in
    DSP) equals a reference built on scipy's ConvexHull, for random points inside and outside."""
    foot = FootParams(eta=eta)
    pat = ProposedPattern(GaitParams(0.4, s, 0.5, step_width=w), foot)
    hx, hy = foot.azr_half_length, foot.azr_half_width
    corners = _corners(0.0, w / 2, hx, hy)
    if phase != SSP:
        other = -s if phase == DSP_FIRST else s
        corners = np.vstack([corners, _corners(other, -w / 2, hx, hy)])
    rng = np.random.default_rng(7)
    pts = np.column_stack([rng.uniform(-1.2 * s - 0.2, 1.2 * s + 0.2, 3000),
                           rng.uniform(-w - 0.1, w + 0.1, 3000)])  # fmt: skip
    d = zmp_distance(_with_zmp(pat, pts[:, 0], pts[:, 1], np.full(len(pts), phase)), pat)
    ref = _ref_sdf(pts, corners)
    assert np.allclose(d[0], ref, rtol=0, atol=1e-12)
    assert (ref < 0).any() and (ref > 0).any()  # both sides were probed


def test_zmp_distance_for_a_point_azr():
    """With eta = 0 the AZR is the sole centre and the DSP hull the segment between the two
    centres: the distance is the distance to that segment (never negative)."""
    foot = FootParams(eta=0.0)
    pat = FixedZMPPattern(GAIT, foot)
    a, b = np.array([-GAIT.step_length, -GAIT.step_width / 2]), np.array([0, GAIT.step_width / 2])
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(-0.4, 0.1, 500), rng.uniform(-0.1, 0.1, 500)])
    d = zmp_distance(_with_zmp(pat, pts[:, 0], pts[:, 1], np.full(500, DSP_FIRST)), pat)[0]
    e = b - a
    u = np.clip(((pts - a) @ e) / (e @ e), 0, 1)
    ref = np.linalg.norm(pts - a - u[:, None] * e, axis=1)
    assert np.allclose(d, ref, atol=1e-12)
    mid = zmp_distance(_with_zmp(pat, [(a[0] + b[0]) / 2], [0.0], [DSP_FIRST]), pat)
    assert abs(mid[0, 0]) < 1e-15


def test_sc_reports_the_worst_excursion_and_when():
    """A ZMP pushed 1 cm beyond the front AZR edge at one SSP sample gives worst = 0.01 m at that
    sample's time, ok = False; the same samples without the push are ok with worst <= 0."""
    pat = ProposedPattern(GAIT, FOOT)
    n = 11
    p = np.zeros(n)
    q = np.full(n, GAIT.step_width / 2)
    p[6] = FOOT.azr_half_length + 0.01
    smp = _with_zmp(pat, p, q, np.full(n, SSP))
    res = zmp_stability(smp, pat)
    assert isinstance(res.ok, bool) and not res.ok
    assert res.worst == pytest.approx(0.01, abs=1e-15)
    assert res.time == pytest.approx(smp.t[0, 6])
    assert res.limit == 0.0 and res.name == "zmp"
    p[6] = 0.0
    res = zmp_stability(_with_zmp(pat, p, q, np.full(n, SSP)), pat)
    assert res.ok and res.worst == pytest.approx(-min(FOOT.azr_half_length, FOOT.azr_half_width))


def test_sc_of_the_patterns():
    """The proposed pattern uses the AZR to its edge (SC margin 0 to 1e-12); the fixed pattern's
    SSP ZMP sits at the sole centre, margin min(eta a, eta b) to the robot's AZR."""
    pro, fix = ProposedPattern(GAIT, FOOT), FixedZMPPattern(GAIT, FOOT)
    res = zmp_stability(pro.sample(200), pro)
    assert res.ok and abs(res.worst) <= 1e-12
    smp = fix.sample(200)
    d = zmp_distance(smp, fix)[smp.phase == SSP]
    assert np.allclose(d, -min(FOOT.azr_half_length, FOOT.azr_half_width), atol=1e-15)


def test_friction_is_the_peak_horizontal_acceleration_over_g():
    """FFL worst = max sqrt(xdd^2 + ydd^2)/g at the sample where it occurs; ok iff <= mu."""
    pat = ProposedPattern(GaitParams(1.2, 0.5, 0.4), FOOT)
    smp = pat.sample(300)
    acc = np.sqrt(smp.state.xdd**2 + smp.state.ydd**2)[0] / G
    res = friction(smp, pat, Limits(mu=0.5))
    assert res.worst == pytest.approx(acc.max(), rel=1e-15)
    assert res.time == smp.t[0, np.argmax(acc)]
    assert res.ok == (acc.max() <= 0.5) and res.limit == 0.5
    tight = friction(smp, pat, Limits(mu=0.5 * acc.max()))
    assert not tight.ok


def test_yaw_moment_is_the_zmp_lever_cross_force():
    """M_z = ((r_zmp - c_support) x F) . z with c_support = (0, W/2) in SSP (np.cross as the
    reference); it vanishes in DSP for the proposed pattern (no horizontal force); reversing the
    horizontal force ("as_printed") flips the sign of M_z, not |M_z|."""
    pat = ProposedPattern(GaitParams(0.8, 0.45, 0.45), FOOT)
    smp = pat.sample(200)
    f = com_force(smp.state, MASS, G)
    lever = np.stack(
        [smp.state.p, smp.state.q - GAIT.step_width / 2, np.zeros_like(smp.state.p)], axis=-1
    )
    ref = np.cross(lever, f)[..., 2]
    mz = yaw_moment_values(smp, pat, MASS)
    ssp = smp.phase == SSP
    assert np.allclose(mz[ssp], ref[ssp], rtol=1e-13, atol=1e-12)
    assert np.all(np.abs(mz[~ssp]) < 1e-9)
    printed = yaw_moment_values(smp, pat, MASS, convention="as_printed")
    assert np.allclose(printed, -mz, atol=1e-12)
    res = yaw_moment(smp, pat, MASS, Limits(yaw_max=6.0))
    assert res.worst == pytest.approx(np.abs(ref[ssp]).max(), rel=1e-13)
    assert res.ok == (res.worst <= 6.0)
    assert res.worst > 0.1  # the ZMP offsets do produce a yaw moment


def test_yaw_moment_in_dsp_uses_the_sole_with_the_larger_share():
    """For a pattern with horizontal force in DSP, M_z is taken about the support sole centre
    while w >= 1/2 and about the other sole's centre, (-S, -W/2) in the first DSP, when w < 1/2."""
    pat = ProposedPattern(GAIT, FOOT)
    p, q = np.array([-0.1, -0.1]), np.array([0.0, 0.0])
    acc = np.array([1.0, 1.0])
    smp = _with_zmp(pat, p, q, [DSP_FIRST, DSP_FIRST], xdd=acc, ydd=acc)
    mz = yaw_moment_values(smp, pat, MASS, share=np.array([[0.8, 0.3]]))[0]
    fx = fy = MASS * 1.0
    s, w = GAIT.step_length, GAIT.step_width
    assert mz[0] == pytest.approx((p[0] - 0.0) * fy - (q[0] - w / 2) * fx)
    assert mz[1] == pytest.approx((p[1] + s) * fy - (q[1] + w / 2) * fx)


def test_batch_results_equal_single_results():
    """For a batch, ok/worst/time are (K,) arrays equal to the K single-candidate results."""
    batch = GaitBatch(
        np.array([0.4, 1.2, 0.1]), np.array([0.3, 0.5, 0.05]), np.array([0.5, 0.4, 0.6])
    )
    pb = ProposedPattern(batch, FOOT)
    sb = pb.sample(150)
    funcs = [
        lambda s, p: zmp_stability(s, p),
        lambda s, p: friction(s, p, Limits()),
        lambda s, p: yaw_moment(s, p, MASS, Limits()),
    ]
    for fn in funcs:
        rb = fn(sb, pb)
        assert rb.ok.shape == rb.worst.shape == rb.time.shape == (3,)
        for k in range(3):
            ps = ProposedPattern(batch.params(k), FOOT)
            rs = fn(ps.sample(150), ps)
            assert isinstance(rs.worst, float) and isinstance(rs.ok, bool)
            assert rs.ok == bool(rb.ok[k]) and rs.time == pytest.approx(rb.time[k], abs=1e-15)
            assert rs.worst == pytest.approx(rb.worst[k], rel=1e-12, abs=1e-15)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=40), st.floats(0.1, 1.0))
def test_worst_over_step_takes_the_maximum(value, limit):
    """worst = max of the values, time of that sample, ok iff worst <= limit within the
    verdicts' tolerance (1e-9: hypothesis found 1.0 against a limit of 1 - 1e-16), margin the slack
    over the scale; (1, N) with single=True gives floats/bool, (K, N) gives (K,) arrays."""
    value = np.array(value)
    t = np.linspace(-0.5, 0.5, value.size)
    res = worst_over_step("x", value[None], t, limit, scale=2.0, single=True)
    assert res.name == "x" and res.worst == value.max() and res.time == t[np.argmax(value)]
    assert res.ok == (value.max() <= limit + TOLERANCE) and isinstance(res.ok, bool)
    assert res.margin == pytest.approx((limit - value.max()) / 2.0, abs=1e-15)
    two = worst_over_step("x", np.vstack([value, value[::-1]]), np.vstack([t, t]), limit)
    assert two.worst.shape == (2,) and np.all(two.worst == value.max())
    assert two.time[1] == t[np.argmax(value[::-1])]


def test_constraint_result_is_frozen():
    """ConstraintResult is immutable (a frozen dataclass)."""
    res = worst_over_step("x", np.array([[0.1, 0.2]]), np.array([0.0, 1.0]), 0.5)
    assert isinstance(res, ConstraintResult)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.ok = False  # type: ignore[misc]


# -- the constraint interface ---------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class ComHeight(Constraint):
    """A toy constraint: COM height <= 0.8 m."""

    name: str = "com_height"
    symbol: str = "CH"
    unit: str = "m"
    limit: float | None = 0.8

    def evaluate(self, step):
        return self.judge(step, step.com[..., 2])


@dataclasses.dataclass(frozen=True)
class PeakTorque(Constraint):
    """A toy constraint on the motion: max |tau| over the joints and the step."""

    name: str = "peak_torque"
    symbol: str = "TQ"
    unit: str = "N m"
    limit: float | None = 150.0
    needs: str = "motion"

    def evaluate(self, step):
        return self.judge(step, np.abs(step.tau).max(axis=-1))


@pytest.fixture(scope="module")
def paper_problem(paper_robot):
    return Problem(paper_robot, options=PAPER)


def test_the_registry_is_one_list_of_named_constraints(paper_problem):
    """The default problem holds the registry's constraints, in the paper's order, each with
    its own name, MODEL symbol, unit and needs, then the URDF's joint position limits (the
    paper robot's URDF declares them); the scores and results use those names."""
    assert paper_problem.constraints == (*DEFAULT_CONSTRAINTS, JointPositionLimit())
    assert [c.symbol for c in DEFAULT_CONSTRAINTS] == ["GC", "SC", "FFL", "YML"]
    assert [c.name for c in DEFAULT_CONSTRAINTS] == list(CONSTRAINT_NAMES)
    assert all(c.unit and c.needs == "pattern" for c in DEFAULT_CONSTRAINTS)
    s = paper_problem.score(0.4, [0.3], [0.65])
    names = [*CONSTRAINT_NAMES, "joint_position"]
    assert list(s.ok) == list(s.worst) == list(s.margin) == names
    r = paper_problem.evaluate(0.4, 0.3, 0.65)
    assert [c.symbol for c in r.constraints.values()] == ["GC", "SC", "FFL", "YML", "QLIM"]


def test_a_new_constraint_binds_in_the_report_and_shows_in_the_legend(paper_robot):
    """A toy constraint z_c <= 0.8 m, added in a few lines, cuts the paper's optimum (z_c*
    ~0.843 m, GC binding): optimize reports it binding at z_c* = 0.8 m, the map shows it
    cutting exactly the rows above 0.8 m, and the plot's legend names it with its symbol."""
    from gaitplan.viz.plots import feasibility_figure

    problem = Problem(paper_robot, options=PAPER, constraints=[*DEFAULT_CONSTRAINTS, ComHeight()])
    opt = optimize(problem, 0.4, grid_shape=(12, 13))  # a grid row at z_c = 0.808 m
    assert opt.feasible and "com_height" in opt.binding
    assert 0.8 - 1e-4 <= opt.com_height <= 0.8 + 1e-9
    grid = opt.grid
    below = grid.com_height <= 0.8
    np.testing.assert_array_equal(
        grid.ok["com_height"], np.broadcast_to(below[:, None], grid.msr.shape)
    )
    cut = grid.cut_by()
    assert (cut[~below] == list(grid.ok).index("com_height")).any()
    fig = feasibility_figure(opt.grid, opt)
    try:
        labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)
    assert "cut by com_height (CH)" in labels
    assert "cut by geometry (GC)" in labels


def test_a_motion_constraint_sees_the_joint_torques(paper_robot):
    """A constraint with needs="motion" gets q, qd, tau: its worst is max |tau| of the
    evaluated step's torques; where the legs cannot reach it is not judged (NaN, ok), and where
    it is violated the gait is infeasible."""
    problem = Problem(paper_robot, constraints=[*DEFAULT_CONSTRAINTS, PeakTorque()])
    S = np.array([0.3, 0.3, 0.5, 1.2])
    z = np.array([0.8, 0.45, 0.6, 0.84])
    s = problem.score(0.6, S, z)
    for k in range(len(S)):
        r = problem.evaluate(0.6, S[k], z[k])
        if r.constraints["geometry"].ok:
            peak = np.abs(r.tau).max()
            assert s.worst["peak_torque"][k] == pytest.approx(peak, rel=1e-12)
            assert bool(s.ok["peak_torque"][k]) == (peak <= 150.0)
        else:
            assert np.isnan(s.worst["peak_torque"][k]) and s.ok["peak_torque"][k]
        assert bool(s.feasible[k]) == all(c.ok for c in r.constraints.values())
    assert not s.ok["peak_torque"].all() and s.ok["peak_torque"].any()


def test_the_kinematics_runs_once_per_score(paper_robot, monkeypatch):
    """One score() of a batch solves each leg's kinematics once, for the candidates whose legs
    reach only, even with a motion constraint."""
    import gaitplan.scoring.problem as problem_module

    calls = []
    real = problem_module.leg_motion

    def counting(robot, leg, com, *args, **kwargs):
        calls.append(com.shape[0])
        return real(robot, leg, com, *args, **kwargs)

    monkeypatch.setattr(problem_module, "leg_motion", counting)
    problem = Problem(paper_robot, options=PAPER, constraints=[*DEFAULT_CONSTRAINTS, PeakTorque()])
    s = problem.score(0.6, [0.3, 1.2, 0.3], [0.7, 0.84, 0.6])
    assert list(s.ok["geometry"]) == [True, False, True]
    assert calls == [2, 2]


def test_a_kinematics_failure_is_a_gc_failure(paper_robot, monkeypatch):
    """A candidate whose kinematics fails although GC holds geometrically counts as GC
    violated (no motion, NaN MSR), once; the other candidates of its batch keep their scores,
    and evaluate returns it as infeasible instead of raising."""
    import gaitplan.scoring.problem as problem_module
    from gaitplan.exceptions import UnreachablePoseError
    from gaitplan.scoring.fused import numpy_pipeline

    problem = Problem(paper_robot, options=PAPER)
    S, z = np.array([0.3, 0.3, 0.3]), np.array([0.65, 0.705, 0.75])
    with numpy_pipeline():  # the failure is injected into the numpy pipeline's kinematics
        clean = problem.score(0.5, S, z)
    real = problem_module.leg_motion

    def failing(robot, leg, com, *args, **kwargs):
        if np.any(np.abs(com[..., 2] - 0.705) < 1e-9):
            raise UnreachablePoseError(leg.name, 0.0, residual=1.0)
        return real(robot, leg, com, *args, **kwargs)

    monkeypatch.setattr(problem_module, "leg_motion", failing)
    with numpy_pipeline():
        s = problem.score(0.5, S, z)
    assert clean.ok["geometry"].all()
    assert list(s.ok["geometry"]) == [True, False, True] and s.margin["geometry"][1] <= 0
    assert np.isnan(s.msr[1]) and not s.feasible[1]
    np.testing.assert_array_equal(s.msr[[0, 2]], clean.msr[[0, 2]])
    r = problem.evaluate(0.5, 0.3, 0.705)
    assert (
        not r.feasible
        and r.infeasible_because() == ["geometry", "msr not finite"]
        and np.isnan(r.q).all()
    )


def test_constraint_lists_are_checked(paper_robot):
    """Duplicate names, non-constraints and a bad ``needs`` are refused, naming the field."""
    with pytest.raises(ParameterError, match="constraints"):
        Problem(paper_robot, constraints=[*DEFAULT_CONSTRAINTS, ComHeight(), ComHeight()])
    with pytest.raises(ParameterError, match="constraints"):
        Problem(paper_robot, constraints=["geometry"])
    with pytest.raises(ParameterError, match="needs"):
        ComHeight(needs="torques")
