"""A sweep row the model refuses is an answer for that row, not the end of the sweep."""

from __future__ import annotations

import csv
import functools
import math

from gaitplan.sweeps.design import load_design
from gaitplan.sweeps.executors import process_pool
from gaitplan.sweeps.sweep import run_sweep

#: The short thigh's legs cannot reach z_min = 0.7 m, so its row has no search box;
#: the long thigh's row is an ordinary optimisation.
DESIGN = """\
robot = "paper"
model = "paper"
speeds = [0.4]
eta = [0.6]
z_min = 0.7
[vary]
"geometry.l_thigh" = [0.3, 0.1]
"""


def test_a_refused_row_is_infeasible_with_its_reason_and_the_others_complete(tmp_path):
    (tmp_path / "design.toml").write_text(DESIGN)
    design = load_design(tmp_path / "design.toml")
    run_sweep(design, tmp_path / "out", functools.partial(process_pool, 1),
              progress=False, plots=False)  # fmt: skip
    with open(tmp_path / "out" / "sweep.csv", newline="") as f:
        rows = {float(r["geometry.l_thigh"]): r for r in csv.DictReader(f)}
    assert set(rows) == {0.3, 0.1}
    short, long = rows[0.1], rows[0.3]
    assert short["feasible"].lower() in ("false", "0")
    assert "com_height" in short["message"]
    assert long["feasible"].lower() in ("true", "1")
    # The feasible row's optimum lies inside the box the user gave.
    assert float(long["com_height"]) >= 0.7 - 1e-12
    assert math.isfinite(float(long["msr"])) and float(long["msr"]) > 0
