"""`gaitplan export`: a walk of N steps at a controller rate (issue 12, item 6).

Checked against properties, not against the code's own numbers: a uniform strictly
increasing clock; continuity of positions and joint angles at every sample (step joins
included) within the distance the sampled speed covers in one period of the rate;
the mirror symmetry between a step and the next; q_full placing, by Pinocchio's own
forward kinematics, the soles and the trunk COM where the export says they are.
"""

import csv
import json

import numpy as np
import pinocchio as pin
import pytest

from gaitplan.cli import main
from gaitplan.export import controller_walk
from gaitplan.robot.biped import load_paper_robot
from gaitplan.scoring.problem import Problem

GAIT = ["--speed", "0.4", "--step-length", "0.3", "--com-height", "0.65"]
RATE = 500.0


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("exp") / "walk"
    assert main(["export", *GAIT, "--steps", "4", "--rate", str(RATE), "--out", str(out)]) == 0
    with np.load(out / "walk.npz") as z:
        arrays = {k: z[k] for k in z.files}
    return out, arrays


def test_the_clock_is_uniform_and_strictly_increasing(exported):
    _, a = exported
    t = a["t"]
    assert np.all(np.diff(t) > 0)
    np.testing.assert_allclose(np.diff(t), 1 / RATE, rtol=1e-9)
    period = 0.3 / 0.4
    assert t[0] == pytest.approx(-period / 2) and t[-1] == pytest.approx(-period / 2 + 4 * period)


def test_positions_and_joint_angles_are_continuous_everywhere(exported):
    """Between two controller samples nothing moves further than its largest sampled speed
    times 1/rate (plus the curvature term a dt^2 / 2): no jump at a step join, none elsewhere."""
    _, a = exported
    dt = 1 / RATE
    for pos, vel in (("com", "com_vel"), ("left_sole", "left_sole_vel"),
                     ("right_sole", "right_sole_vel"), ("q", "qd")):  # fmt: skip
        jump = np.abs(np.diff(a[pos], axis=0))
        speed = np.abs(a[vel]).max(axis=0)
        acc = np.abs(np.diff(a[vel], axis=0)).max(axis=0) / dt
        assert np.all(jump <= speed * dt + acc * dt**2 / 2 + 1e-12), pos
    joins = np.flatnonzero(np.diff(a["step"]))
    assert len(joins) == 3  # 4 steps


def test_each_step_mirrors_the_previous_one(exported):
    """Step k+1 is step k mirrored (y -> -y, legs swapped) and moved by S and T: the right
    leg's pitch joints then equal the left leg's, its roll and yaw the left's negated."""
    _, a = exported
    n = round(0.75 * RATE)  # samples per step
    i = np.arange(0, n)
    j = i + n
    sign = np.array([-1, -1, 1, 1, 1, -1])  # yaw, roll, pitch, knee, pitch, roll
    np.testing.assert_allclose(a["q"][j, 6:], sign * a["q"][i, :6], atol=1e-9)
    np.testing.assert_allclose(a["com"][j, 0], a["com"][i, 0] + 0.3, atol=1e-12)
    np.testing.assert_allclose(a["com"][j, 1], -a["com"][i, 1], atol=1e-12)
    np.testing.assert_allclose(a["left_sole"][j] * [1, -1, 1], a["right_sole"][i] + [0.3, 0, 0],
                               atol=1e-12)  # fmt: skip


def test_q_full_puts_the_soles_and_the_com_where_the_export_says(exported):
    """Pinocchio's forward kinematics of q_full (free-flyer root, Pinocchio's order)."""
    _, a = exported
    robot = load_paper_robot()
    model, data = robot.model, robot.model.createData()
    assert a["q_full"].shape[1] == model.nq
    for row in range(0, len(a["t"]), 97):
        q = a["q_full"][row]
        np.testing.assert_allclose(np.linalg.norm(q[3:7]), 1.0, atol=1e-12)
        pin.framesForwardKinematics(model, data, q)
        for side in ("left", "right"):
            fid = robot.legs[side].sole_frame
            np.testing.assert_allclose(data.oMf[fid].translation, a[f"{side}_sole"][row],
                                       atol=1e-7)  # fmt: skip
        np.testing.assert_allclose(data.oMf[robot.com_frame].translation, a["com"][row],
                                   atol=1e-9)  # fmt: skip


def test_the_csv_has_the_step_csvs_columns_and_the_npz_values(exported):
    out, a = exported
    with open(out / "walk.csv", newline="") as f:
        header = next(csv.reader(f))
    step = Problem().evaluate(0.4, 0.3, 0.65).csv_columns()
    # the step CSV's columns up to the physical model's (the export is the lumped model's)
    assert header == step[: step.index("base_x")]
    table = np.loadtxt(out / "walk.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(table[:, 0], a["t"])
    np.testing.assert_array_equal(table[:, header.index("q_left_knee")], a["q"][:, 3])
    meta = json.loads(str(a["meta"]))
    assert meta["q_full_names"][:1] == ["left_hip_yaw"] and meta["rate"] == RATE


def test_the_first_step_agrees_with_the_evaluated_step():
    """On step 0 the resampled walk passes through the evaluated step: at the controller
    sample nearest each evaluated sample, q agrees within qd times the time between them."""
    result = Problem().evaluate(0.4, 0.3, 0.65)
    walk = controller_walk(result, load_paper_robot(), n_steps=1, rate=2000.0)
    idx = np.searchsorted(walk.t, result.t).clip(0, len(walk.t) - 1)
    gap = np.abs(walk.t[idx] - result.t)[:, None]
    bound = np.abs(result.qd).max(axis=0) * gap + 1e-6
    assert np.all(np.abs(walk.q[idx] - result.q) <= bound)


def test_a_saved_result_exports_the_same_walk(tmp_path, exported):
    _, a = exported
    npz = tmp_path / "step.npz"
    assert main(["evaluate", *GAIT, "--save", str(npz)]) == 0
    out = tmp_path / "from_file"
    assert main(["export", str(npz), "--steps", "4", "--rate", str(RATE), "--out", str(out)]) == 0
    with np.load(out / "walk.npz") as z:
        np.testing.assert_array_equal(z["q_full"], a["q_full"])


def test_export_refuses_bad_input_in_one_line(tmp_path, capsys):
    npz = tmp_path / "step.npz"
    assert main(["evaluate", *GAIT, "--save", str(npz)]) == 0
    capsys.readouterr()
    for argv in (
        ["export", str(npz), "--speed", "1.0", "--out", str(tmp_path / "a")],
        ["export", "--speed", "0.4", "--out", str(tmp_path / "b")],
        ["export", *GAIT, "--out", str(npz / "sub")],  # inside a file
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("gaitplan export: error: ") and len(err.splitlines()) == 1
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
