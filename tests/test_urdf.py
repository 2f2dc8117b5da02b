"""The generated URDF of the paper's biped, its committed copy and the ``urdf`` CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from gaitplan.cli import main
from gaitplan.model.params import BipedParams
from gaitplan.robot.biped import Robot
from gaitplan.robot.urdf import paper_biped_urdf, write_urdf

REPO = Path(__file__).resolve().parent.parent
COMMITTED = REPO / "robots" / "paper_biped.urdf"
AXES = {"yaw": [0, 0, 1], "roll": [1, 0, 0], "pitch": [0, 1, 0], "knee": [0, 1, 0]}


def _model(xml: str) -> pin.Model:
    return pin.buildModelFromXML(xml, pin.JointModelFreeFlyer())


def test_committed_urdf_equals_generator(paper_urdf):
    """robots/paper_biped.urdf is exactly what the generator gives for table 1 (regenerate with
    ``gaitplan urdf -o robots/paper_biped.urdf`` after changing the generator)."""
    assert COMMITTED.read_text(encoding="utf-8") == paper_urdf


def test_urdf_loads_with_12_revolute_joints_and_60_kg(paper_urdf):
    """Pinocchio loads the URDF: 12 revolute 1-DOF joints below the free flyer, total mass 60 kg
    (table 1: all mass lumped in the trunk)."""
    model = _model(paper_urdf)
    kinds = [model.joints[j].shortname() for j in range(2, model.njoints)]
    assert len(kinds) == 12
    assert all(k in ("JointModelRX", "JointModelRY", "JointModelRZ") for k in kinds)
    assert model.nq == 7 + 12 and model.nv == 6 + 12
    assert pin.computeTotalMass(model) == pytest.approx(60.0, rel=1e-12)


def test_com_is_at_trunk_com_frame_and_soles_exist(paper_urdf, paper_params):
    """In any configuration the whole-body COM is the ``trunk_com`` frame origin (massless legs),
    and both sole frames exist, at the sole centre l_body + l_thigh + l_shank + l_ankle below the
    trunk COM and +-l_hip/2 to the side when the legs are straight."""
    p = paper_params
    model = _model(paper_urdf)
    data = model.createData()
    rng = np.random.default_rng(1)
    for q in [pin.neutral(model), pin.randomConfiguration(model, -np.ones(19), np.ones(19))]:
        q = q.copy()
        q[:7] = pin.SE3ToXYZQUAT(pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3)))
        pin.framesForwardKinematics(model, data, q)
        com = pin.centerOfMass(model, data, q)
        np.testing.assert_allclose(
            com, data.oMf[model.getFrameId("trunk_com")].translation, atol=1e-12
        )
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    drop = p.body_offset + p.thigh + p.shank + p.ankle_offset
    for side, sign in (("left", 1), ("right", -1)):
        assert model.existFrame(f"{side}_sole")
        sole = data.oMf[model.getFrameId(f"{side}_sole")]
        np.testing.assert_allclose(sole.translation, [0, sign * p.hip_width / 2, -drop], atol=1e-12)
        np.testing.assert_allclose(sole.rotation, np.eye(3), atol=1e-12)


def test_joint_order_and_axes_follow_model_md(paper_urdf):
    """Each leg, trunk to foot: hip yaw (z), hip roll (x), hip pitch (y), knee (y), ankle pitch
    (y), ankle roll (x) (MODEL.md section 1); yourdfpy and Pinocchio list the same actuated
    joints in the same order."""
    urdf = yourdfpy.URDF.load(
        __import__("io").StringIO(paper_urdf), build_scene_graph=False, load_meshes=False
    )
    model = _model(paper_urdf)
    pin_names = [model.names[j] for j in range(2, model.njoints)]
    assert list(urdf.actuated_joint_names) == pin_names
    expected = []
    for side in ("left", "right"):
        for name, axis in (
            ("hip_yaw", "yaw"),
            ("hip_roll", "roll"),
            ("hip_pitch", "pitch"),
            ("knee", "knee"),
            ("ankle_pitch", "pitch"),
            ("ankle_roll", "roll"),
        ):
            expected.append((f"{side}_{name}", AXES[axis]))
    assert pin_names == [n for n, _ in expected]
    for name, axis in expected:
        np.testing.assert_array_equal(urdf.joint_map[name].axis, axis)
        limit = urdf.joint_map[name].limit  # a human-like range (tests/test_joint_limits.py)
        assert -np.pi < limit.lower < limit.upper < np.pi


def test_variant_lengths_reach_the_model(tmp_path):
    """A variant's lengths and mass appear in the loaded robot: leg length = thigh + shank,
    hip at (0, +-l_hip/2, -l_body), ankle l_ankle above the sole, total mass m."""
    p = BipedParams(
        thigh=0.35, shank=0.28, body_offset=0.15, ankle_offset=0.07, hip_width=0.2, mass=45.0
    )
    path = write_urdf(p, tmp_path / "variant.urdf")
    robot = Robot.from_urdf(path)
    assert robot.mass == pytest.approx(45.0)
    for name, sign in (("left", 1), ("right", -1)):
        leg = robot.legs[name]
        assert leg.length == pytest.approx(0.63)
        np.testing.assert_allclose(leg.hip, [0, sign * 0.1, -0.15], atol=1e-12)
        np.testing.assert_allclose(leg.ankle, [0, 0, 0.07], atol=1e-12)


def test_write_urdf_is_atomic_and_leaves_no_temp_file(tmp_path):
    """write_urdf replaces the target in one rename: afterwards the folder holds only the target."""
    target = tmp_path / "robot.urdf"
    target.write_text("old")
    write_urdf(None, target)
    assert [f.name for f in tmp_path.iterdir()] == ["robot.urdf"]
    assert target.read_text() == paper_biped_urdf()


def test_cli_urdf_writes_a_loadable_variant(tmp_path):
    """``gaitplan urdf --thigh 0.35 --mass 50 -o FILE`` exits 0 and writes a URDF that loads with
    a 0.65 m leg and 50 kg."""
    out = tmp_path / "my.urdf"
    assert main(["urdf", "--thigh", "0.35", "--mass", "50", "-o", str(out)]) == 0
    robot = Robot.from_urdf(out)
    assert robot.mass == pytest.approx(50.0)
    assert robot.legs["left"].length == pytest.approx(0.65)


def test_cli_urdf_without_output_prints_the_urdf(capsys):
    """Without -o the URDF goes to stdout, identical to the generator's."""
    assert main(["urdf"]) == 0
    assert capsys.readouterr().out == paper_biped_urdf()


