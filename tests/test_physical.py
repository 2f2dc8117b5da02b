"""The physical model in the pipeline (docs/model.md, "Physical model"): its limits, its
reductions to the paper's model, its optimum and the main job's top speed."""

from __future__ import annotations

import dataclasses
import json
import re

import numpy as np
import pytest

from gaitplan.model.params import (
    PAPER_PHYSICAL_BUS,
    PAPER_PHYSICAL_MOTOR,
    BusParams,
    MotorParams,
)
from gaitplan.robot.biped import Robot
from gaitplan.robot.descriptions import builtin_robots, load_description
from gaitplan.robot.urdf import paper_biped_urdf
from gaitplan.scoring.limits import LIMIT_NAMES
from gaitplan.scoring.options import ModelOptions
from gaitplan.scoring.problem import Problem
from gaitplan.search.optimizer import Bounds, optimize

#: A gait the paper robot's physical profile walks (near the optimum at 0.4 m/s).
GAIT = (0.4, 0.11, 0.838)


@pytest.fixture(scope="module")
def physical(paper_robot) -> Problem:
    return Problem(paper_robot)


def test_the_paper_robot_walks_its_gait_within_every_limit(physical):
    """The reference gait is feasible under the physical model, with every limit of the paper
    robot's profile enforced and below its bound (so that the cases below bind one each)."""
    r = physical.evaluate(*GAIT)
    assert r.feasible, r.infeasible_because()
    enforced = {n for n, e in r.limits.items() if e["enforced"]}
    assert enforced == set(LIMIT_NAMES) - {"rms_current"}  # I_cont is not given
    for e in r.limits.values():
        assert e["ok"]


def _with_motor(problem: Problem, **changes) -> Problem:
    return problem.replace(motors=dataclasses.replace(PAPER_PHYSICAL_MOTOR, **changes))


def _with_urdf_limit(joint: str, **limits: float) -> Problem:
    """The paper robot with the URDF limits (effort, velocity, lower, upper) of both legs'
    ``joint`` set."""
    text = paper_biped_urdf()

    def edit(m):
        out = m.group(0)
        for attribute, value in limits.items():
            out = re.sub(rf'{attribute}="[^"]*"', f'{attribute}="{value}"', out)
        return out

    text = re.sub(rf'<joint name="\w+_{joint}".*?</joint>', edit, text, flags=re.S)
    return Problem(Robot.from_urdf(text))


@pytest.mark.parametrize(
    "name, make",
    [
        ("voltage", lambda p, r: _with_motor(p, U_supply=5.0)),
        ("current", lambda p, r: _with_motor(p, I_peak=5.0)),
        ("motor_speed", lambda p, r: _with_motor(p, omega_max=50.0)),
        ("rms_current", lambda p, r: _with_motor(p, I_cont=2.0)),
        ("joint_velocity", lambda p, r: _with_urdf_limit("knee", velocity=0.5)),
        ("joint_effort", lambda p, r: _with_urdf_limit("knee", effort=10.0)),
        ("joint_position", lambda p, r: _with_urdf_limit("ankle_pitch", lower=-0.02, upper=0.02)),
    ],
)
def test_each_limit_binds_where_it_is_made_small(physical, paper_robot, name, make):
    """A limit made small (a 5 V supply, a URDF velocity limit of 0.5 rad/s, ...) makes the
    reference gait infeasible and is reported by name, with a worst value past its limit."""
    problem = make(physical, paper_robot)
    r = problem.evaluate(*GAIT)
    assert not r.feasible
    assert name in r.infeasible_because()
    c = r.constraints[name]
    assert c.worst > c.limit
    assert r.limits[name] == {"ok": False, "worst": c.worst, "limit": c.limit, "enforced": True}


