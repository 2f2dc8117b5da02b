"""Design sweeps (gaitplan sweep): parameter paths, the store, executors, faults, bad input.

Sweeps that start worker processes run as real subprocesses (``python -m
gaitplan sweep``), synchronised on their progress lines, never on sleeps.
"""

from __future__ import annotations

import csv
import functools
import os
import re
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import psutil
import pytest
from children import sigint_as_at_a_terminal

from gaitplan.cli import main
from gaitplan.sweeps.design import RowResult, design_problem, load_design
from gaitplan.sweeps.executors import process_pool
from gaitplan.sweeps.store import STORE_NAME, SweepStore
from gaitplan.sweeps.sweep import run_sweep

ROOT = Path(__file__).resolve().parents[1]
#: Two gear ratios x two speeds: four optimisations. (150, 0.8 m/s) is a row whose MSR
#: moves by 6e-11 when BLAS runs on two threads instead of one (as on a Dask worker).
DESIGN = """\
robot = "paper"
speeds = [0.4, 0.8]
eta = [0.6]
[vary]
"motors.n" = [100, 150]
"""
#: Seconds any subprocess sweep may take before the test fails (a bound, not a sync).
BOUND = 240
#: The executor factory that runs every row in this process.
IN_PROCESS = functools.partial(process_pool, 1)
_PROGRESS = re.compile(r"\] (\d+)/(\d+) rows")


def _write(folder: Path, text: str, name: str = "design.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def _sweep_cmd(design: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "gaitplan", "sweep", str(design), "--out", str(out),
            "--no-plots", *extra]  # fmt: skip


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    return env


def _store_rows(out: Path) -> list[tuple]:
    """(key, msr, step_length, com_height, worker) of every stored row."""
    db = sqlite3.connect(out / STORE_NAME)
    try:
        return db.execute(
            "SELECT key, msr, step_length, com_height, worker FROM rows ORDER BY key"
        ).fetchall()
    finally:
        db.close()


def _csv(out: Path) -> list[dict]:
    with open(out / "sweep.csv", newline="") as f:
        return list(csv.DictReader(f))


def _assert_same_values(rows: list[tuple], reference: list[tuple]) -> None:
    """Same keys, each once, and MSR, S*, z_c* equal to 1e-12 (NULL, infeasible, alike)."""
    keys = [r[0] for r in rows]
    assert len(keys) == len(set(keys)), "a row is stored twice"
    assert keys == [r[0] for r in reference]
    for got, ref in zip(rows, reference, strict=True):
        for a, b in zip(got[1:4], ref[1:4], strict=True):
            assert (a is None and b is None) or abs(a - b) <= 1e-12 * max(1.0, abs(b)), (got, ref)


def _start(cmd: list[str]) -> subprocess.Popen:
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=_env(), cwd=ROOT, preexec_fn=sigint_as_at_a_terminal)  # fmt: skip


def _wait_for_rows(proc: subprocess.Popen, n: int) -> list[str]:
    """Read the sweep's progress lines until ``n`` rows are done; returns the lines read."""
    lines = []
    for line in proc.stderr:
        lines.append(line)
        m = _PROGRESS.search(line)
        if m and int(m.group(1)) >= n:
            return lines
    raise AssertionError(f"the sweep ended before {n} rows: {''.join(lines)}")


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> tuple[Path, list[tuple]]:
    """The design swept in this process (no pool): (design file, stored rows); its output
    folder is design_file.parent / "out" (read or copied, never changed)."""
    folder = tmp_path_factory.mktemp("reference")
    design_file = _write(folder, DESIGN)
    out = folder / "out"
    result = run_sweep(load_design(design_file), out, IN_PROCESS, progress=False, plots=False)
    assert result.total == result.computed == 4
    return design_file, _store_rows(out)


# -- parameter paths and keys (no optimisation) ---------------------------------------------


def test_paths_set_what_they_name(tmp_path):
    """motors.n sets every leg joint, motors.<joint>.n one joint (overriding it), and
    geometry.l_thigh the generated robot's thigh (its leg length is thigh + shank)."""
    design = load_design(_write(tmp_path, """\
speeds = [0.5]
[vary]
"motors.n" = [80]
"motors.left_knee.n" = [160]
"geometry.l_thigh" = [0.27]
"""))  # fmt: skip
    problem, _ = design_problem(design.context, design.points()[0], 0.6)
    ratios = dict(zip(problem.joint_names, (m.n for m in problem.motors), strict=True))
    assert ratios.pop("left_knee") == 160.0
    assert set(ratios.values()) == {80.0}
    for leg in problem.robot.legs.values():
        assert leg.length == pytest.approx(0.27 + 0.3, abs=1e-12)


