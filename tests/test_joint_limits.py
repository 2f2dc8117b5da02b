"""URDF joint position limits: honoured by the IK and judged as ``joint_position`` under both
models (docs/model.md, "Joint position limits"); the generated URDF's human-like ranges.

The references are independent of the pipeline: the limits are read back from the URDF
text with ElementTree, the soles from Pinocchio's forward kinematics of the joint angles.
"""

from __future__ import annotations

import dataclasses
import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from gaitplan.cli import main
from gaitplan.robot.biped import Robot
from gaitplan.robot.kinematics import configuration
from gaitplan.robot.urdf import JOINT_RANGES, paper_biped_urdf
from gaitplan.scoring.fused import fused_inputs, numpy_pipeline
from gaitplan.scoring.options import ModelOptions
from gaitplan.scoring.problem import Problem

MODELS = ("paper", "physical")


def _with_ranges(urdf: str, ranges: dict[str, tuple[float, float]]) -> str:
    """The URDF with the position range of every joint whose name ends in a key replaced."""
    root = ET.fromstring(urdf)
    for joint in root.iter("joint"):
        for suffix, (lower, upper) in ranges.items():
            if joint.get("name", "").endswith(suffix):
                limit = joint.find("limit")
                limit.set("lower", repr(float(lower)))
                limit.set("upper", repr(float(upper)))
    return ET.tostring(root, encoding="unicode")