def test_rms_current_is_reported_when_not_enforced(physical):
    """Without I_cont the RMS current is not a constraint, but each joint reports it."""
    r = physical.evaluate(*GAIT)
    assert "rms_current" not in r.constraints and not r.limits["rms_current"]["enforced"]
    i = r.current[:, 0]
    t = r.t
    rms = np.sqrt(np.sum(np.diff(t) * 0.5 * (i[1:] ** 2 + i[:-1] ** 2)) / (t[-1] - t[0]))
    entry = r.joints[r.joint_names[0]]["rms_current"]
    assert entry["value"] == pytest.approx(rms, rel=1e-12) and entry["limit"] is None


def test_ideal_drives_on_massless_legs_are_the_papers_model(paper_robot):
    """With eta_g = 1, J_m = 0, tau_c = 0, eps = 1 and no limits the physical model of the
    paper's (massless-legged) robot gives the paper's tau, q and MSR to 1e-9."""
    ideal = Problem(paper_robot, motors=MotorParams(), bus=BusParams(1.0))
    paper = Problem(paper_robot, options=ModelOptions(model="paper"))
    for gait in (GAIT, (0.4, 0.3, 0.65), (1.2, 0.6, 0.55)):
        a, b = ideal.evaluate(*gait), paper.evaluate(*gait)
        assert a.msr == pytest.approx(b.msr, rel=1e-9)
        np.testing.assert_allclose(a.q, b.q, atol=1e-9)
        np.testing.assert_allclose(a.tau, b.tau, atol=1e-9)


def test_paper_model_keeps_its_four_constraints_and_motor(paper_robot):
    """model="paper" has the paper's four constraints and motor, and the URDF's joint
    position limits; "physical" adds the other limits and, for the paper's robot, its
    assumed profile and bus."""
    paper = Problem(paper_robot, options=ModelOptions(model="paper"))
    assert paper.constraint_names == ("geometry", "zmp", "friction", "yaw", "joint_position")
    assert paper.motors == MotorParams()
    phys = paper.with_options(model="physical")
    assert phys.motors == PAPER_PHYSICAL_MOTOR and phys.bus == PAPER_PHYSICAL_BUS
    assert set(phys.constraint_names) > set(paper.constraint_names)
    assert phys.with_options(model="paper").constraint_names == paper.constraint_names


def test_robots_without_motors_get_no_electrical_limits():
    """Talos's description gives no motors: the paper's drive for the energy, no voltage,
    current or motor-speed limit, the URDF's joint limits enforced."""
    problem = builtin_robots()["talos"].problem()
    names = set(problem.constraint_names)
    assert {"joint_position", "joint_velocity", "joint_effort"} <= names
    assert not names & {"voltage", "current", "motor_speed", "rms_current"}
    assert np.isinf(problem.drive.U_supply).all() and (problem.drive.eta_g == 0.7).all()


def test_toml_physical_motor_and_bus(tmp_path):
    """A TOML's [physical_motor] and [bus] reach the physical model, [motor] the paper's."""
    toml = tmp_path / "r.toml"
    toml.write_text(
        'urdf = "' + str(tmp_path / "b.urdf") + '"\n'
        "[motor]\nn = 120.0\n"
        "[physical_motor]\neta_g = 0.8\nU_supply = 36.0\nI_peak = 20.0\n"
        "[bus]\nregeneration_efficiency = 0.3\n"
    )
    (tmp_path / "b.urdf").write_text(paper_biped_urdf())
    desc = load_description(toml)
    phys = desc.problem()
    assert (phys.drive.n == 120.0).all() and (phys.drive.eta_g == 0.8).all()
    assert (phys.drive.U_supply == 36.0).all() and phys.bus.regeneration_efficiency == 0.3
    paper = desc.problem(options=ModelOptions(model="paper"))
    assert all(m.n == 120.0 and m.eta_g == 1.0 for m in paper.motors)


def test_physical_options_refuse_the_printed_readings():
    """The paper's printed readings need the paper's model: refused, naming the option."""
    from gaitplan.exceptions import ParameterError

    for field in ("force_convention", "coefficients"):
        with pytest.raises(ParameterError, match=field):
            ModelOptions(**{field: "as_printed"})
        ModelOptions(**{field: "as_printed"}, model="paper")