def test_row_keys_depend_on_settings_not_spelling(tmp_path):
    """The same settings give the same keys (50 or 50.0, l_thigh or thigh, a default
    given explicitly); another value of any setting gives another key."""

    def keys(text: str) -> list[str]:
        return [r.key for r in load_design(_write(tmp_path, text)).rows()]

    base = keys('speeds = [0.5]\n[vary]\n"motors.n" = [50]\n"geometry.l_thigh" = [0.3]\n')
    assert base == keys(
        'speeds = [0.5]\nmu = 0.5\n[vary]\n"motors.n" = [50.0]\n"geometry.thigh" = [0.3]\n'
    )
    assert base != keys('speeds = [0.5]\n[vary]\n"motors.n" = [51]\n"geometry.l_thigh" = [0.3]\n')
    assert base != keys(
        'speeds = [0.5]\nmu = 0.6\n[vary]\n"motors.n" = [50]\n"geometry.l_thigh" = [0.3]\n'
    )


# -- executors ------------------------------------------------------------------------------


@pytest.mark.parametrize("executor", ["processes", "dask"])
def test_executors_give_the_same_rows_though_a_worker_is_killed(tmp_path, reference, executor):
    """A process pool and a Dask LocalCluster of 2 workers, one worker of which is killed
    (SIGKILL, by its PID) once it has finished a row, mid-sweep: the sweep completes, every
    row stored once, with the same MSR, S* and z_c* (to 1e-12) as the sweep in one process;
    the CSV has the contract's columns, one row per design x speed x eta."""
    design_file, ref = reference
    out = tmp_path / "out"
    proc = _start(_sweep_cmd(design_file, out, "--executor", executor, "--workers", "2"))
    try:
        _wait_for_rows(proc, 1)
        killed = _store_rows(out)[0][4]
        worker = int(killed.rsplit(":", 1)[1])
        children = {c.pid for c in psutil.Process(proc.pid).children(recursive=True)}
        assert worker in children, "the row's worker is not a child of the sweep"
        os.kill(worker, signal.SIGKILL)
        _, err = proc.communicate(timeout=BOUND)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    rows = _store_rows(out)
    _assert_same_values(rows, ref)
    # the killed worker finished only the row seen before the kill; new workers did the rest
    assert [r[4] for r in rows].count(killed) == 1
    table = _csv(out)
    assert list(table[0]) == [
        "motors.n", "speed", "eta", "step_length", "com_height", "msr", "feasible", "binding",
        "message",
    ]  # fmt: skip
    assert sorted((float(r["motors.n"]), float(r["speed"])) for r in table) == [
        (100.0, 0.4), (100.0, 0.8), (150.0, 0.4), (150.0, 0.8)
    ]  # fmt: skip


def test_interrupted_sweep_resumes_without_loss_or_repeats(tmp_path, reference):
    """SIGINT mid-sweep stops it (exit 130) with the finished rows stored; the same
    command again completes it: every row once, values equal to an uninterrupted run."""
    design_file, ref = reference
    out = tmp_path / "out"
    cmd = _sweep_cmd(design_file, out, "--workers", "2")
    proc = _start(cmd)
    try:
        _wait_for_rows(proc, 1)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=BOUND)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "run the same command again" in err
    assert 1 <= len(_store_rows(out)) < len(ref)
    assert not (out / "sweep.csv").exists()
    p = subprocess.run(cmd, capture_output=True, text=True, env=_env(), cwd=ROOT, timeout=BOUND)
    assert p.returncode == 0, p.stderr
    _assert_same_values(_store_rows(out), ref)


def test_changed_design_computes_only_new_rows(tmp_path, reference):
    """Adding a speed to a finished sweep (a copy of the reference's) computes only the rows
    of that speed."""
    design_file, ref = reference
    out = tmp_path / "out"
    shutil.copytree(design_file.parent / "out", out)
    more = _write(tmp_path, DESIGN.replace("[0.4, 0.8]", "[0.4, 0.8, 0.6]"), "more.toml")
    second = run_sweep(load_design(more), out, IN_PROCESS, progress=False, plots=False)
    assert (second.skipped, second.computed) == (4, 2)
    rows = _store_rows(out)
    assert len(rows) == len(second.rows) == 6
    old = {r[0] for r in ref}
    _assert_same_values([r for r in rows if r[0] in old], ref)


