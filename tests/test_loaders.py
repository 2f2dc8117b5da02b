"""Robot files are checked before they are used (issue 12): TOML field types name the file and
the key, a TOML without a URDF is refused, URDF mimic joints in a leg and links with two
parents are refused with the joint or link named, and --robot takes a URDF file."""

from __future__ import annotations

import json
import re

import pytest

from gaitplan.cli import main
from gaitplan.exceptions import RobotModelError
from gaitplan.model.params import BipedParams
from gaitplan.robot.biped import Robot
from gaitplan.robot.descriptions import load_description, robot_description
from gaitplan.robot.urdf import paper_biped_urdf, write_urdf

GAIT = ["--speed", "0.4", "--step-length", "0.3", "--com-height", "0.65"]


@pytest.fixture
def urdf_file(tmp_path):
    return write_urdf(None, tmp_path / "paper_biped.urdf")


def _toml(tmp_path, body: str):
    path = tmp_path / "robot.toml"
    path.write_text(body, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("line", "key"),
    [
        ("motors = [1, 2]", "motors"),
        ("sole_frames = 5", "sole_frames"),
        ('sole_frames = ["a"]', "sole_frames"),
        ('sole_offsets = { left = ["0", "0", "0"], right = [0, 0, 0] }', "sole_offsets.left"),
        ("sole_offsets = 3", "sole_offsets"),
        ("name = 3", "name"),
        ("package_dirs = [1]", "package_dirs"),
        ("closed_form = 1", "closed_form"),
        ("[sole]\nlength = true", "sole.length"),
        ('[sole]\nwidth = "0.1"', "sole.width"),
        ('[motor]\nn = "100"', "motor.n"),
        ("[motor]\nR_a = true", "motor.R_a"),
        ('[motors.left_knee]\nK_t = "x"', "motors.left_knee.K_t"),
    ],
)
def test_a_wrong_typed_toml_field_names_the_file_and_the_key(tmp_path, urdf_file, line, key):
    path = _toml(tmp_path, f'urdf = "{urdf_file.name}"\n{line}\n')
    with pytest.raises(RobotModelError) as info:
        load_description(path)
    msg = str(info.value)
    assert msg.startswith(str(path)) and re.search(rf"\b{re.escape(key)} must be", msg), msg


def test_a_toml_without_a_urdf_is_refused_not_the_paper_robot(tmp_path):
    path = _toml(tmp_path, 'name = "mine"\n[sole]\nlength = 0.2\n')
    with pytest.raises(RobotModelError, match="no urdf"):
        load_description(path)


def test_a_sole_length_of_true_is_not_one_metre():
    from gaitplan.exceptions import ParameterError
    from gaitplan.robot.descriptions import RobotDescription

    with pytest.raises(ParameterError, match="sole_length"):
        RobotDescription(name="x", urdf="x.urdf", sole_length=True)


def test_a_well_typed_toml_still_loads(tmp_path, urdf_file):
    path = _toml(
        tmp_path,
        f'urdf = "{urdf_file.name}"\nsole_frames = {{ left = "left_sole", right = "right_sole" }}\n'
        "[sole]\nlength = 0.2\nwidth = 0.1\n[motor]\nn = 100\n[motors.left_knee]\nn = 160.0\n",
    )
    desc = load_description(path)
    assert desc.motors["left_knee"].n == 160.0 and desc.sole_length == 0.2
    assert desc.load().legs["left"].joint_names[3] == "left_knee"


def _with_extra(xml: str, extra: str) -> str:
    return xml.replace("</robot>", extra + "\n</robot>")


def test_a_link_with_two_parents_is_refused_with_the_link_named():
    xml = _with_extra(
        paper_biped_urdf(),
        '<joint name="second_parent" type="fixed"><parent link="trunk"/>'
        '<child link="left_foot"/></joint>',
    )
    with pytest.raises(RobotModelError, match=r"link 'left_foot' has two parents.*second_parent"):
        Robot.from_urdf(xml)


