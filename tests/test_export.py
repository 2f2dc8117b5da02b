"""`gaitplan export`: a walk of N steps at a controller rate (issue 12, item 6), under both
models.

Checked against properties, not against the code's own numbers: a uniform strictly
increasing clock; continuity of positions and joint angles at every sample (step joins
included) within the distance the sampled speed covers in one period of the rate, and of
torques, wrenches and currents across the step joins (mid double support, where nothing
jumps); the mirror symmetry between a step and the next; q_full placing, by Pinocchio's own
forward kinematics and centre of mass, the soles and the COM where the export says they
are; the ground forces carrying the whole robot (Newton); the CSV's header that of
``evaluate --csv``.
"""

import csv
import json

import numpy as np
import pinocchio as pin
import pytest

from gaitplan.cli import main
from gaitplan.export import controller_walk
from gaitplan.robot.biped import Robot, load_paper_robot
from gaitplan.robot.urdf import paper_biped_urdf
from gaitplan.scoring.options import ModelOptions
from gaitplan.scoring.problem import Problem

GAIT = ["--speed", "0.4", "--step-length", "0.3", "--com-height", "0.65"]
RATE = 500.0
MODELS = ("physical", "paper")


def _load(folder):
    with np.load(folder / "walk.npz") as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(scope="module", params=MODELS)