@pytest.mark.parametrize(
    "argv", [["urdf", "--thigh", "-0.3"], ["urdf", "--mass", "nan"], ["urdf", "--shank", "abc"]]
)
def test_cli_rejects_bad_values_before_work(argv, capsys, tmp_path):
    """A non-positive, non-finite or non-numeric length/mass stops argparse with exit 2, naming the
    option, and writes nothing."""
    with pytest.raises(SystemExit) as exc:
        main([*argv, "-o", str(tmp_path / "x.urdf")])
    assert exc.value.code == 2
    assert argv[1] in capsys.readouterr().err
    assert not (tmp_path / "x.urdf").exists()


def test_cli_reports_gaitplan_errors_in_one_line(tmp_path, capsys):
    """An unwritable output: one line 'gaitplan urdf: error: ...' on stderr, exit 2."""
    bad = tmp_path / "missing_dir" / "x.urdf"
    assert main(["urdf", "-o", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gaitplan urdf: error: ") and str(bad) in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_shipped_paper_urdf_is_what_the_generator_writes():
    """The default robot loads from gaitplan/data/paper_biped.urdf (no URDF writer imported);
    that file, and the copy users see in robots/, must be byte for byte what
    paper_biped_urdf() writes now. If this fails, the generator changed: rewrite both with
    ``gaitplan urdf -o gaitplan/data/paper_biped.urdf`` and ``-o robots/paper_biped.urdf``."""
    from gaitplan.robot.biped import PAPER_URDF_FILE

    robots_copy = Path(__file__).resolve().parents[1] / "robots" / "paper_biped.urdf"
    for shipped in (PAPER_URDF_FILE, robots_copy):
        assert shipped.read_text(encoding="utf-8") == paper_biped_urdf(), (
            f"stale {shipped}: rewrite it with `gaitplan urdf -o` that path"
        )


def test_loading_and_scoring_the_paper_robot_imports_no_urdf_writer_scipy_or_matplotlib():
    """A fresh interpreter that imports gaitplan and the CLI and loads the paper robot has not
    imported yourdfpy, trimesh, SciPy or matplotlib; scoring a candidate then imports neither
    the URDF writer nor matplotlib (numba's JIT, where it runs, brings SciPy itself)."""
    import subprocess
    import sys

    code = (
        "import sys, gaitplan, gaitplan.cli\n"
        "from gaitplan.scoring.problem import Problem\n"
        "problem = Problem()\n"
        "heavy = ('yourdfpy', 'trimesh', 'scipy', 'matplotlib')\n"
        "print(' '.join(m for m in heavy if m in sys.modules))\n"
        "problem.score(0.4, [0.3], [0.65])\n"
        "print(' '.join(m for m in heavy[:2] + heavy[3:] if m in sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.split("\n")[:2] == ["", ""]