def test_a_mimic_of_a_missing_joint_is_refused_with_the_joint_named():
    xml = paper_biped_urdf().replace(
        '<joint name="left_knee" type="revolute">',
        '<joint name="left_knee" type="revolute"><mimic joint="no_such_joint"/>',
    )
    with pytest.raises(RobotModelError, match=r"'left_knee' mimics 'no_such_joint'"):
        Robot.from_urdf(xml)


def test_a_mimic_joint_in_a_leg_is_refused_with_the_joint_named():
    xml = paper_biped_urdf().replace(
        '<joint name="left_knee" type="revolute">',
        '<joint name="left_knee" type="revolute"><mimic joint="left_hip_pitch"/>',
    )
    with pytest.raises(RobotModelError, match=r"leg joint 'left_knee' is a mimic joint"):
        Robot.from_urdf(xml)


def test_a_mimic_joint_outside_the_legs_is_accepted():
    """A gripper's mimic finger (as on Talos) does not move the legs: the robot loads."""
    xml = _with_extra(
        paper_biped_urdf(),
        '<link name="finger"/><link name="finger2"/>'
        '<joint name="finger_joint" type="revolute"><parent link="trunk"/><child link="finger"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        '<joint name="finger2_joint" type="revolute"><parent link="trunk"/>'
        '<child link="finger2"/><axis xyz="0 0 1"/><mimic joint="finger_joint"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>',
    )
    assert len(Robot.from_urdf(xml).legs["left"].joint_names) == 6


def test_robot_option_takes_a_urdf_file_like_the_builtin(urdf_file, capsys):
    """--robot FILE.urdf: the legs and soles are found as for the paper's built-in robot, so
    the same gait scores the same."""
    assert main(["evaluate", *GAIT, "--json"]) == 0
    builtin = json.loads(capsys.readouterr().out)
    assert main(["evaluate", *GAIT, "--json", "--robot", str(urdf_file)]) == 0
    from_file = json.loads(capsys.readouterr().out)
    assert from_file["msr"] == pytest.approx(builtin["msr"], rel=1e-9)
    assert from_file["feasible"] == builtin["feasible"]


def test_a_urdf_without_sole_geometry_needs_the_sole_options(tmp_path, capsys):
    xml = re.sub(r"<visual.*?</visual>", "", paper_biped_urdf(), flags=re.S)
    path = tmp_path / "bare.urdf"
    path.write_text(xml, encoding="utf-8")
    assert main(["evaluate", *GAIT, "--robot", str(path)]) == 2
    err = capsys.readouterr().err
    assert "--sole-length and --sole-width" in err and len(err.strip().splitlines()) == 1
    argv = ["evaluate", *GAIT, "--robot", str(path), "--sole-length", "0.2", "--sole-width", "0.1"]
    assert main([*argv, "--json"]) == 0
    with_sole = json.loads(capsys.readouterr().out)
    assert main(["evaluate", *GAIT, "--json"]) == 0
    assert with_sole["msr"] == pytest.approx(json.loads(capsys.readouterr().out)["msr"], rel=1e-9)


def test_a_missing_urdf_file_is_named(tmp_path):
    with pytest.raises(RobotModelError, match="no such URDF file"):
        robot_description(tmp_path / "nope.urdf")


def test_urdf_variants_are_named_after_what_changed(tmp_path, capsys):
    assert 'name="paper_biped"' in paper_biped_urdf()
    variant = paper_biped_urdf(BipedParams(thigh=0.35, mass=50.0))
    assert 'name="paper_biped_thigh0.35_mass50"' in variant
    out = tmp_path / "v.urdf"
    assert main(["urdf", "--shank", "0.4", "-o", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    assert Robot.from_urdf(out).model.name == "paper_biped_shank0.4"
    assert main(["urdf", "--shank", "0.4", "--name", "mine", "-o", str(out)]) == 0
    assert Robot.from_urdf(out).model.name == "mine"
