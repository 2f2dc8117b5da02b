"""Loading a biped: legs found from the kinematic tree, and bad robot descriptions."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest

from gaitplan.exceptions import GaitplanError, RobotModelError
from gaitplan.robot.biped import Robot


def _rename(xml: str, mapping: dict[str, str]) -> str:
    for old, new in mapping.items():
        xml = re.sub(rf'"{re.escape(old)}"', f'"{new}"', xml)
    return xml


def test_paper_robot_legs(paper_robot, paper_params):
    """Each leg has six joints in trunk-to-foot order, distinct q/v indices, its sole frame,
    hip at (0, +-l_hip/2, -l_body), ankle l_ankle above the sole and length l_thigh + l_shank."""
    p = paper_params
    r = paper_robot
    assert r.mass == pytest.approx(p.mass)
    np.testing.assert_allclose(r.com_offset, 0.0, atol=1e-15)
    used_q = set()
    for name, sign in (("left", 1), ("right", -1)):
        leg = r.legs[name]
        assert leg.name == name
        assert leg.joint_names == tuple(
            f"{name}_{j}"
            for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
        )
        assert r.model.frames[leg.sole_frame].name == f"{name}_sole"
        assert len(set(leg.q_idx)) == 6 and not used_q & set(leg.q_idx)
        used_q |= set(leg.q_idx)
        for jn, qi, vi in zip(leg.joint_names, leg.q_idx, leg.v_idx, strict=True):
            j = r.model.getJointId(jn)
            assert (r.model.joints[j].idx_q, r.model.joints[j].idx_v) == (qi, vi)
        np.testing.assert_allclose(leg.hip, [0, sign * p.hip_width / 2, -p.body_offset], atol=1e-12)
        np.testing.assert_allclose(leg.ankle, [0, 0, p.ankle_offset], atol=1e-12)
        assert leg.length == pytest.approx(p.thigh + p.shank, rel=1e-12)
        assert leg.joint_names[leg.knee] == f"{name}_knee" and leg.knee_forward == 1.0
    assert r.joint_names == r.legs["left"].joint_names + r.legs["right"].joint_names


def test_legs_are_found_without_names(paper_urdf):
    """With every joint renamed to meaningless names and the sides swapped in the names, the
    legs are still the two 6-joint chains, and "left" is the one whose sole is at +y."""
    names = [m for m in re.findall(r'joint name="([^"]+)"', paper_urdf)]
    mapping = {n: f"j{i:02d}" for i, n in enumerate(reversed(names))}
    mapping.update({"left_sole": "foot_b_sole", "right_sole": "foot_a_sole"})
    robot = Robot.from_urdf(_rename(paper_urdf, mapping))
    left, right = robot.legs["left"], robot.legs["right"]
    assert left.sole_frame_name == "foot_b_sole" and right.sole_frame_name == "foot_a_sole"
    assert left.joint_names == tuple(
        mapping[f"left_{j}"]
        for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
    )
    assert left.hip[1] > 0 > right.hip[1]


def test_sole_frames_option_selects_the_feet(paper_urdf):
    """Without any frame named '*sole*', the feet are the ends of the two 6-joint chains and
    each sole is placed at the bottom centre of the foot box: l_ankle below the ankle, as in
    the paper. Passing the two foot frames uses them as the soles."""
    xml = _rename(paper_urdf, {"left_sole": "left_tip", "right_sole": "right_tip"})
    found = Robot.from_urdf(xml)
    for side in ("left", "right"):
        np.testing.assert_allclose(found.legs[side].ankle, [0, 0, 0.05], atol=1e-12)
    robot = Robot.from_urdf(xml, sole_frames=("right_tip", "left_tip"))
    assert robot.legs["left"].sole_frame_name == "left_tip"
    robot = Robot.from_urdf(xml, sole_frames={"left": "right_tip", "right": "left_tip"})
    assert robot.legs["left"].sole_frame_name == "right_tip"


def test_generic_humanoid_without_urdf():
    """A Pinocchio model built in code (the sample humanoid: hip x-y-z, knee y, ankle x-y) gives
    two legs of six joints each ending at the given frames, left at +y."""
    model = pin.buildSampleModelHumanoid()
    robot = Robot.from_model(
        model, "sample humanoid", sole_frames=("lleg_effector_body", "rleg_effector_body")
    )
    assert robot.legs["left"].joint_names[0].startswith("lleg")
    assert robot.legs["right"].joint_names[-1].startswith("rleg")
    assert robot.mass == pytest.approx(pin.computeTotalMass(model))


def test_missing_file(tmp_path):
    """A path that does not exist is a RobotModelError naming the file."""
    path = tmp_path / "nope.urdf"
    with pytest.raises(RobotModelError, match="no such file") as exc:
        Robot.from_urdf(path)
    assert str(path) in str(exc.value)


@pytest.mark.parametrize("text", ["<robot name='x'><link name='a'></robot>", "<robot", "<html/>"])
def test_unparseable_urdf(text, tmp_path):
    """Broken XML or a non-URDF document is a RobotModelError naming the file and saying it does
    not parse (never a bare XML or Pinocchio exception)."""
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(RobotModelError, match=r"parseable|not a URDF") as exc:
        Robot.from_urdf(path)
    assert str(path) in str(exc.value)


def test_leg_with_five_joints(paper_urdf):
    """A leg whose hip yaw is fixed has 5 revolute joints: the error says so and names the sole."""
    xml = paper_urdf.replace(
        '<joint name="left_hip_yaw" type="revolute">', '<joint name="left_hip_yaw" type="fixed">'
    )
    assert xml != paper_urdf
    with pytest.raises(RobotModelError, match="5 revolute joints") as exc:
        Robot.from_urdf(xml)
    assert "left_sole" in str(exc.value)


def test_negative_mass(paper_urdf):
    """A negative link mass is a RobotModelError naming the link and the mass."""
    xml = paper_urdf.replace('<mass value="60.0" />', '<mass value="-60.0" />')
    assert xml != paper_urdf
    with pytest.raises(RobotModelError, match=r"'trunk'.*-60"):
        Robot.from_urdf(xml)


def test_non_physical_inertia(paper_urdf):
    """An inertia with a negative principal moment is a RobotModelError naming the link."""
    xml = re.sub(r'ixx="[^"]+"', 'ixx="-1.0"', paper_urdf)
    with pytest.raises(RobotModelError, match=r"'trunk'.*positive definite"):
        Robot.from_urdf(xml)


def test_errors_are_gaitplan_errors_only(paper_urdf):
    """A missing parent link (which yourdfpy accepts) fails as RobotModelError, a GaitplanError."""
    xml = paper_urdf.replace('<parent link="left_thigh" />', '<parent link="no_such_link" />')
    assert xml != paper_urdf
    with pytest.raises(GaitplanError):
        Robot.from_urdf(xml)


def test_unknown_leg_name(paper_robot):
    """Asking for a leg that does not exist names the legs that do."""
    with pytest.raises(RobotModelError, match="left"):
        paper_robot.leg("middle")
