"""scripts/bench.py: its fair per-sample Pinocchio loop computes the fast path's MSR."""

from __future__ import annotations

import importlib.util
from dataclasses import replace
from pathlib import Path

import pytest

from gaitplan.scoring.problem import ModelOptions, Problem

BENCH = Path(__file__).resolve().parents[1] / "scripts" / "bench.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("lossy", [False, True])
def test_fair_loop_gives_the_fast_paths_msr(bench, paper_robot, lossy):
    """The loop (per sample one computeJointJacobians, a 6x6 solve per leg for qdot and
    tau = J^T [w F; 0]) gives the MSR of the vectorised closed form to 1e-9, with regeneration
    and F_v = 0 (heat only) and with F_v > 0 and no regeneration, where qdot matters."""
    problem = Problem(robot=paper_robot, options=ModelOptions(model="paper"))  # the loop's
    if lossy:
        problem = problem.replace(motors=replace(problem.motors, F_v=1e-4)).with_options(
            regeneration=False
        )
    for V, S, z in ((0.8, 0.3, 0.7), (0.4, 0.15, 0.8)):
        fast = float(problem.score(V, [S], [z]).msr[0])
        assert bench.fair_loop(problem, V, S, z)() == pytest.approx(fast, rel=bench.FAIR_LOOP_RTOL)


@pytest.mark.parametrize("robot", ["paper", "talos"])
def test_physical_fair_loop_gives_the_fast_paths_msr(bench, paper_robot, robot):
    """The physical model's loop (per sample pin.rnea for the generalised forces, the ground
    wrench of its base rows shared by the soles, tau = rnea[legs] - sum J^T f with frame
    Jacobians, then the drive model) gives the fast path's MSR to 1e-9: on Talos (legs with
    mass, in SSP and DSP) and on the paper's robot (massless legs)."""
    if robot == "talos":
        from gaitplan.robot.descriptions import builtin_robots

        problem = builtin_robots()["talos"].problem()
        _, hi = problem.com_height_range()
        V, S, z = 0.5, 0.25, hi - 0.1
    else:
        problem = Problem(robot=paper_robot)
        V, S, z = 0.4, 0.12, 0.83
    assert problem.physical
    fast = float(problem.score(V, [S], [z]).msr[0])
    assert bench.physical_fair_loop(problem, V, S, z)() == pytest.approx(
        fast, rel=bench.FAIR_LOOP_RTOL
    )


def test_the_threads_keys_score_as_one_thread_does(bench):
    """bench_threads times the batched calls on the default threads, after checking that
    a batch split between them scores as on one thread (it raises otherwise)."""
    out = bench.bench_threads(1, batch=8)
    assert out["threads"] >= 1 and out["threads_batch"] == 8
    assert out["candidate_threads_ms"] > 0 and out["physical_talos_candidate_threads_ms"] > 0
    assert out["threads_speedup"] > 0 and out["physical_talos_threads_speedup"] > 0