def exported(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(f"exp_{request.param}") / "walk"
    argv = ["export", *GAIT, "--model", request.param, "--steps", "4", "--rate", str(RATE),
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    return out, _load(out)


@pytest.fixture(scope="module")
def legs_with_mass():
    """The paper's robot with Winter's leg segments under the physical model, and a walk."""
    robot = Robot.from_urdf(paper_biped_urdf(anthropometric=True))
    problem = Problem(robot=robot, options=ModelOptions(model="physical"))
    result = problem.evaluate(0.4, 0.3, 0.65)
    return problem, controller_walk(result, problem, n_steps=3, rate=400.0)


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


def test_torques_wrenches_and_currents_do_not_jump_where_steps_join(exported):
    """A step ends in mid double support, where the model has no boundary: across each join
    the torques, the ground wrenches and the motor currents change by no more than twice the
    larger of the changes just before and just after (a mirroring slip would jump)."""
    _, a = exported
    joins = np.flatnonzero(np.diff(a["step"]))
    for name in ("tau", "wrench_left", "wrench_right", "current", "qd", "qdd"):
        d = np.abs(np.diff(a[name], axis=0))
        for i in joins:
            around = np.maximum(d[i - 1], d[i + 1])
            assert np.all(d[i] <= 2.0 * around + 1e-9), (name, i)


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
    """Pinocchio's forward kinematics of q_full (free-flyer root, Pinocchio's order), and its
    centre of mass (pin.centerOfMass) on the CSV's COM to 1e-9 m."""
    out, a = exported
    table = np.loadtxt(out / "walk.csv", delimiter=",", skiprows=1)
    with open(out / "walk.csv", newline="") as f:
        header = next(csv.reader(f))
    csv_com = table[:, [header.index(c) for c in ("com_x", "com_y", "com_z")]]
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
        np.testing.assert_allclose(pin.centerOfMass(model, data, q), csv_com[row], atol=1e-9)


def test_legs_with_mass_the_whole_body_com_of_q_full_is_the_planned_com(legs_with_mass):
    """With massive legs (the anthropometric paper robot, physical model) the trunk is placed
    so that Pinocchio's whole-body COM of every q_full row is the walk's COM to 1e-9 m, and
    the soles are where the walk says."""
    problem, walk = legs_with_mass
    robot = problem.robot
    model, data = robot.model, robot.model.createData()
    for row in range(len(walk.t)):
        q = walk.q_full[row]
        np.testing.assert_allclose(pin.centerOfMass(model, data, q), walk.com[row], atol=1e-9)
    for row in range(0, len(walk.t), 37):
        pin.framesForwardKinematics(model, data, walk.q_full[row])
        for side in ("left", "right"):
            fid = robot.legs[side].sole_frame
            np.testing.assert_allclose(data.oMf[fid].translation,
                                       getattr(walk, f"{side}_sole")[row], atol=1e-7)  # fmt: skip


def test_legs_with_mass_the_ground_carries_the_whole_robot(legs_with_mass):
    """Newton on the whole robot: the two ground forces add up to m (c'' + g), c the
    whole-body COM, at every sample of every step (the wrenches are solved in world axes,
    the left foot's share whichever foot is the left one); each foot's vertical force is
    >= 0 and the foot in the air carries nothing."""
    problem, walk = legs_with_mass
    m = problem.robot.mass
    total = walk.wrench_left[:, :3] + walk.wrench_right[:, :3]
    expected = m * (walk.com_acc + np.array([0.0, 0.0, problem.gravity]))
    np.testing.assert_allclose(total, expected, atol=1e-8 * m * problem.gravity)
    for side, share in (("left", walk.w_support), ("right", 1.0 - walk.w_support)):
        f = getattr(walk, f"wrench_{side}")
        assert np.all(f[:, 2] >= -1e-9)
        assert np.all(np.abs(f[share == 0.0]) <= 1e-9)


def test_legs_with_mass_joint_speeds_are_the_rate_of_the_joint_angles(legs_with_mass):
    """qd is the time derivative of q on the controller grid (central differences, error
    bounded by dt times the largest qdd), at step joins too."""
    _, walk = legs_with_mass
    dt = 1 / walk.rate
    fd = (walk.q[2:] - walk.q[:-2]) / (2 * dt)
    bound = dt * np.abs(walk.qdd).max(axis=0) + 1e-9
    assert np.all(np.abs(fd - walk.qd[1:-1]) <= bound)


def test_the_csv_has_the_columns_of_evaluate_csv_and_the_npz_values(exported, tmp_path):
    """walk.csv's header is exactly that of ``evaluate --csv`` under the same model (the
    physical columns included); its columns hold the .npz's arrays."""
    out, a = exported
    meta = json.loads(str(a["meta"]))
    step_csv = tmp_path / "step.csv"
    assert main(["evaluate", *GAIT, "--model", meta["model"], "--csv", str(step_csv)]) == 0
    with open(step_csv, newline="") as f:
        step_header = next(csv.reader(f))
    with open(out / "walk.csv", newline="") as f:
        header = next(csv.reader(f))
    assert header == step_header
    table = np.loadtxt(out / "walk.csv", delimiter=",", skiprows=1)
    assert np.isfinite(table).all()
    np.testing.assert_array_equal(table[:, 0], a["t"])
    np.testing.assert_array_equal(table[:, header.index("q_left_knee")], a["q"][:, 3])
    np.testing.assert_array_equal(table[:, header.index("f_right_z")], a["wrench_right"][:, 2])
    np.testing.assert_array_equal(table[:, header.index("i_left_knee")], a["current"][:, 3])
    assert meta["q_full_names"][:1] == ["left_hip_yaw"] and meta["rate"] == RATE


@pytest.mark.parametrize("model", MODELS)
def test_the_first_step_agrees_with_the_evaluated_step(model):
    """On step 0 the resampled walk passes through the evaluated step: at the controller
    sample nearest each evaluated sample, q agrees within qd times the time between them."""
    problem = Problem(options=ModelOptions(model=model))
    result = problem.evaluate(0.4, 0.3, 0.65)
    walk = controller_walk(result, problem, n_steps=1, rate=2000.0)
    idx = np.searchsorted(walk.t, result.t).clip(0, len(walk.t) - 1)
    gap = np.abs(walk.t[idx] - result.t)[:, None]
    bound = np.abs(result.qd).max(axis=0) * gap + 1e-6
    assert np.all(np.abs(walk.q[idx] - result.q) <= bound)


def test_a_saved_result_exports_the_same_walk(tmp_path, exported):
    """A saved result is exported under the problem its settings record: the same walk."""
    _, a = exported
    model = json.loads(str(a["meta"]))["model"]
    npz = tmp_path / "step.npz"
    assert main(["evaluate", *GAIT, "--model", model, "--save", str(npz)]) == 0
    out = tmp_path / "from_file"
    assert main(["export", str(npz), "--steps", "4", "--rate", str(RATE), "--out", str(out)]) == 0
    with np.load(out / "walk.npz") as z:
        for name in ("q_full", "tau", "current", "wrench_left"):
            np.testing.assert_array_equal(z[name], a[name])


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


@pytest.mark.parametrize(
    ("options", "named"),
    [
        (["--model", "paper"], "--model"),
        (["--eta", "0.3"], "--eta"),
        (["--eta", "0.6"], "--eta"),  # given at its default value: still given
        (["--speed", "1.0"], "--speed"),
        (["--no-regeneration", "--samples", "32"], "--no-regeneration, --samples"),
        (["--sole-length", "0.2"], "--sole-length"),  # the sole of no --robot
        (["--mod", "paper"], "--model"),  # argparse's abbreviation of an option
    ],
)
def test_export_refuses_gait_and_model_options_beside_a_result_file(
    tmp_path, capsys, options, named
):
    """A saved result fixes its gait and model: an option that would change them is refused
    in one line naming it (not silently ignored), exit 2, nothing written."""
    npz = tmp_path / "step.npz"
    assert main(["evaluate", *GAIT, "--save", str(npz)]) == 0
    capsys.readouterr()
    out = tmp_path / "walk"
    assert main(["export", str(npz), *options, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"gaitplan export: error: {named}: "), lines
    assert captured.out == "" and not out.exists()


def test_export_and_play_take_their_own_options_beside_a_result_file(tmp_path, capsys):
    """The options that do not change the gait pass beside a result file: --robot (the
    result's own), --steps, --rate, --out; play's --model and --html."""
    from gaitplan.cli.play import play_main

    npz = tmp_path / "step.npz"
    assert main(["evaluate", *GAIT, "--save", str(npz)]) == 0
    out = tmp_path / "walk"
    argv = ["export", str(npz), "--robot", "paper", "--steps", "2", "--rate", "200",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 0, capsys.readouterr().err
    assert (out / "walk.npz").exists() and (out / "walk.csv").exists()
    html = tmp_path / "w.html"
    assert play_main([str(npz), "--model", "paper", "--steps", "2", "--html", str(html)]) == 0
    assert html.exists()
    capsys.readouterr()
    assert play_main([str(npz), "--method", "fixed", "--html", str(tmp_path / "x.html")]) == 2
    assert capsys.readouterr().err.startswith("play.py: error: --method: ")
    assert not (tmp_path / "x.html").exists()


def test_a_failed_write_leaves_no_folder_it_made(tmp_path, capsys, monkeypatch):
    """A full disk while writing (simulated): exit 2, one line, and neither the files nor
    the folders export made for them are left."""
    from gaitplan.exceptions import ResultFileError
    from gaitplan.export import ControllerWalk

    def full_disk(self, folder):
        (folder / "walk.csv.partial").write_text("")  # what a writer leaves, then removes
        (folder / "walk.csv.partial").unlink()
        raise ResultFileError(folder / "walk.csv", "cannot write there (No space left on device)")

    monkeypatch.setattr(ControllerWalk, "write", full_disk)
    out = tmp_path / "a" / "b" / "walk"
    assert main(["export", *GAIT, "--steps", "1", "--rate", "100", "--out", str(out)]) == 2
    assert len(capsys.readouterr().err.splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_an_infeasible_gait_is_exported_with_a_note_saying_why(tmp_path, capsys):
    """The export does what is asked, and says on stderr which limits the gait breaks (the
    reasons evaluate gives); a feasible gait gets no note. The paper's robot at GAIT is
    infeasible under the physical model (its drives' limits) and feasible under the paper's."""
    seen = set()
    for model in MODELS:
        main(["evaluate", *GAIT, "--model", model, "--json"])
        verdict = json.loads(capsys.readouterr().out)
        seen.add(verdict["feasible"])
        out = tmp_path / model
        assert main(["export", *GAIT, "--model", model, "--steps", "1", "--rate", "100",
                     "--out", str(out)]) == 0  # fmt: skip
        err = capsys.readouterr().err
        why = ", ".join(verdict["infeasible_because"])
        note = f"gaitplan export: note: the gait is infeasible ({why}); exported as asked\n"
        assert err == ("" if verdict["feasible"] else note)
    assert seen == {True, False}