def test_physical_optimum_at_0_4_is_interior_in_step_length(physical):
    """Under the physical model the paper's robot at 0.4 m/s has an optimum S* strictly inside
    the box (a step-frequency cost now exists): no bound of S binds."""
    opt = optimize(physical, 0.4, keep_result=False)
    box = Bounds()
    assert opt.feasible
    assert box.step_length[0] + 0.01 < opt.step_length < box.step_length[1] - 0.01
    assert not {"S_lower", "S_upper"} & set(opt.binding)


def test_main_job_reports_a_top_speed_with_what_stops_it(tmp_path, capsys):
    """Swept at 0.6 and 1.0 m/s the paper robot walks at 0.6 and not at 1.0: the main job
    names 0.6 m/s as its top speed and a joint or actuator limit as what stops it."""
    from gaitplan.cli import main

    out = tmp_path / "res"
    argv = ["run", "--speeds", "0.6,1.0", "--out", str(out), "--workers", "1", "--quiet"]
    assert main([*argv, "--no-plots"]) == 0
    stdout = capsys.readouterr().out
    top = json.loads((out / "top_speed.json").read_text())
    assert top["top_speed"] == 0.6 and top["next_speed"] == 1.0
    assert top["stopped_by"] and set(top["stopped_by"]) <= set(LIMIT_NAMES) | {"zmp", "yaw"}
    assert "top feasible speed 0.60 m/s" in stdout and top["stopped_by"][0] in stdout


