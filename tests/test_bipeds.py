"""Other URDF bipeds (issue 7): Talos, Romeo, G1 and iCub from example-robot-data.

Each robot is loaded once per module. The gaits are chosen from each robot's own
derived COM height range and leg length, so no number below comes from the code
under test.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from gaitplan.exceptions import RobotModelError
from gaitplan.robot.biped import Robot
from gaitplan.robot.descriptions import builtin_robots, example_robot_data_dir, load_description
from gaitplan.robot.kinematics import configuration, leg_motion
from gaitplan.scoring.options import ModelOptions
from gaitplan.scoring.problem import Problem
from gaitplan.search.optimizer import Bounds, optimize

pytest.importorskip("pinocchio")
BIPEDS = ("talos", "romeo", "g1", "icub")
#: How each maker names its left leg's joints: an independent check of the sides.
LEFT_MARK = {"talos": "left", "romeo": "L", "g1": "left", "icub": "l_"}
ROBOTS_DIR = Path(__file__).resolve().parent.parent / "robots"
#: The paper's model.
PAPER = ModelOptions(model="paper")


@pytest.fixture(scope="module")
def problems() -> dict[str, Problem]:
    """The four robots' problems (built-in descriptions) under the paper's model (these
    tests check its section 7: the trunk COM on the planned COM, massless-leg torques)."""
    return {name: builtin_robots()[name].problem(options=PAPER) for name in BIPEDS}


def _walk_gait(problem: Problem) -> tuple[float, float, float]:
    """(V, S, z_c): 0.5 m/s, S a third of the leg, z_c three quarters up the reachable range."""
    lo, hi = problem.com_height_range()
    leg = min(leg.length for leg in problem.robot.legs.values())
    return 0.5, leg / 3, lo + 0.75 * (hi - lo)


@pytest.fixture(scope="module")
def walks(problems):
    """One evaluated step of each robot (its reference walk)."""
    return {name: p.evaluate(*_walk_gait(p)) for name, p in problems.items()}


@pytest.mark.parametrize("name", BIPEDS)
def test_legs_are_found_and_sided(problems, name):
    """Two legs of six joints each, disjoint; the leg whose sole is at +y of the walking axes
    (the soles' axes, so iCub's backwards root frame does not swap them) is the one its maker
    calls left."""
    robot = problems[name].robot
    left, right = robot.legs["left"], robot.legs["right"]
    assert len(left.joint_ids) == len(right.joint_ids) == 6
    assert not set(left.joint_ids) & set(right.joint_ids)
    assert left.sole[1] > 0 > right.sole[1]
    assert all(LEFT_MARK[name] in j for j in left.joint_names)
    assert not any(LEFT_MARK[name] in j for j in right.joint_names)
    assert problems[name].step_width == pytest.approx(left.sole[1] - right.sole[1])


@pytest.mark.parametrize("name", BIPEDS)
def test_ik_round_trip_on_a_walk(problems, walks, name):
    """Forward kinematics (Pinocchio) of the walk's joint angles puts each sole frame at its
    planned position, flat, to 1e-9 m, with the trunk-COM frame on the planned COM."""
    problem, res = problems[name], walks[name]
    robot = problem.robot
    assert res.constraints["geometry"].ok
    leg_q = {
        side: res.q[:, [problem.joint_names.index(j) for j in robot.legs[side].joint_names]]
        for side in ("left", "right")
    }
    q = configuration(robot, res.com, leg_q)
    data = robot.model.createData()
    for k in range(0, len(res.t), 3):
        pin.framesForwardKinematics(robot.model, data, q[k])
        np.testing.assert_allclose(data.oMf[robot.com_frame].translation, res.com[k], atol=1e-9)
        for side, target in (("left", res.left_sole), ("right", res.right_sole)):
            T = data.oMf[robot.legs[side].sole_frame]
            np.testing.assert_allclose(T.translation, target[k], atol=1e-9)
            np.testing.assert_allclose(T.rotation, np.eye(3), atol=1e-9)


@pytest.mark.parametrize("name", BIPEDS)
def test_power_balance(walks, name):
    """Massless legs: the joints' mechanical power sum tau . qdot equals the power F . v_com
    delivered to the trunk at every sample (the support sole is still; the swing leg
    carries no force in SSP; both soles are still in DSP)."""
    res = walks[name]
    p_joints = np.einsum("nj,nj->n", res.tau, res.qd)
    p_com = np.einsum("ni,ni->n", res.force, res.com_vel)
    scale = np.linalg.norm(res.force, axis=1) * np.linalg.norm(res.com_vel, axis=1) + 1.0
    np.testing.assert_allclose(p_joints / scale, p_com / scale, atol=1e-9)


@pytest.mark.parametrize("name", BIPEDS)
def test_numerical_path_matches_reference(problems, walks, name):
    """The vectorised numerical leg path and the per-sample Pinocchio reference solve the
    same IK: joint angles, speeds and torques agree to 1e-9 (relative to their size)."""
    robot, res = problems[name].robot, walks[name]
    sl = slice(0, None, 4)
    w = res.w_support[sl, None]
    for side, sole, vel, share in (
        ("left", res.left_sole, res.left_sole_vel, w),
        ("right", res.right_sole, res.right_sole_vel, 1.0 - w),
    ):
        args = (robot, side, res.com[sl], res.com_vel[sl], sole[sl], vel[sl], share * res.force[sl])
        a = leg_motion(*args, method="numerical", t=res.t[sl])
        b = leg_motion(*args, method="reference", t=res.t[sl])
        for field in ("q", "qd", "tau"):
            x, y = getattr(a, field), getattr(b, field)
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-9 * max(1.0, np.abs(y).max()))


@pytest.mark.parametrize("name", BIPEDS)
def test_optimize_at_half_a_metre_per_second(problems, name):
    """optimize at 0.5 m/s finds a feasible optimum inside the derived z_c range, at which
    every constraint holds. Search box: S up to 1.2 leg lengths, z_c from the top of the range
    down by 40 % of the leg (lower, the knee would fold the ankle onto the hip)."""
    problem = problems[name]
    lo, hi = problem.com_height_range()
    leg = min(leg.length for leg in problem.robot.legs.values())
    bounds = Bounds((0.05, 1.2 * leg), (max(lo, hi - 0.4 * leg), hi))
    opt = optimize(problem, 0.5, bounds=bounds, grid_shape=(8, 6))
    assert opt.feasible, opt.message
    assert lo < opt.com_height <= hi
    assert opt.result is not None and opt.result.feasible
    assert np.isfinite(opt.msr) and opt.msr > 0


def test_paper_robot_through_the_generic_path(tmp_path, paper_robot):
    """The paper's robot from its URDF file and a TOML description, forced onto the
    numerical leg path, scores the same MSR as the built-in robot on its closed form
    (to 1e-9 relative)."""
    toml = tmp_path / "paper.toml"
    toml.write_text(
        f'urdf = "{ROBOTS_DIR / "paper_biped.urdf"}"\nclosed_form = false\n'
        "[sole]\nlength = 0.2\nwidth = 0.1\n"
    )
    desc = load_description(toml)
    generic = desc.problem(options=PAPER)
    assert not generic.robot.allow_closed_form
    builtin = Problem(paper_robot, options=PAPER)
    S, z = np.array([0.2, 0.35, 0.5]), np.array([0.55, 0.6, 0.65])
    a, b = generic.score(0.8, S, z), builtin.score(0.8, S, z)
    assert np.isfinite(b.msr).all()
    np.testing.assert_allclose(a.msr, b.msr, rtol=1e-9)
    assert load_description(ROBOTS_DIR / "paper.toml").problem().step_width == 0.12


def _erd(rel: str) -> Path:
    return example_robot_data_dir() / "example-robot-data" / "robots" / rel


def test_bolt_is_refused():
    """Bolt's legs are three joints to a point foot: the error says a leg needs six
    revolute joints and names Bolt's chains."""
    with pytest.raises(RobotModelError, match=r"6 revolute joints") as err:
        Robot.from_urdf(_erd("bolt_description/robots/bolt.urdf"))
    assert "3 joints" in str(err.value) or "3 revolute" in str(err.value)


