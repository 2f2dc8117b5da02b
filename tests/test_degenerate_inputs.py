"""Degenerate gait numbers: a clean refusal or a clean infeasible answer, never a warning.

Every command runs in-process with warnings turned into errors (a numpy overflow or
invalid-value RuntimeWarning fails the test), and every output is checked for NaN and inf.
docs/model.md, "Non-finite results and option limits".
"""

from __future__ import annotations

import csv
import json
import re

import numpy as np
import pytest

from gaitplan.cli import main, run_main
from gaitplan.model.methods import METHODS, make_pattern
from gaitplan.model.params import MIN_PERIOD, FootParams, GaitParams
from gaitplan.model.pattern import GaitBatch

pytestmark = pytest.mark.filterwarnings("error")


def _no_nan(text: str):
    """JSON that may hold no NaN or Infinity (json.loads accepts them by default)."""

    def refuse(constant: str):
        raise AssertionError(f"non-finite {constant} in the JSON output")

    return json.loads(text, parse_constant=refuse)


def _refused(capsys, code: int, name: str) -> str:
    """Exit 2 with one line on stderr naming ``name``; nothing on stdout."""
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and name in lines[0] and "Traceback" not in err, err
    assert out == ""
    return lines[0]


@pytest.mark.parametrize(
    ("gait", "named"),
    [
        (("0.4", "1e-300", "0.8"), "step_length"),
        (("1e300", "0.3", "0.8"), "speed"),
        (("1e-300", "0.3", "0.8"), "speed"),
        (("0.4", "1e300", "0.8"), "step_length"),
        (("0.4", "0.3", "1e-300"), "com_height"),
    ],
)
@pytest.mark.parametrize("model", ["physical", "paper"])
def test_evaluate_refuses_a_gait_it_cannot_represent(capsys, tmp_path, gait, named, model):
    """evaluate (text, --json, --save, --csv) refuses in one line naming the value; no file."""
    v, s, z = gait
    base = ["evaluate", "--speed", v, "--step-length", s, "--com-height", z, "--model", model]
    for extra in ([], ["--json"], ["--save", str(tmp_path / "x.npz"), "--csv",
                                   str(tmp_path / "x.csv")]):  # fmt: skip
        _refused(capsys, main([*base, *extra]), named)
    assert list(tmp_path.iterdir()) == []


def test_the_refusal_names_the_bound_and_the_bound_is_the_period():
    """A period just below MIN_PERIOD is refused, just above it is accepted, for any speed."""
    for v in (1e-3, 0.4, 1e40):
        s = v * MIN_PERIOD
        GaitParams(v, s * (1 + 1e-12), 0.8)
        GaitBatch(np.array([v, v]), np.array([1.0, s * (1 + 1e-12)]), np.array([0.8, 0.8]))
        with pytest.raises(ValueError, match=r"step period S / V below"):
            GaitParams(v, s * (1 - 1e-12), 0.8)
        with pytest.raises(ValueError, match=r"step period S / V below"):
            GaitBatch(np.array([v, v]), np.array([1.0, s * (1 - 1e-12)]), np.array([0.8, 0.8]))


def _finite_outputs(tmp_path, stdout: str) -> dict:
    obj = _no_nan(stdout)
    with np.load(tmp_path / "x.npz") as z:
        for key in z.files:
            if z[key].dtype.kind == "f":
                assert np.isfinite(z[key]).all(), key
    with open(tmp_path / "x.csv") as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    values = np.array(rows[1:], dtype=float)
    assert values.size and np.isfinite(values).all()
    return obj