def _urdf_ranges(urdf: str, names) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of the joints ``names`` as the URDF text declares them."""
    by_name = {j.get("name"): j.find("limit") for j in ET.fromstring(urdf).iter("joint")}
    lower = np.array([float(by_name[n].get("lower")) for n in names])
    upper = np.array([float(by_name[n].get("upper")) for n in names])
    return lower, upper


def _sole_error(robot: Robot, result) -> float:
    """Largest distance [m] between each planned sole and where the result's joint angles
    put it (Pinocchio's forward kinematics, the trunk-COM frame on the planned COM)."""
    model, data = robot.model, robot.model.createData()
    legs = {name: result.q[:, [result.joint_names.index(j) for j in leg.joint_names]]
            for name, leg in robot.legs.items()}  # fmt: skip
    q = configuration(robot, result.com, legs)
    worst = 0.0
    for k in range(q.shape[0]):
        pin.forwardKinematics(model, data, q[k])
        pin.updateFramePlacements(model, data)
        for name, planned in (("left", result.left_sole), ("right", result.right_sole)):
            sole = data.oMf[robot.legs[name].sole_frame].translation
            worst = max(worst, float(np.linalg.norm(sole - planned[k])))
    return worst


@pytest.fixture(scope="module")
def knee_locked_urdf() -> str:
    """The paper's robot with both knees limited to [0, 0.01] rad."""
    return _with_ranges(paper_biped_urdf(), {"knee": (0.0, 0.01)})


@pytest.mark.parametrize("model", MODELS)
def test_a_knee_limited_to_a_hundredth_of_a_radian_allows_no_gait_that_bends_it(
    knee_locked_urdf, model
):
    """Knees limited to [0, 0.01] rad: over a grid reaching from deep crouch to straight legs,
    no feasible candidate bends a knee beyond 0.01 rad, under both models, and the candidates
    that would are infeasible (the knee's shortest reach, GC, and, where the IK ran, the
    limit by name); the leg margin kept at 0 so that some straight-legged gaits remain."""
    robot = Robot.from_urdf(knee_locked_urdf)
    problem = Problem(robot, options=ModelOptions(model=model))
    problem = problem.replace(limits=dataclasses.replace(problem.limits, leg_margin=0.0))
    _, upper = _urdf_ranges(knee_locked_urdf, problem.joint_names)
    knees = [i for i, n in enumerate(problem.joint_names) if n.endswith("knee")]
    lo, hi = problem.com_height_range()
    for z in (0.5, 0.7, 0.8, lo + 0.5 * (hi - lo), hi):
        r = problem.evaluate(0.4, 0.05, z)
        bend = np.nanmax(r.q[:, knees]) if np.isfinite(r.q).any() else math.nan
        if r.feasible:
            assert bend <= upper[knees].max() + 1e-9
        else:
            reasons = set(r.infeasible_because())
            assert reasons & {"geometry", "joint_position"}, reasons
    # z_c = 0.75 m needs knees bent by more than 0.5 rad (the generated robot's IK): the
    # knee-locked robot has no gait there, by score as by evaluate.
    free = Problem(Robot.from_urdf(paper_biped_urdf()), options=ModelOptions(model=model))
    assert free.evaluate(0.4, 0.1, 0.75).q[:, knees].max() > 0.5
    assert not problem.score(0.4, [0.1], [0.75]).feasible[0]


@pytest.mark.parametrize("model", MODELS)
def test_joint_position_binds_and_is_named_in_evaluate_text_and_json(tmp_path, capsys, model):
    """The generated robot at a low COM height: the swing ankle's dorsiflexion leaves its
    URDF range, so the gait is infeasible because of joint_position alone, under both
    models; the worst value is the largest excursion beyond the ranges the URDF text
    declares, computed here from the result's joint angles, and the pose still reaches its
    soles (the IK does not clamp)."""
    urdf = paper_biped_urdf()
    path = tmp_path / "biped.urdf"
    path.write_text(urdf)
    robot = Robot.from_urdf(str(path))
    problem = Problem(robot, options=ModelOptions(model=model))
    assert "joint_position" in problem.constraint_names
    r = problem.evaluate(0.4, 0.4, 0.55)
    # (the physical model's drives are over their limits there as well)
    only = ["joint_position"] if model == "paper" else r.infeasible_because()
    assert r.infeasible_because()[0] == "joint_position" and r.infeasible_because() == only
    lower, upper = _urdf_ranges(urdf, r.joint_names)
    excess = np.maximum(r.q - upper, lower - r.q).max()
    assert excess > 0.01
    assert r.constraints["joint_position"].worst == pytest.approx(excess, abs=1e-12)
    assert _sole_error(robot, r) < 1e-9

    argv = ["evaluate", "--robot", str(path), "--model", model, "--speed", "0.4",
            "--step-length", "0.4", "--com-height", "0.55"]  # fmt: skip
    assert main(argv) == 0
    text = capsys.readouterr().out
    line = next(x for x in text.splitlines() if x.strip().startswith("joint_position"))
    assert "QLIM" in line and "VIOLATED" in line and "rad" in line
    assert "INFEASIBLE: " + ", ".join(only) in text
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["infeasible_because"] == only
    assert out["constraints"]["joint_position"]["ok"] is False
    assert out["constraints"]["joint_position"]["worst"] == pytest.approx(excess, abs=1e-12)
    assert out["limits"]["joint_position"] == {
        "ok": False, "worst": pytest.approx(excess, abs=1e-12), "limit": 0.0, "enforced": True,
    }  # fmt: skip


def test_a_knee_that_bends_only_backward_gets_the_backward_branch():
    """Knees limited to [-2.6, 0] rad (they bend backward only): the IK takes the other
    branch, the gait is feasible with every knee angle <= 0, its soles are reached, and the
    closed form, the numerical IK and the per-sample Pinocchio path agree on its MSR."""
    free = {j: (-math.pi, math.pi) for j in JOINT_RANGES}  # only the knee limited
    urdf = _with_ranges(paper_biped_urdf(), {**free, "knee": (-2.6, 0.0)})
    robot = Robot.from_urdf(urdf)
    problem = Problem(robot, options=ModelOptions(model="paper"))
    r = problem.evaluate(0.4, 0.3, 0.75)
    knees = [i for i, n in enumerate(r.joint_names) if n.endswith("knee")]
    assert r.feasible and r.q[:, knees].max() <= 0.0 and r.q[:, knees].min() < -0.5
    assert _sole_error(robot, r) < 1e-9
    S, z = np.array([0.1, 0.3]), np.array([0.65, 0.75])
    fast = problem.score(0.4, S, z)
    reference = problem.with_options(kinematics="reference").score(0.4, S, z)
    numerical_robot = Robot.from_urdf(urdf)
    numerical_robot.allow_closed_form = False
    numerical = Problem(numerical_robot, options=ModelOptions(model="paper")).score(0.4, S, z)
    assert fast.feasible.all()
    np.testing.assert_allclose(reference.msr, fast.msr, rtol=1e-9)
    np.testing.assert_allclose(numerical.msr, fast.msr, rtol=1e-9)
    physical = Problem(robot)
    np.testing.assert_allclose(
        physical.score(0.4, S, z).msr,
        physical.with_options(kinematics="reference").score(0.4, S, z).msr,
        rtol=1e-9,
    )


def test_the_kernel_judges_joint_position_as_the_numpy_pipeline():
    """The compiled scorer's joint_position (worst, margin, verdict) and feasibility equal
    the numpy pipeline's to 1e-9 over the search box, on the generated robot (knee-forward
    only) and on one whose knees may bend both ways with tight ankles (where the kernel
    hands the knee-backward case to the numpy pipeline)."""
    both_ways = _with_ranges(paper_biped_urdf(), {"knee": (-2.6, 2.6), "ankle_pitch": (-0.3, 0.3)})
    for urdf in (paper_biped_urdf(), both_ways):
        problem = Problem(Robot.from_urdf(urdf), options=ModelOptions(model="paper"))
        assert fused_inputs(problem) is not None
        S, z = np.meshgrid(np.linspace(0.05, 0.7, 9), np.linspace(0.5, 0.84, 9))
        S, z = S.ravel(), z.ravel()
        for speed in (0.4, 1.5):
            fast = problem.score(speed, S, z)
            with numpy_pipeline():
                ref = problem.score(speed, S, z)
            np.testing.assert_array_equal(fast.feasible, ref.feasible)
            np.testing.assert_allclose(fast.msr, ref.msr, rtol=1e-9, equal_nan=True)
            for key in ("worst", "margin", "ok"):
                np.testing.assert_allclose(
                    getattr(fast, key)["joint_position"],
                    getattr(ref, key)["joint_position"],
                    rtol=0, atol=1e-9, equal_nan=True,
                )  # fmt: skip
            assert (~ref.ok["joint_position"]).any() and ref.ok["joint_position"].any()


def test_the_generated_urdf_declares_the_documented_ranges():
    """Every leg joint of the generated URDF has the range of JOINT_RANGES (the right leg's
    roll and yaw mirrored), inside (-pi, pi), and the knee folds to 150 degrees at most."""
    urdf = paper_biped_urdf()
    for side in ("left", "right"):
        for joint, (lower, upper) in JOINT_RANGES.items():
            lo, hi = _urdf_ranges(urdf, [f"{side}_{joint}"])
            if side == "right" and joint in ("hip_yaw", "hip_roll", "ankle_roll"):
                lower, upper = -upper, -lower
            assert (lo[0], hi[0]) == pytest.approx((lower, upper), abs=1e-15)
            assert -math.pi < lo[0] < hi[0] < math.pi
    assert JOINT_RANGES["knee"] == pytest.approx((0.0, math.radians(150.0)))


def test_the_search_finds_the_reach_top_when_the_box_bottom_is_cut():
    """With the knee folding to 150 degrees GC fails at the bottom of the paper's box (z_c
    below 0.41 m) as well as at its top: the bisection for the highest reachable z_c still
    finds the top edge (a margin that is negative, positive, then negative), so the paper
    model's optimum at 0.4 m/s sits on the reach, GC's margin within 5e-7 of 0 (a miscount
    of the reaching samples left it 1e-6 inside, with a higher MSR)."""
    from gaitplan.search.optimizer import _last_reaching, default_bounds, optimize

    x, reached = _last_reaching(
        lambda x, rows: np.minimum(x - 0.3, 0.8 - x), np.array([0.0]), np.array([1.0]), tol=1e-9
    )
    assert reached[0] and x[0] == pytest.approx(0.8, abs=1e-6) and x[0] <= 0.8
    problem = Problem(options=ModelOptions(model="paper"))
    assert default_bounds(problem).com_height == (0.35, 0.85)  # the paper's box is kept
    assert problem.com_height_range()[0] > 0.35
    opt = optimize(problem, 0.4)
    margin = problem.reach_margin(0.4, np.array([opt.step_length]), np.array([opt.com_height]))
    assert 0.0 <= margin[0] < 5e-7 and "geometry" in opt.binding


def test_legs_that_can_stand_nowhere_are_refused_naming_the_leg_margin(
    knee_locked_urdf, tmp_path, capsys
):
    """Knees locked to [0, 0.01] rad with the default leg margin: the legs can stand at no
    z_c, so evaluate and optimize refuse before any work with one line naming leg_margin
    and both reach figures (the shortest reach the knees allow is above the longest)."""
    path = tmp_path / "locked.urdf"
    path.write_text(knee_locked_urdf)
    gait = ["--robot", str(path), "--speed", "0.4"]
    for argv in (["evaluate", *gait, "--step-length", "0.1", "--com-height", "0.8"],
                 ["optimize", *gait]):  # fmt: skip
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "leg_margin = 0.01 is invalid" in err, err
        assert "Traceback" not in err
    problem = Problem(Robot.from_urdf(knee_locked_urdf))
    shortest, longest = problem.leg_reach()
    assert shortest > longest
