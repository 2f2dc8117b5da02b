"""What a user sees: one error prefix, usage, units on every line, no traceback on a closed pipe,
non-finite results refused, speed lists capped, incompatible options named (issue 12)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gaitplan.cli import main
from gaitplan.cli.play import play_main
from gaitplan.scoring.problem import Problem

ROOT = Path(__file__).resolve().parents[1]
GAIT = ["--speed", "0.4", "--step-length", "0.3", "--com-height", "0.65"]


def _run(capsys, argv):
    """(exit status, stdout, stderr) of the CLI, usage errors (SystemExit) included."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_bare_gaitplan_prints_the_usage_with_every_command(capsys):
    code, out, err = _run(capsys, [])
    assert code == 2 and out == ""
    assert err.startswith("usage: gaitplan")
    for command in ("evaluate", "optimize", "run", "urdf", "play", "robots"):
        assert command in err


@pytest.mark.parametrize(
    "argv",
    [
        ["evaluate", *GAIT, "--eta", "1.5"],  # argparse's own check
        ["evaluate", *GAIT[:4], "--com-height", "5"],  # the model's check, after parsing
        ["evaluate", *GAIT, "--robot", "no_such_robot"],
        ["play", "--speed", "0.4", "--html", "w.html"],
    ],
)
def test_every_error_has_the_subcommands_prefix(capsys, argv, tmp_path, monkeypatch):
    """Usage errors and gaitplan's own errors share one prefix: 'gaitplan <command>: error:'."""
    monkeypatch.chdir(tmp_path)
    code, _, err = _run(capsys, argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith(f"gaitplan {argv[0]}: error: "), err
    assert not list(tmp_path.iterdir())


def test_play_says_plainly_what_is_missing(capsys):
    code, _, err = _run(capsys, ["play", "--speed", "0.4", "--html", "w.html"])
    assert code == 2
    assert "missing --step-length, --com-height" in err and "is invalid" not in err


def test_play_refuses_gait_options_beside_a_result_file(capsys, tmp_path):
    """A result file holds its own gait: --speed beside it is refused, not silently ignored."""
    npz = tmp_path / "r.npz"
    assert main(["evaluate", *GAIT, "--save", str(npz)]) == 0
    capsys.readouterr()
    code = play_main([str(npz), "--speed", "1.0", "--html", str(tmp_path / "w.html")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("play.py: error: --speed:"), err
    assert not (tmp_path / "w.html").exists()


def test_every_constraint_line_names_its_quantity_and_unit(capsys):
    code, out, _ = _run(capsys, ["evaluate", *GAIT])
    assert code == 0
    lines = {ln.split()[0]: ln for ln in out.splitlines() if ln.startswith("  ")}
    from gaitplan.scoring.problem import Problem

    assert set(lines) == set(Problem().constraint_names)  # the physical model's, by default
    assert all("worst" not in ln for ln in lines.values())  # each names its quantity
    assert "ZMP distance outside its region" in lines["zmp"] and "(limit 0 m)" in lines["zmp"]
    assert lines["yaw"].count(" N m") == 2
    # GC: the distance of |hip - ankle| outside the legs' reach band (docs/model.md section 8)
    assert "outside the legs' reach" in lines["geometry"] and "(limit 0 m)" in lines["geometry"]
    assert "/ g" in lines["friction"]  # dimensionless: a ratio to g


def test_save_must_be_an_npz_and_every_file_written_is_reported(capsys, tmp_path):
    code, _, err = _run(capsys, ["evaluate", *GAIT, "--save", str(tmp_path / "x.csv")])
    assert code == 2 and "--save" in err and ".npz" in err
    assert not list(tmp_path.iterdir())
    npz, csv = tmp_path / "x.npz", tmp_path / "x.csv"
    code, out, err = _run(capsys, ["evaluate", *GAIT, "--save", str(npz), "--csv", str(csv)])
    assert code == 0
    assert f"wrote {npz}" in out and f"wrote {csv}" in out
    code, out, err = _run(capsys, ["evaluate", *GAIT, "--json", "--csv", str(csv)])
    json.loads(out)  # stdout stays one JSON object; the report goes to stderr
    assert f"wrote {csv}" in err


def test_a_non_finite_msr_is_infeasible_with_the_reason(capsys):
    """S = 1e-300 m cannot describe a gait (T = S / V below MIN_PERIOD): refused, naming it.
    S = 0.9 m the legs cannot reach: no motion, no energy; null MSR, infeasible, and why."""
    code, out, err = _run(capsys, ["evaluate", *GAIT[:2], "--step-length", "1e-300",
                                   "--com-height", "0.65", "--json"])  # fmt: skip
    assert code == 2 and out == "" and "step_length = 1e-300" in err
    code, out, _ = _run(capsys, ["evaluate", *GAIT[:2], "--step-length", "0.9",
                                 "--com-height", "0.65", "--json"])  # fmt: skip
    assert code == 0
    obj = json.loads(out)
    assert obj["msr"] is None and obj["feasible"] is False
    assert "msr not finite" in obj["infeasible_because"]
    # beside it a gait the paper robot walks under the physical model's limits
    scores = Problem().score(0.4, [0.9, 0.11], [0.65, 0.838])
    assert not np.isfinite(scores.msr[0]) and not scores.feasible[0] and scores.feasible[1]
    assert np.isfinite(scores.msr[1])


def test_a_feasible_gait_has_no_reason_against_it(capsys):
    obj = json.loads(_run(capsys, ["evaluate", *GAIT, "--eta", "0.6", "--json"])[1])
    assert obj["feasible"] == (obj["infeasible_because"] == [])


@pytest.mark.parametrize(
    ("speeds", "expected"),
    [
        ("0.1:inf:0.1", "finite"),
        ("0.01:2.0:0.0001", "19901 speeds; at most 1000"),
        ("nan,0.4", "finite"),
        ("0.1:0.2:0", "STEP must be > 0"),
    ],
)
def test_speed_lists_are_finite_and_capped(capsys, speeds, expected, tmp_path):
    code, _, err = _run(capsys, ["run", "--speeds", speeds, "--out", str(tmp_path / "r")])
    assert code == 2 and expected in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_eta_0_with_the_proposed_method_points_to_the_fixed_method(capsys):
    code, out, err = _run(capsys, ["evaluate", *GAIT, "--eta", "0"])
    assert code == 2 and "--method fixed" in err and out == ""
    code, out, _ = _run(capsys, ["evaluate", *GAIT, "--eta", "0", "--method", "fixed", "--json"])
    assert code == 0 and json.loads(out)["eta"] == 0


def test_a_closed_stdout_ends_quietly():
    """`gaitplan evaluate ... | head -3`: the reader is gone; no BrokenPipeError traceback."""
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the command writes anything
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "gaitplan", "evaluate", *GAIT],
            stdout=write,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
            timeout=120,
        )
    finally:
        os.close(write)
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr
    assert proc.returncode == 141


def test_save_and_csv_are_written_both_or_neither(capsys, tmp_path):
    """The CSV cannot be written (its name is a folder): the .npz written first is removed."""
    npz, csv = tmp_path / "a.npz", tmp_path / "a.csv"
    csv.mkdir()
    code, out, err = _run(capsys, ["evaluate", *GAIT, "--save", str(npz), "--csv", str(csv)])
    assert code == 2 and str(csv) in err and "wrote" not in out
    assert not npz.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["a.csv"]  # no temporary file left


def test_ctrl_c_names_the_signal_in_its_one_line(capsys, monkeypatch):
    """A bare KeyboardInterrupt (Ctrl-C) says SIGINT, not "interrupted ()"; exit 130."""
    import gaitplan.cli.evaluate as evaluate

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(evaluate, "_run_evaluate", interrupted)
    code, _, err = _run(capsys, ["evaluate", *GAIT])
    assert code == 130 and err == "gaitplan evaluate: interrupted (SIGINT)\n"