def _drop_side(xml: str, side: str) -> str:
    for tag in ("link", "joint"):
        xml = re.sub(rf'<{tag} name="{side}_[^"]*"\s*/>', "", xml)
        xml = re.sub(rf'<{tag} name="{side}_[^"]*".*?</{tag}>', "", xml, flags=re.S)
    return xml


def test_one_legged_robot_is_refused(paper_urdf):
    """A URDF with one leg: the error says two legs are expected and one was found."""
    xml = _drop_side(paper_urdf, "right")
    assert "right_" not in xml
    with pytest.raises(RobotModelError, match="found 1"):
        Robot.from_urdf(xml)


def test_broken_joint_is_named(paper_urdf):
    """A joint whose parent link does not exist: the error names the joint and the link."""
    xml = re.sub(r'<parent link="left_thigh"\s*/>', '<parent link="left_thigh_x"/>', paper_urdf)
    assert xml != paper_urdf
    with pytest.raises(RobotModelError, match=r"joint '.*'.*'left_thigh_x'"):
        Robot.from_urdf(xml)


def test_legs_without_a_shared_trunk_are_refused(paper_urdf):
    """A right leg hanging from the left leg's first link (no trunk both legs share).

    The error names the leg and lists the joints it found between the root and the sole.
    """
    xml = re.sub(
        r'(<joint name="right_hip_yaw".*?<parent link=")trunk(")',
        r"\1left_hip_yaw_link\2",
        paper_urdf,
        flags=re.S,
    )
    assert xml != paper_urdf
    with pytest.raises(RobotModelError, match=r"right_sole.*7 revolute joints"):
        Robot.from_urdf(xml)


