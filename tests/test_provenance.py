"""Provenance: a saved result records its problem's settings, and reruns from them."""

from __future__ import annotations

import dataclasses
import json
import re
import zipfile

import numpy as np
import pytest

from gaitplan.exceptions import ParameterError, RobotModelError
from gaitplan.model.params import BipedParams, FootParams, Limits, MotorParams
from gaitplan.robot.biped import Robot
from gaitplan.robot.urdf import paper_biped_urdf
from gaitplan.scoring.problem import EvalResult, ModelOptions, Problem
from gaitplan.scoring.provenance import (
    SETTINGS_FORMAT,
    git_commit,
    problem_from_settings,
    problem_settings,
)


@pytest.fixture(scope="module")
def unusual_problem() -> Problem:
    """A problem with every setting away from its default: a variant robot built from URDF
    text, per-joint motors with viscous friction, the as-printed readings, no regeneration."""
    robot = Robot.from_urdf(paper_biped_urdf(BipedParams(thigh=0.33, shank=0.29, mass=55.0)))
    joints = robot.leg_joint_names
    motors = [
        MotorParams(n=160.0 if "knee" in j else 100.0, F_v=1e-4, R_a=0.5 if "hip" in j else 0.436)
        for j in joints
    ]
    return Problem(
        robot,
        foot=FootParams(half_length=0.11, half_width=0.045, eta=0.4),
        limits=Limits(mu=0.6, yaw_max=7.5, leg_margin=0.02),
        motors=motors,
        options=ModelOptions(
            method="natural2",
            force_convention="as_printed",
            coefficients="as_printed",
            regeneration=False,
            n_samples=48,
            model="paper",
        ),
        step_width=0.14,
        clearance=0.04,
        dsp_ratio=0.25,
        gravity=9.7,
    )


def test_a_saved_result_reruns_from_its_own_settings(tmp_path, unusual_problem):
    """Saving, loading and rebuilding the problem from the file's own record gives the same
    MSR (to 1e-12) and the same trajectories, with every setting back as it was."""
    r = unusual_problem.evaluate(0.5, 0.25, 0.6)
    assert np.isfinite(r.msr)
    back = EvalResult.load(r.save(tmp_path / "step.npz"))
    rebuilt = problem_from_settings(back.settings)
    again = rebuilt.evaluate(back.speed, back.step_length, back.com_height)
    assert again.msr == pytest.approx(back.msr, rel=1e-12)
    np.testing.assert_allclose(again.tau, back.tau, rtol=1e-12, atol=1e-12)
    for name in ("foot", "limits", "options", "step_width", "clearance", "dsp_ratio", "gravity"):
        assert getattr(rebuilt, name) == getattr(unusual_problem, name), name
    assert rebuilt.motors == list(unusual_problem.motors)
    assert rebuilt.robot.mass == pytest.approx(unusual_problem.robot.mass, rel=1e-15)


def test_the_settings_record_everything_as_plain_json(unusual_problem):
    """The record is strict JSON and holds the version, the commit (or None), the robot's
    source with the sha256 of its URDF, every motor parameter per joint and every option."""
    s = problem_settings(unusual_problem)
    assert json.loads(json.dumps(s, allow_nan=False)) == s
    assert s["format"] == SETTINGS_FORMAT and s["gaitplan_version"]
    assert s["git_commit"] is None or re.fullmatch(r"[0-9a-f]{40}", s["git_commit"])
    assert re.fullmatch(r"[0-9a-f]{64}", s["robot"]["urdf_sha256"])
    assert s["robot"]["urdf_text"].lstrip().startswith("<")
    assert [m["joint"] for m in s["motors"]] == list(unusual_problem.joint_names)
    fields = {f.name for f in dataclasses.fields(MotorParams)}
    assert all(set(m) == fields | {"joint"} for m in s["motors"])
    assert set(s["options"]) == {f.name for f in dataclasses.fields(ModelOptions)}
    assert s["n_samples"] == 48 and s["gravity"] == 9.7
    assert [c["fields"]["name"] for c in s["constraints"]] == list(unusual_problem.constraint_names)


def test_git_commit_never_fails():
    """git_commit gives the 40-hex commit of the package's repository or None, never raises."""
    c = git_commit()
    assert c is None or re.fullmatch(r"[0-9a-f]{40}", c)


def test_a_robot_file_is_recorded_by_path_and_hash(tmp_path, paper_urdf):
    """A robot loaded from a URDF file is recorded by its absolute path and sha256; rebuilding
    after the file changed is refused, naming the file."""
    path = tmp_path / "biped.urdf"
    path.write_text(paper_urdf)
    problem = Problem(Robot.from_urdf(path))
    s = problem_settings(problem)
    assert s["robot"]["urdf"] == str(path.resolve()) and s["robot"]["urdf_text"] is None
    assert problem_from_settings(s).evaluate(0.4, 0.3, 0.65).msr == pytest.approx(
        problem.evaluate(0.4, 0.3, 0.65).msr, rel=1e-12
    )
    path.write_text(paper_urdf.replace("paper_biped", "changed_biped"))
    with pytest.raises(RobotModelError, match=r"biped\.urdf"):
        problem_from_settings(s)


def test_a_built_in_robot_records_its_name():
    """A robot from a built-in description records that name as its description."""
    from gaitplan.robot.descriptions import builtin_robots

    s = problem_settings(builtin_robots()["paper"].problem())
    assert s["robot"]["description"] == "paper"


def test_a_file_of_the_first_format_loads_without_settings(tmp_path, unusual_problem):
    """A result file written before the settings were recorded (format 1) still loads, with
    empty settings; an unknown format is refused, naming it."""
    path = unusual_problem.evaluate(0.5, 0.25, 0.6).save(tmp_path / "new.npz")
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files if k != "meta"}
        meta = json.loads(str(z["meta"]))
    old = {k: v for k, v in meta.items() if k != "settings"}
    old["format"] = "gaitplan.EvalResult/1"
    old["constraints"] = {
        n: {k: c[k] for k in ("ok", "worst", "limit", "time")}
        for n, c in meta["constraints"].items()
    }
    np.savez(tmp_path / "old.npz", meta=np.array(json.dumps(old)), **arrays)
    back = EvalResult.load(tmp_path / "old.npz")
    assert back.settings == {} and back.msr == meta["msr"]
    old["format"] = "gaitplan.EvalResult/99"
    np.savez(tmp_path / "future.npz", meta=np.array(json.dumps(old)), **arrays)
    from gaitplan.exceptions import ResultFileError

    with pytest.raises(ResultFileError, match="EvalResult/99"):
        EvalResult.load(tmp_path / "future.npz")
    assert zipfile.is_zipfile(path)


def test_a_record_that_is_not_one_is_refused():
    """problem_from_settings refuses a dict without the settings format tag, naming it."""
    with pytest.raises(ParameterError, match="settings"):
        problem_from_settings({"format": "something else"})


def test_the_main_jobs_settings_rebuild_its_problem(unusual_problem):
    """settings.json of the main job carries the problem's record, which rebuilds a problem
    giving the same MSR."""
    from gaitplan.search.main_job import settings
    from gaitplan.search.optimizer import Bounds

    s = json.loads(json.dumps(settings(unusual_problem, Bounds())))
    again = problem_from_settings(s["problem"]).evaluate(0.5, 0.25, 0.6)
    assert again.msr == pytest.approx(unusual_problem.evaluate(0.5, 0.25, 0.6).msr, rel=1e-12)
