"""Evaluation of one candidate: energy, power balance, reference path, grid convergence, files."""

import csv
import math

import numpy as np
import pytest

from gaitplan.exceptions import ParameterError, ResultFileError
from gaitplan.model.params import FootParams
from gaitplan.scoring.problem import EvalResult, ModelOptions, Problem

#: The paper's model: most tests here check its numbers and its section 7.
PAPER = ModelOptions(model="paper")


@pytest.fixture(scope="module")
def problem(paper_robot):
    return Problem(paper_robot, options=PAPER)


@pytest.fixture(scope="module")
def result(problem):
    return problem.evaluate(0.4, 0.3, 0.65)


def test_power_balance_at_every_sample(result):
    """Sum over both legs of tau . qdot equals F . v_com at every sample (massless legs)."""
    lhs = np.sum(result.tau * result.qd, axis=1)
    rhs = np.sum(result.force * result.com_vel, axis=1)
    scale = np.max(np.abs(rhs)) + 1.0
    np.testing.assert_allclose(lhs, rhs, atol=1e-9 * scale)


def test_mechanical_energy_of_a_periodic_step_vanishes(result):
    """With regeneration and F_v = 0 the mechanical part integrates to ~0 over a step.

    It is the change of the COM's kinetic energy, and the step is periodic.
    The trapezoidal rule leaves O(dt^2); compared with m g S it must be tiny.
    """
    mech = result.joint_mechanical.sum()
    assert abs(mech) < 1e-4 * result.mass * result.gravity * result.step_length
    assert result.joint_heat.sum() > 0
    # With regeneration and F_v = 0 the total is heat + mechanical, viscous is 0.
    np.testing.assert_allclose(
        result.joint_energy, result.joint_heat + result.joint_mechanical, rtol=1e-12, atol=1e-12
    )
    assert np.all(result.joint_viscous == 0)


def test_swing_leg_carries_no_torque_in_single_support(result):
    """In SSP the massless swing (right) leg carries no force, so its torques are zero."""
    ssp = result.phase == 1
    right = [i for i, n in enumerate(result.joint_names) if n.startswith("right")]
    assert np.all(result.tau[np.ix_(ssp, right)] == 0)
    assert np.any(result.qd[np.ix_(ssp, right)] != 0)


@pytest.mark.parametrize("method", ["proposed", "fixed"])
def test_fast_path_equals_pinocchio_reference(paper_robot, method):
    """The closed-form path and the per-sample Pinocchio path give the same MSR to 1e-9."""
    opts = ModelOptions(method=method, n_samples=60, model="paper")
    fast = Problem(paper_robot, options=opts).evaluate(0.6, 0.4, 0.6)
    ref_opts = ModelOptions(method=method, n_samples=60, kinematics="reference", model="paper")
    ref = Problem(paper_robot, options=ref_opts).evaluate(0.6, 0.4, 0.6)
    assert fast.msr == pytest.approx(ref.msr, rel=1e-9)
    np.testing.assert_allclose(fast.q, ref.q, atol=1e-9)


@pytest.mark.parametrize(
    ("speed", "S", "z"), [(0.1, 0.12, 0.7), (0.4, 0.3, 0.65), (1.2, 0.6, 0.55), (2.0, 0.8, 0.45)]
)
def test_time_grid_is_converged(paper_robot, speed, S, z):
    """Halving the time step of the default grid changes the MSR by less than 0.1 %."""
    base = Problem(paper_robot, options=PAPER).evaluate(speed, S, z)
    n = base.options.n_samples
    fine_opts = ModelOptions(n_samples=2 * n, model="paper")
    fine = Problem(paper_robot, options=fine_opts).evaluate(speed, S, z)
    assert math.isfinite(base.msr)
    assert abs(base.msr - fine.msr) / fine.msr < 1e-3


def _short_shank_problem() -> Problem:
    """The new user's biped: a 0.45 m thigh on a 0.15 m shank (knee folds flat)."""
    from gaitplan.model.params import BipedParams
    from gaitplan.robot.biped import Robot
    from gaitplan.robot.urdf import paper_biped_urdf

    robot = Robot.from_urdf(paper_biped_urdf(BipedParams(thigh=0.45, shank=0.15)))
    return Problem(robot, options=PAPER)