def test_sole_that_cannot_be_found_names_the_option(paper_urdf):
    """No frame named like a sole and feet without geometry: the error names sole_frames=."""
    xml = re.sub(r"<(visual|collision)\b.*?</\1>", "", paper_urdf, flags=re.S)
    xml = xml.replace("_sole", "_tip")
    with pytest.raises(RobotModelError, match="sole_frames="):
        Robot.from_urdf(xml)


def test_g1_sole_at_the_lowest_contact_point():
    """G1's sole frames are placed where its feet touch the ground: at the bottom of the
    ankle-roll links' contact spheres (centre height minus radius, read from the URDF text),
    centred between them, aligned with the trunk."""
    path = _erd("g1_description/urdf/g1_29dof_rev_1_0.urdf")
    text = path.read_text()
    link = re.search(r'<link name="left_ankle_roll_link">.*?</link>', text, flags=re.S).group(0)
    spheres = re.findall(
        r'<origin xyz="([^"]+)"[^>]*/>\s*<geometry>\s*<sphere radius="([^"]+)"', link
    )
    centres = np.array([[float(v) for v in xyz.split()] for xyz, _ in spheres])
    radius = float(spheres[0][1])
    robot = builtin_robots()["g1"].load()
    leg = robot.legs["left"]
    sole = robot.model.frames[leg.sole_frame]
    ankle = robot.model.getFrameId("left_ankle_roll_link")
    assert sole.parentJoint == robot.model.frames[ankle].parentJoint
    T = robot.model.frames[ankle].placement.actInv(sole.placement)  # sole in the link frame
    expected = [(centres[:, 0].min() + centres[:, 0].max()) / 2, centres[:, 1].mean(), 0]
    expected[2] = centres[:, 2].min() - radius
    np.testing.assert_allclose(T.translation, expected, atol=1e-12)
    np.testing.assert_allclose(T.rotation, np.eye(3), atol=1e-12)
    assert robot.footprint[0] == pytest.approx(np.ptp(centres[:, 0]))
