"""examples/bring_your_own_urdf.py as a new user runs it: from any folder, and with a bad path."""

import ast
import math
import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "bring_your_own_urdf.py"


def _run(cwd, *argv):
    return subprocess.run([sys.executable, str(EXAMPLE), *argv], cwd=cwd, capture_output=True,
                          text=True, timeout=600)  # fmt: skip


def test_the_example_runs_from_another_folder(tmp_path):
    """Its default URDF is the repository's paper robot wherever it is run from: it prints
    the MSR of one gait and the optimum at 0.5 m/s, a feasible gait inside the robot's reach."""
    p = _run(tmp_path)
    assert p.returncode == 0, p.stderr
    first, second = p.stdout.splitlines()[:2]
    opt = ast.literal_eval(second)
    assert math.isfinite(float(first))
    assert opt["feasible"] and opt["speed"] == 0.5 and 0 < opt["msr"] < math.inf


def test_a_missing_urdf_is_one_line_and_exit_2(tmp_path):
    p = _run(tmp_path, "no_such_robot.urdf")
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.splitlines() == [
        "bring_your_own_urdf.py: error: no_such_robot.urdf: no such file"
    ], p.stderr