@pytest.mark.parametrize("model", ["physical", "paper"])
def test_the_shortest_accepted_period_gives_finite_outputs(capsys, tmp_path, model):
    """At T just above MIN_PERIOD every output is finite and the answer is consistent.

    Under the physical model the joints' speeds grow as 1/T, so the gait is infeasible
    with its reasons; the paper's massless-leg model has a finite MSR there (its energy per
    step and S both scale with S).
    """
    v = 0.4
    s = repr(v * MIN_PERIOD * 1.0001)
    code = main(["evaluate", "--speed", str(v), "--step-length", s, "--com-height", "0.8",
                 "--model", model, "--json", "--save", str(tmp_path / "x.npz"),
                 "--csv", str(tmp_path / "x.csv")])  # fmt: skip
    out, err = capsys.readouterr()
    assert code == 0, err
    obj = _finite_outputs(tmp_path, out)
    assert obj["msr"] is not None and np.isfinite(obj["msr"])
    if model == "physical":
        assert obj["feasible"] is False
        assert "joint_velocity" in obj["infeasible_because"]
    else:
        # The paper model's MSR tends to a limit as S -> 0 at fixed V: the same at 1e-6 m.
        main(["evaluate", "--speed", str(v), "--step-length", "1e-6", "--com-height", "0.8",
              "--model", "paper", "--json"])  # fmt: skip
        near, _ = capsys.readouterr()
        assert obj["msr"] == pytest.approx(_no_nan(near)["msr"], rel=1e-5)


@pytest.mark.parametrize("model", ["physical", "paper"])
@pytest.mark.parametrize("speed", ["1e300", "1e-300", "1e59"])
def test_optimize_refuses_a_speed_it_cannot_represent(capsys, tmp_path, speed, model):
    """optimize: one line naming the speed, exit 2, no file. At 1e59 m/s only the search
    box's shortest steps (0.05 m: T = 5e-61 s) are below MIN_PERIOD: the compiled scorers
    refuse them as the numpy pipeline does (they used to score them, "feasible", J = 0)."""
    code = main(["optimize", "--speed", speed, "--model", model, "--json",
                 "--save", str(tmp_path / "x.npz")])  # fmt: skip
    _refused(capsys, code, "speed")
    assert list(tmp_path.iterdir()) == []


def test_the_compiled_scorers_period_bound_is_the_models():
    """The kernels' copy of the shortest period (a numba global is frozen at compile time)."""
    pytest.importorskip("numba")
    from gaitplan.kernels import paper

    assert paper._MIN_PERIOD == MIN_PERIOD


@pytest.mark.parametrize("speeds", ["1e300", "0.4,1e-300"])
def test_the_main_job_refuses_a_speed_it_cannot_represent(capsys, tmp_path, speeds):
    """run_opt.py --speeds: one line naming the speed, exit 2, no --out folder."""
    out = tmp_path / "r"
    code = run_main(["--speeds", speeds, "--out", str(out), "--quiet", "--no-plots",
                     "--workers", "1"])  # fmt: skip
    _refused(capsys, code, "speed")
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("model", ["physical", "paper"])
def test_the_text_of_a_gait_without_motion_prints_no_nan(capsys, model):
    """S = 0.9 m the legs cannot reach: no motion, no energy. The text says so in words
    (not judged, not finite), never as nan or inf."""
    code = main(["evaluate", "--speed", "0.4", "--step-length", "0.9", "--com-height", "0.65",
                 "--model", model])  # fmt: skip
    out, err = capsys.readouterr()
    assert code == 0, err
    words = {w.strip("(),=%").lower() for w in out.split()}
    assert not words & {"nan", "+nan", "-nan", "inf", "+inf", "-inf"}, out
    assert "INFEASIBLE: geometry" in out and "not finite" in out
    if model == "physical":
        assert "joint_velocity (QDLIM) not judged: no motion" in out