def _assert_score_is_evaluate(problem: Problem, speed: float, S, z) -> None:
    """score's (K,) arrays equal the K single evaluations, constraint by constraint."""
    s = problem.score(speed, S, z)
    for k in range(len(S)):
        r = problem.evaluate(speed, S[k], z[k])
        for a, b in ((s.msr[k], r.msr), (s.energy[k], r.energy_J)):
            assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-12)
        assert bool(s.feasible[k]) == r.feasible
        assert r.feasible == (not r.infeasible_because())
        for n in problem.constraint_names:
            c = r.constraints[n]
            assert bool(s.ok[n][k]) == c.ok, (n, S[k], z[k])
            # a motion constraint is not judged (NaN) where there is no motion
            assert s.worst[n][k] == pytest.approx(c.worst, rel=1e-12, abs=1e-15, nan_ok=True)
            # The step is mirror-symmetric in time (every constraint's value is even in t),
            # so a worst value is reached at t and -t: round-off picks which is reported.
            # joint_position's worst is often reached at many samples (a joint at rest, as
            # the hip yaw at 0), and so is a worst of exactly 0 (SC: the ZMP held on the
            # region's edge): round-off picks among them, so those times are not compared.
            # (to 1e-12 s: the kernel's sample times differ from numpy's by round-off)
            if n != "joint_position" and abs(c.worst) > 1e-12:
                assert abs(s.time[n][k]) == pytest.approx(abs(c.time), abs=1e-12, nan_ok=True)
            assert s.margin[n][k] == pytest.approx(c.margin, rel=1e-12, abs=1e-15, nan_ok=True)
        assert r.constraints["geometry"].ok == bool(np.isfinite(r.q).all())


def _physical_problem() -> Problem:
    """The paper's robot under the physical model (its drives' limits among the verdicts)."""
    return Problem()


@pytest.mark.parametrize(
    "make", [lambda: None, _short_shank_problem, _physical_problem],
    ids=["paper", "short_shank", "physical"],
)  # fmt: skip
def test_score_and_evaluate_agree_over_the_search_box(paper_robot, make):
    """score (batched) and evaluate (one candidate) give the same MSR, verdicts, worst values,
    times and margins on a seeded random sample of the search box, with heights near both ends
    of the standing range (short steps there, so that both verdicts occur: a walking step
    reaches less far than standing, and its swing foot rises by C)."""
    from gaitplan.search.optimizer import default_bounds

    problem = make() or Problem(paper_robot, options=PAPER)
    rng = np.random.default_rng(20261216)
    b = default_bounds(problem)
    lo, hi = problem.com_height_range()
    S = np.concatenate([rng.uniform(*b.step_length, 12), rng.uniform(0.05, 0.12, 12)])
    z = np.concatenate(
        [
            rng.uniform(*b.com_height, 12),
            lo + rng.uniform(-0.02, 0.05, 6),
            hi + rng.uniform(-0.02, 0.005, 6),
        ]
    )
    _assert_score_is_evaluate(problem, 0.6, S, z)
    ok = problem.score(0.6, S, z).ok["geometry"]
    assert ok[12:18].any() and not ok[12:18].all() and ok[18:].any() and not ok[18:].all()


def test_a_short_shank_biped_gives_one_answer_below_its_reach():
    """The new user's case: thigh 0.45 m, shank 0.15 m at z_c 0.25-0.55 m. With the knee
    folded to its 150 deg limit the legs are at least sqrt(l_t^2 + l_s^2 + 2 l_t l_s cos 150deg)
    = 0.329 m long (plus the leg margin), so with the hips l_body + l_ankle = 0.25 m above the
    ankles no z_c below 0.585 m can stand: score and evaluate both say GC violated with no
    MSR, and evaluate returns that result instead of raising."""
    problem = _short_shank_problem()
    lo, hi = problem.com_height_range()
    m = problem.limits.leg_margin
    folded = math.sqrt(0.45**2 + 0.15**2 + 2 * 0.45 * 0.15 * math.cos(math.radians(150.0)))
    assert lo == pytest.approx(0.2 + 0.05 + folded + m * 0.6, abs=1e-12)
    assert hi == pytest.approx(0.2 + 0.05 + (1 - m) * 0.6, abs=1e-12)
    z = np.linspace(0.25, 0.55, 7)
    S = np.full(7, 0.3)
    s = problem.score(0.5, S, z)
    assert not s.ok["geometry"].any() and np.isnan(s.msr).all()
    for zk in z:
        r = problem.evaluate(0.5, 0.3, zk)
        assert (
            not r.feasible
            and r.infeasible_because() == ["geometry", "msr not finite"]
            and math.isnan(r.msr)
        )
    _assert_score_is_evaluate(problem, 0.5, S, z)


def test_the_shortest_reach_follows_the_knee_limit(paper_urdf):
    """A knee that bends forward to 2 rad at most reaches no closer than the law of cosines
    gives, |hip - ankle| = 2 l cos(1 rad) for two 0.3 m links, and com_height_range starts there."""
    import re

    from gaitplan.robot.biped import Robot

    urdf = re.sub(
        r'(<joint name="(left|right)_knee".*?upper=")[^"]+',
        r"\g<1>2.0",
        paper_urdf,
        flags=re.S,
    )
    robot = Robot.from_urdf(urdf)
    for leg in robot.legs.values():
        assert leg.min_length == pytest.approx(0.6 * math.cos(1.0), abs=1e-12)
    problem = Problem(robot, options=PAPER)
    lo, _ = problem.com_height_range()
    assert lo == pytest.approx(0.25 + 0.6 * math.cos(1.0) + 0.01 * 0.6, abs=1e-12)
    s = problem.score(0.4, [0.05, 0.05], [lo - 1e-3, lo + 0.05])
    assert list(s.ok["geometry"]) == [False, True]