# -- bad input ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('speeds = [0.5]\n[vary]\n"motors.gear" = [50]\n', "allowed: motors.<field>"),
        ('speeds = [0.5]\n[vary]\n"motors.n" = []\n', "empty list"),
        ("speeds = []\n", "empty list"),
        ('speeds = [0.5]\n[vary]\n"motors.n" = [-1]\n', "n = -1"),
        ('robot = "talos"\nspeeds = [0.5]\n[vary]\n"geometry.l_thigh" = [0.3]\n', "allowed"),
    ],
)
def test_bad_design_is_refused_before_any_work(tmp_path, capsys, text, message):
    """An unknown path (naming the allowed ones), an empty list, a bad value: exit 2,
    one line naming it, and no output folder."""
    design = _write(tmp_path, text)
    out = tmp_path / "out"
    assert main(["sweep", str(design), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert not out.exists()


def test_scheduler_that_does_not_answer(tmp_path, reference):
    """--scheduler on a loopback port nobody listens on: a clear error within the timeout,
    exit 2, no traceback."""
    design_file, _ = reference
    with socket.socket() as s:  # a port that was free a moment ago and is closed now
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    p = subprocess.run(
        _sweep_cmd(design_file, tmp_path / "out", "--executor", "dask", "--scheduler", address,
                   "--timeout", "2"),
        capture_output=True, text=True, env=_env(), cwd=ROOT, timeout=BOUND,
    )  # fmt: skip
    assert p.returncode == 2
    assert address in p.stderr and "no Dask scheduler answered" in p.stderr
    assert "Traceback" not in p.stderr
    assert not (tmp_path / "out").exists()


def test_store_of_another_design_is_refused(tmp_path, capsys):
    """An out dir holding the store of a design that varies other parameters: refused
    (exit 2), its store left as it was."""
    out = tmp_path / "out"
    other_text = 'speeds = [0.5]\n[vary]\n"motors.K_t" = [0.02]\n'
    other = load_design(_write(tmp_path, other_text, "a.toml"))
    row = other.rows()[0]
    with SweepStore(out, other) as store:  # one (made-up, infeasible) row stored
        nan = float("nan")
        store.add([row], [RowResult(row.key, nan, nan, nan, False, (), "", 0, 0.0, "test:0")])
    before = (out / STORE_NAME).read_bytes()
    design = _write(tmp_path, 'speeds = [0.5]\n[vary]\n"motors.n" = [50]\n', "b.toml")
    assert main(["sweep", str(design), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "holds a sweep of another design" in err and "motors.K_t" in err
    assert (out / STORE_NAME).read_bytes() == before


def test_dask_missing_names_the_install_command(monkeypatch):
    """Without dask[distributed] the Dask executor fails with the command that installs it."""
    from gaitplan.exceptions import ClusterError
    from gaitplan.sweeps.executors import dask_executor

    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(ClusterError, match=r"pip install 'gaitplan\[dask\]'"):
        with dask_executor(workers=1):
            pass


def test_readme_design_is_the_example_file(tmp_path):
    """The README's design file is examples/sweep_gear_thigh.toml: the same rows."""
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## Design sweeps") :]
    block = section[section.index("```toml\n") + 8 :]
    readme_design = _write(tmp_path, block[: block.index("```")], "readme.toml")
    example = ROOT / "examples" / "sweep_gear_thigh.toml"
    assert [r.key for r in load_design(readme_design).rows()] == [
        r.key for r in load_design(example).rows()
    ]


def test_parquet_holds_the_csv_table(reference):
    """Where pyarrow is installed, sweep.parquet has the CSV's columns and the same values."""
    pq = pytest.importorskip("pyarrow.parquet")
    out = reference[0].parent / "out"
    table = pq.read_table(out / "sweep.parquet").to_pylist()
    rows = _csv(out)
    assert [list(r) for r in table] == [list(r) for r in rows]
    for got, want in zip(table, rows, strict=True):
        assert got["feasible"] is (want["feasible"] == "True")
        assert got["binding"] == want["binding"]
        for column in ("motors.n", "speed", "eta", "step_length", "com_height", "msr"):
            if want[column] == "":  # an infeasible row (the physical model's limits)
                assert got[column] is None or got[column] != got[column]
            else:
                assert got[column] == float(want[column])


def test_summary_cost_top_speed_and_pareto_front(tmp_path):
    """On a made-up table: the cheapest design at every speed has cost 1, costs are MSR
    ratios to the best at each speed, top speed is the fastest feasible one; no front
    design is dominated and every other design is dominated by a front one. The three
    plots are written."""
    from gaitplan.sweeps.summary import format_summary, summarize
    from gaitplan.viz.sweep_plots import plot_sweep_summary

    design = load_design(
        _write(tmp_path, 'speeds = [0.5, 1.0]\n[vary]\n"motors.n" = [1, 2, 3, 4]\n')
    )
    msr = {
        1.0: (1.0, 0.5),
        2.0: (2.0, None),
        3.0: (1.5, 1.0),
        4.0: (None, None),
    }  # None: infeasible
    rows = [
        {"motors.n": n, "speed": v, "eta": 0.6, "msr": m if m is not None else float("nan"),
         "feasible": m is not None}
        for n, ms in msr.items() for v, m in zip((0.5, 1.0), ms, strict=True)
    ]  # fmt: skip
    s = {d.point[0]: d for d in summarize(design, rows)}
    assert s[1.0].cost == 1.0 and s[1.0].top_speed == 1.0
    assert s[2.0].cost == 2.0 and s[2.0].top_speed == 0.5
    assert s[3.0].cost == pytest.approx((1.5 + 2.0) / 2) and s[3.0].top_speed == 1.0
    assert np.isnan(s[4.0].cost) and np.isnan(s[4.0].top_speed)
    walking = [d for d in s.values() if np.isfinite(d.cost)]

    def dominates(a, b):
        return (a.top_speed >= b.top_speed and a.cost <= b.cost) and (
            a.top_speed > b.top_speed or a.cost < b.cost
        )

    for d in walking:
        beaten = any(dominates(o, d) for o in walking)
        assert d.pareto is not beaten
    assert [d.point[0] for d in walking if d.pareto] == [1.0]
    assert "never feasible" in format_summary(list(s.values()))
    for path in plot_sweep_summary(list(s.values()), tmp_path):
        assert path.stat().st_size > 0


def test_robot_description_file_is_resolved_and_fingerprinted(tmp_path):
    """robot = a description file relative to the design file: resolved to an absolute path
    (workers elsewhere find it), and its content (TOML and URDF) is part of every row key."""
    design_file = _write(
        tmp_path, f'robot = "{os.path.relpath(ROOT / "robots" / "paper.toml", tmp_path)}"\n'
        'speeds = [0.5]\n[vary]\n"motors.left_knee.n" = [120]\n'
    )  # fmt: skip
    design = load_design(design_file)
    assert Path(design.context.robot) == (ROOT / "robots" / "paper.toml").resolve()
    assert set(design.fingerprint) >= {"description_sha256", "urdf_sha256"}
    problem, _ = design_problem(design.context, design.points()[0], 0.6)
    assert problem.motors[problem.joint_names.index("left_knee")].n == 120.0


def test_tasks_carry_no_robot_and_workers_load_each_robot_once(tmp_path):
    """What travels with a task (the sweep context and a row) is small next to a pickled
    robot model, and a process builds each geometry's robot once: two gear ratios share
    one robot object, another thigh length gets its own."""
    import pickle

    from gaitplan.sweeps.sweep import CONTEXT_KEY, RowJob

    design = load_design(_write(tmp_path, """\
speeds = [0.5]
[vary]
"geometry.l_thigh" = [0.28, 0.29]
"motors.n" = [90, 110]
"""))  # fmt: skip
    task = pickle.dumps((design.context, RowJob(CONTEXT_KEY, design.rows()[0])))
    (a, _), (b, _), (c, _) = (design_problem(design.context, p, 0.6) for p in design.points()[:3])
    assert len(task) < len(pickle.dumps(a.robot)) / 10
    assert a.robot is b.robot and a.robot is not c.robot
    assert [m.n for m in a.motors][:1] == [90.0] and [m.n for m in b.motors][:1] == [110.0]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--executor", "dask", "--scheduler", "no address"], "give tcp://HOST:PORT"),
        (["--scheduler", "tcp://127.0.0.1:8786"], "needs --executor dask"),
        (["--executor", "dask", "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"], "workers"),
    ],
)
def test_bad_executor_options_are_refused(tmp_path, capsys, argv, message):
    """A malformed scheduler address, --scheduler without Dask, --workers with a scheduler:
    exit 2 with one line naming it, nothing written."""
    design = _write(tmp_path, 'speeds = [0.5]\n[vary]\n"motors.n" = [50]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(design), "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert not out.exists()