def test_evaluate_json_has_limits_and_joints(capsys):
    """`evaluate --json` has limits.<name>.{ok,worst,limit} for every limit and, per joint,
    the peak torque, speed, current, voltage, motor speed and RMS current with limit and
    margin."""
    from gaitplan.cli import main

    argv = ["evaluate", "--speed", "0.4", "--step-length", "0.11", "--com-height", "0.838"]
    assert main([*argv, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d["limits"]) == set(LIMIT_NAMES)
    for e in d["limits"].values():
        assert {"ok", "worst", "limit"} <= set(e)
    knee = d["joints"]["left_knee"]
    assert set(knee) == {"peak_torque", "peak_speed", "peak_current", "peak_voltage",
                         "peak_motor_speed", "rms_current"}  # fmt: skip
    for e in knee.values():
        assert set(e) == {"value", "limit", "margin"}
    cur = knee["peak_current"]
    assert cur["margin"] == pytest.approx(1 - cur["value"] / cur["limit"])
    assert d["msr"] > 0 and d["options"]["model"] == "physical"


def test_anthropometric_urdf_keeps_the_mass(tmp_path):
    """`gaitplan urdf --anthropometric` writes the biped with Winter's leg segments (each leg
    16.1 % of the mass) and the total mass kept."""
    from gaitplan.cli import main

    path = tmp_path / "a.urdf"
    assert main(["urdf", "--anthropometric", "-o", str(path)]) == 0
    robot = Robot.from_urdf(path)
    assert robot.mass == pytest.approx(60.0, rel=1e-12)
    thigh = robot.model.inertias[robot.model.getJointId("left_hip_pitch")]
    assert thigh.mass == pytest.approx(6.0) and thigh.lever[2] == pytest.approx(-0.433 * 0.3)


def test_npz_holds_pinocchio_vectors(physical, tmp_path):
    """The saved step holds q_full (N, nq), v_full and a_full (N, nv) in Pinocchio's order
    and reloads them exactly; pin.centerOfMass of q_full is the planned COM."""
    import pinocchio as pin

    from gaitplan.scoring.results import EvalResult

    r = physical.evaluate(*GAIT)
    back = EvalResult.load(r.save(tmp_path / "s.npz"))
    model = physical.robot.model
    assert back.q_full.shape == (r.t.size, model.nq)
    assert back.v_full.shape == back.a_full.shape == (r.t.size, model.nv)
    np.testing.assert_array_equal(back.q_full, r.q_full)
    data = model.createData()
    com = np.array([pin.centerOfMass(model, data, q) for q in back.q_full])
    np.testing.assert_allclose(com, r.com, atol=1e-9)


def test_the_paper_toml_writes_out_the_built_in_profile():
    """robots/paper.toml gives the paper's motor to its model and the built-in robot's
    physical profile and bus to the physical model."""
    from pathlib import Path

    desc = load_description(Path(__file__).resolve().parent.parent / "robots" / "paper.toml")
    phys = desc.problem()
    assert all(m == PAPER_PHYSICAL_MOTOR for m in phys.motors)
    assert phys.bus == PAPER_PHYSICAL_BUS
    paper = desc.problem(options=ModelOptions(model="paper"))
    assert all(m == MotorParams() for m in paper.motors)


def test_playback_places_the_whole_body_com_on_the_walk():
    """Under the physical model the viewer's frames put Talos's whole-body COM (legs, arms
    at the reference posture) on the walk's COM to 1e-9 m; under the paper's model its trunk
    COM frame."""
    import pinocchio as pin

    from gaitplan.model.params import FootParams, GaitParams
    from gaitplan.viz.viewer import frames, gait_walk

    robot = builtin_robots()["talos"].load()
    walk = gait_walk(GaitParams(0.5, 0.25, 0.85, step_width=robot.stance_width), FootParams(),
                     n_steps=2, n_samples=20)  # fmt: skip
    data = robot.model.createData()
    fr = frames(walk, robot, fps=10)
    com = np.array([pin.centerOfMass(robot.model, data, q) for q in fr.q])
    np.testing.assert_allclose(com, fr.com, atol=1e-9)
    lumped = frames(walk, robot, fps=10, model="paper")
    for q, c in zip(lumped.q, lumped.com, strict=True):
        pin.framesForwardKinematics(robot.model, data, q)
        np.testing.assert_allclose(data.oMf[robot.com_frame].translation, c, atol=1e-9)


@pytest.mark.parametrize("gait", [(0.2, 0.073, 0.841), (0.4, 0.118, 0.839), (0.6, 0.16, 0.835)])
def test_physical_time_grid_is_converged(paper_robot, gait):
    """Halving the time step of the default grid changes the electrical cost of transport by
    less than 0.1 % (Coulomb friction, the gear's direction switch and the bus clipping are
    kinks inside a segment)."""
    base = Problem(paper_robot).evaluate(*gait)
    fine = Problem(paper_robot, options=ModelOptions(n_samples=128)).evaluate(*gait)
    assert np.isfinite(base.msr)
    assert abs(base.msr - fine.msr) / fine.msr < 1e-3


def test_talos_energy_agrees_with_the_per_sample_dynamics():
    """Talos under the physical model: the vectorised dynamics and the per-sample Pinocchio
    reference give the same electrical cost of transport (to 1e-8) and the same verdicts."""
    talos = builtin_robots()["talos"].problem()
    ref = talos.with_options(kinematics="reference")
    a, b = talos.score(0.5, [0.25], [0.85]), ref.score(0.5, [0.25], [0.85])
    assert np.isfinite(a.msr).all()
    np.testing.assert_allclose(a.msr, b.msr, rtol=1e-8)
    assert {n: bool(v[0]) for n, v in a.ok.items()} == {n: bool(v[0]) for n, v in b.ok.items()}


def test_a_physical_result_reruns_from_its_settings(physical, tmp_path):
    """A physical result's file records the model, the drives, the bus and the limit
    constraints: the problem rebuilt from it gives the same electrical cost of transport."""
    from gaitplan.scoring.provenance import problem_from_settings
    from gaitplan.scoring.results import EvalResult

    r = physical.evaluate(*GAIT)
    back = EvalResult.load(r.save(tmp_path / "s.npz"))
    again = problem_from_settings(back.settings)
    assert again.options.model == "physical" and again.bus == physical.bus
    assert again.constraint_names == physical.constraint_names
    assert again.evaluate(*GAIT).msr == pytest.approx(r.msr, rel=1e-12)