def test_unreachable_candidate_is_reported_not_raised(problem):
    """A z_c the legs cannot reach gives GC violated and no MSR, not an exception."""
    r = problem.evaluate(0.4, 0.3, 0.9)
    assert not r.constraints["geometry"].ok
    assert not r.feasible
    assert math.isnan(r.msr)


def test_proposed_zmp_stays_in_azr(result):
    """The proposed pattern satisfies SC by construction."""
    assert result.constraints["zmp"].ok
    assert result.constraints["zmp"].worst <= 1e-12


def test_save_load_round_trip(tmp_path, result):
    """A saved result loads back with every array and field equal."""
    path = result.save(tmp_path / "r.npz")
    back = EvalResult.load(path)
    for name in ("t", "q", "qd", "tau", "com", "zmp", "joint_energy", "w_support"):
        np.testing.assert_array_equal(getattr(back, name), getattr(result, name))
    assert back.msr == result.msr
    assert back.options == result.options
    assert back.constraints == result.constraints
    assert back.joint_names == result.joint_names


def test_csv_is_lossless(tmp_path, result):
    """The CSV has the documented columns and reads back to the same numbers exactly."""
    path = result.to_csv(tmp_path / "r.csv")
    with open(path) as f:
        rows = list(csv.reader(f))
    header = rows[0]
    assert header[:17] == [
        "t", "com_x", "com_y", "com_z", "com_vx", "com_vy", "com_ax", "com_ay",
        "zmp_x", "zmp_y", "left_sole_x", "left_sole_y", "left_sole_z",
        "right_sole_x", "right_sole_y", "right_sole_z", "w_support",
    ]  # fmt: skip
    j = result.joint_names
    paper = 17 + 3 * 12
    assert header[paper - 12 : paper] == [f"tau_{n}" for n in j]
    assert header[paper : paper + 17] == [
        "base_x", "base_y", "base_z", "zmp_mb_x", "zmp_mb_y",
        "f_left_x", "f_left_y", "f_left_z", "m_left_x", "m_left_y", "m_left_z",
        "f_right_x", "f_right_y", "f_right_z", "m_right_x", "m_right_y", "m_right_z",
    ]  # fmt: skip
    assert header[paper + 17 :] == [f"{p}_{n}" for p in ("qdd", "i", "u") for n in j]
    assert np.isfinite(result.csv_table()).all()
    table = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(table, result.csv_table())
    assert table[0, 0] == pytest.approx(-result.period / 2)
    assert table[-1, 0] == pytest.approx(result.period / 2)


def test_bad_files_raise_result_file_error(tmp_path):
    """A missing or corrupt .npz raises ResultFileError naming the file."""
    with pytest.raises(ResultFileError, match=r"missing\.npz"):
        EvalResult.load(tmp_path / "missing.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ResultFileError, match=r"bad\.npz"):
        EvalResult.load(bad)


def test_bad_options_name_the_field(paper_robot):
    """Unknown option values raise ParameterError naming the option."""
    for field, value in [
        ("method", "walk"),
        ("force_convention", "x"),
        ("coefficients", "y"),
        ("kinematics", "z"),
    ]:
        with pytest.raises(ParameterError, match=field):
            ModelOptions(**{field: value})
    with pytest.raises(ParameterError, match="eta"):
        Problem(paper_robot, foot=FootParams(eta=1.5))


def test_evaluate_shortcut_equals_problem_evaluate(paper_robot):
    """gaitplan.evaluate(...) is Problem(...).evaluate(...) with the same options."""
    import gaitplan

    a = gaitplan.evaluate(
        0.5, 0.3, 0.6, robot=paper_robot, eta=0.3, force_convention="as_printed", model="paper"
    )
    opts = ModelOptions(force_convention="as_printed", model="paper")
    p = Problem(paper_robot, foot=FootParams(eta=0.3), options=opts)
    b = p.evaluate(0.5, 0.3, 0.6)
    assert a.msr == b.msr and a.eta == 0.3


def test_a_used_problem_pickles_for_worker_processes(problem):
    """A problem that has already evaluated (warm caches) pickles and scores identically."""
    import pickle

    r = problem.evaluate(0.4, 0.3, 0.65)
    clone = pickle.loads(pickle.dumps(problem))
    assert clone.evaluate(0.4, 0.3, 0.65).msr == r.msr
