"""The command line: evaluate, optimize, run (the main job) and their error handling."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gaitplan.cli import main
from gaitplan.scoring.problem import EvalResult

ROOT = Path(__file__).resolve().parents[1]
GAIT = ["--speed", "0.4", "--step-length", "0.3", "--com-height", "0.65"]


def _run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_evaluate_json_is_one_object_with_the_contract_keys(capsys):
    """--json prints exactly one JSON object with msr, energy_J, feasible and constraints."""
    code, out, err = _run(capsys, ["evaluate", *GAIT, "--json"])
    assert code == 0, err
    obj = json.loads(out)
    assert obj["msr"] > 0 and obj["energy_J"] > 0 and isinstance(obj["feasible"], bool)
    for name in ("geometry", "zmp", "friction", "yaw"):
        assert set(obj["constraints"][name]) >= {"ok", "worst"}
    # MSR is E / (m g S) for the paper's 60 kg robot.
    assert obj["msr"] == pytest.approx(obj["energy_J"] / (60 * 9.81 * 0.3))


def test_evaluate_text_aligns_every_constraints_verdict(capsys):
    """Each constraint's verdict (ok or VIOLATED) starts in the same column, the longest
    name ("joint_velocity (QDLIM)") included."""
    code, out, err = _run(capsys, ["evaluate", *GAIT])
    assert code == 0, err
    lines = [ln for ln in out.splitlines() if " ok " in ln or " VIOLATED " in ln]
    assert len(lines) >= 10 and any("(QDLIM)" in ln for ln in lines)
    columns = {min(i for i in (ln.find(" ok "), ln.find(" VIOLATED ")) if i >= 0) for ln in lines}
    assert len(columns) == 1, lines


def test_evaluate_save_and_csv_agree(capsys, tmp_path):
    """--save writes a result that loads; --csv writes one row per sample of it."""
    npz, csv = tmp_path / "r.npz", tmp_path / "r.csv"
    code, _, err = _run(capsys, ["evaluate", *GAIT, "--save", str(npz), "--csv", str(csv)])
    assert code == 0, err
    r = EvalResult.load(npz)
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(table, r.csv_table())


def test_model_options_change_the_result(capsys):
    """An option reaches the model: as-printed coefficients cost n = 100 times more heat."""
    paper = ["--model", "paper"]
    _, out1, _ = _run(capsys, ["evaluate", *GAIT, *paper, "--json"])
    _, out2, _ = _run(capsys, ["evaluate", *GAIT, *paper, "--json", "--coefficients", "as_printed"])
    a, b = json.loads(out1), json.loads(out2)
    assert b["options"]["coefficients"] == "as_printed"
    # With F_v = 0 and regeneration the net energy is the heat, whose coefficient is n times larger.
    assert b["energy_J"] == pytest.approx(100 * a["energy_J"], rel=1e-6)


@pytest.mark.parametrize(
    "argv",
    [
        ["evaluate", "--speed", "-0.4", "--step-length", "0.3", "--com-height", "0.65"],
        ["evaluate", *GAIT, "--eta", "1.5"],
        ["evaluate", "--speed", "0.4", "--step-length", "0.3", "--com-height", "2"],
        ["evaluate", *GAIT, "--method", "walk"],
        ["optimize", "--speed", "nan"],
        ["run", "--speeds", "0.4,-1"],
    ],
)
def test_bad_values_give_one_line_and_exit_2(capsys, argv):
    """A bad value is refused with one line on stderr and exit status 2, no traceback."""
    with pytest.raises(SystemExit) as exc:
        code = main(argv)
        raise SystemExit(code)
    assert exc.value.code == 2
    _, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0]
    assert "Traceback" not in err


def test_unwritable_outputs_fail_before_work_and_leave_nothing(capsys, tmp_path):
    """An output under a missing folder or under a regular file gives exit 2 and no file."""
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    for argv in (
        ["evaluate", *GAIT, "--save", str(tmp_path / "missing" / "r.npz")],
        ["evaluate", *GAIT, "--csv", str(blocker / "r.csv")],
        ["optimize", "--speed", "0.4", "--save", str(blocker / "r.npz")],
        ["run", "--speeds", "0.4", "--out", str(blocker / "out"), "--quiet"],
        ["run", "--speeds", "0.4", "--out", str(blocker), "--quiet"],
    ):
        code, _, err = _run(capsys, argv)
        assert code == 2, argv
        assert len(err.strip().splitlines()) == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_run_writes_the_table_trajectories_and_plots(capsys, tmp_path):
    """The main job writes the table (CSV, JSON), one .npz per feasible speed and the plots."""
    out = tmp_path / "res"
    code, stdout, err = _run(
        capsys, ["run", "--speeds", "0.4,0.6", "--out", str(out), "--workers", "1", "--quiet"]
    )
    assert code == 0, err
    rows = json.loads((out / "optimal_gaits.json").read_text())
    assert [r["speed"] for r in rows] == [0.4, 0.6]
    header = (out / "optimal_gaits.csv").read_text().splitlines()[0].split(",")
    assert header == ["speed", "step_length", "com_height", "step_time", "msr", "feasible",
                      "binding", "step_rate", "binding_limit"]  # fmt: skip
    for r in rows:
        assert r["feasible"]
        res = EvalResult.load(out / "trajectories" / f"V{r['speed']:.2f}.npz")
        assert res.msr == pytest.approx(r["msr"], rel=1e-9)
        assert r["step_time"] == pytest.approx(r["step_length"] / r["speed"])
        assert r["step_rate"] == pytest.approx(1.0 / r["step_time"])
    top = json.loads((out / "top_speed.json").read_text())
    assert top["top_speed"] == 0.6 and top["next_speed"] is None
    assert "top feasible speed 0.60 m/s" in stdout
    for png in ("fig6_optimum_vs_speed.png", "fig5_feasibility_V0.40.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "0.40" in stdout
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def test_run_opt_script_results_do_not_depend_on_workers(tmp_path):
    """scripts/run_opt.py gives the same table with one process and with a pool of two."""
    tables = []
    for workers in ("1", "2"):
        out = tmp_path / f"w{workers}"
        subprocess.run(
            [sys.executable, str(ROOT / "scripts" / "run_opt.py"), "--speeds", "0.3,0.9",
             "--out", str(out), "--workers", workers, "--quiet", "--no-plots"],
            check=True, capture_output=True, text=True,
        )  # fmt: skip
        tables.append(json.loads((out / "optimal_gaits.json").read_text()))
    assert tables[0] == tables[1]


def test_python_m_gaitplan_reports_errors_without_traceback():
    """`python -m gaitplan` runs the same CLI; an expected error exits 2 with one line."""
    p = subprocess.run(
        [sys.executable, "-m", "gaitplan", "evaluate", "--speed", "0.4", "--step-length",
         "0.3", "--com-height", "0.1"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert p.returncode == 2
    assert "com_height" in p.stderr and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