def test_the_samples_a_step_are_capped_before_any_work(capsys, tmp_path):
    """--samples beyond MAX_SAMPLES_PER_STEP (1e8 exhausted the machine's memory) is one
    line naming n_samples, exit 2, no file; the cap itself is accepted, and a step of that
    many samples fits a result file (resultfile.MAX_SAMPLES, the boundaries included)."""
    from gaitplan.scoring.options import MAX_SAMPLES_PER_STEP, ModelOptions
    from gaitplan.scoring.resultfile import MAX_SAMPLES

    too_many = str(MAX_SAMPLES_PER_STEP + 1)
    argv = ["evaluate", "--speed", "0.4", "--step-length", "0.3", "--com-height", "0.65",
            "--samples", too_many, "--save", str(tmp_path / "x.npz")]  # fmt: skip
    _refused(capsys, main(argv), "n_samples")
    assert list(tmp_path.iterdir()) == []
    ModelOptions(n_samples=MAX_SAMPLES_PER_STEP)
    gait = GaitBatch.from_params(GaitParams(0.4, 0.3, 0.65))
    for method in METHODS:
        samples = make_pattern(method, gait, FootParams()).sample(MAX_SAMPLES_PER_STEP)
        assert samples.t.shape[-1] <= MAX_SAMPLES, method


@pytest.mark.parametrize(
    ("option", "named"),
    [
        (["--step-width", "1e300"], "step_width"),
        (["--step-width", "5"], "step_width"),  # not the leg margin: the width is at fault
        (["--clearance", "1e300"], "clearance"),
        (["--dsp-ratio", "1e-300"], "dsp_ratio"),
        (["--dsp-ratio", "0.9999999999999999"], "dsp_ratio"),
    ],
)
@pytest.mark.parametrize("command", ["evaluate", "optimize"])
def test_a_gait_scalar_no_leg_can_follow_is_refused_naming_it(capsys, option, named, command):
    """A step width wider than the legs reach sideways, a clearance above a leg's length,
    a phase of a vanishing share of the step: one line naming the option, no warning."""
    gait = ["--step-length", "0.3", "--com-height", "0.65"] if command == "evaluate" else []
    _refused(capsys, main([command, "--speed", "0.4", *gait, *option, "--json"]), named)


def test_a_gait_without_motion_is_not_written_to_a_file(capsys, tmp_path):
    """S = 0.9 m the legs cannot reach: --save and --csv would hold NaN joint columns (that
    neither play nor export can read back): refused in one line, exit 2, no file."""
    gait = ["--speed", "0.4", "--step-length", "0.9", "--com-height", "0.65"]
    for out in (["--save", str(tmp_path / "x.npz")], ["--csv", str(tmp_path / "x.csv")]):
        assert "legs cannot reach" in _refused(capsys, main(["evaluate", *gait, *out]), out[0])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("option", "named"),
    [(["--z-min", "1e-300"], "com_height"), (["--s-max", "1e300"], "step_length")],
)
def test_a_search_box_cosh_cannot_follow_names_the_box_not_the_speed(capsys, option, named):
    """omega T / 2 > 700 (cosh overflows) because of the box, at a walking speed: the error
    names the COM height or the step length, not the 0.4 m/s speed."""
    line = _refused(capsys, main(["optimize", "--speed", "0.4", "--model", "paper", *option]),
                    named)  # fmt: skip
    assert "speed = 0.4 is invalid" not in line


@pytest.mark.parametrize("model", ["physical", "paper"])
def test_drive_numbers_beyond_float64_are_refused_or_infeasible(capsys, model):
    """A viscous friction whose power coefficients overflow (1e300 N m s: F_v^2) is refused
    naming the motors; one whose currents overflow along the step (1e140) gives an infeasible
    answer whose text and JSON hold no NaN, and no warning (the module turns them into
    errors). (The paper model, without drive limits, scores it feasible at a huge but
    finite J.)"""
    gait = ["--speed", "0.4", "--step-length", "0.3", "--com-height", "0.8", "--model", model]
    _refused(capsys, main(["evaluate", *gait, "--viscous-friction", "1e300"]), "motors")
    assert main(["evaluate", *gait, "--viscous-friction", "1e140", "--json"]) == 0
    obj = _no_nan(capsys.readouterr().out)
    assert obj["feasible"] is (model == "paper")
    assert main(["evaluate", *gait, "--viscous-friction", "1e140"]) == 0
    text = capsys.readouterr().out
    assert ("INFEASIBLE" in text) is (model == "physical")
    assert re.search(r"\b(nan|inf)\b", text.lower()) is None
