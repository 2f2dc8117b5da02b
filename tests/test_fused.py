"""The fused compiled scorer (gaitplan/scoring/fused.py) against the numpy pipeline and
against the per-sample Pinocchio reference path.

Both pipelines are independent implementations of the same model: the kernel
loops over samples in compiled code, the numpy pipeline works on arrays (and its
kinematics="reference" variant solves the IK with Pinocchio per sample).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from gaitplan import kernels
from gaitplan.scoring import fused
from gaitplan.scoring.fused import fused_inputs, numpy_pipeline
from gaitplan.scoring.problem import Problem
from gaitplan.search.optimizer import default_bounds

pytestmark = pytest.mark.skipif(not kernels.available(), reason="numba is not installed")

SPEEDS = (0.1, 0.4, 1.0, 2.0)


def _paper() -> Problem:
    """The paper robot under the paper's model, the one the kernel covers."""
    return Problem().with_options(model="paper")


def _box_sample(problem: Problem, k: int, seed: int):
    bounds = default_bounds(problem)
    rng = np.random.default_rng(seed)
    return rng.uniform(*bounds.step_length, k), rng.uniform(*bounds.com_height, k)


def _assert_same_scores(a, b, rtol=1e-9, atol=1e-9):
    np.testing.assert_array_equal(np.isnan(a.msr), np.isnan(b.msr))
    np.testing.assert_allclose(a.msr, b.msr, rtol=rtol, atol=0, equal_nan=True)
    np.testing.assert_allclose(a.energy, b.energy, rtol=rtol, atol=0, equal_nan=True)
    np.testing.assert_array_equal(a.feasible, b.feasible)
    assert list(a.worst) == list(b.worst)
    for n in a.worst:
        np.testing.assert_allclose(a.worst[n], b.worst[n], rtol=0, atol=atol, err_msg=n)
        np.testing.assert_allclose(a.margin[n], b.margin[n], rtol=0, atol=atol, err_msg=n)
        np.testing.assert_array_equal(a.ok[n], b.ok[n], err_msg=n)


@pytest.fixture(scope="module")
def talos():
    from gaitplan.robot.descriptions import robot_description

    return robot_description("talos").problem().with_options(model="paper")


@pytest.mark.parametrize(
    ("robot", "changes"),
    [
        ("paper", {}),
        ("paper", {"method": "fixed"}),
        ("paper", {"regeneration": False}),
        ("paper", {"force_convention": "as_printed", "coefficients": "as_printed"}),
        ("talos", {}),
    ],
)
def test_fused_scores_equal_the_numpy_pipeline_over_the_search_box(robot, changes, talos):
    """MSR, energy, every constraint's worst value, margin and verdict, and feasibility of
    the kernel equal the numpy pipeline's to 1e-9 for random candidates over the search box
    at speeds 0.1 .. 2 m/s (the paper robot with each model option, and Talos)."""
    problem = (talos if robot == "talos" else _paper()).with_options(**changes)
    assert fused_inputs(problem) is not None
    for j, speed in enumerate(SPEEDS):
        S, z = _box_sample(problem, 60, seed=j)
        fast = problem.score(speed, S, z)
        with numpy_pipeline():
            ref = problem.score(speed, S, z)
        _assert_same_scores(fast, ref)
        assert np.isfinite(fast.msr).sum() > 5  # the sample holds reachable candidates
        np.testing.assert_allclose(
            problem.reach_margin(speed, S, z), ref.margin["geometry"], rtol=0, atol=1e-12
        )


def test_fused_scores_equal_the_per_sample_pinocchio_reference():
    """The kernel's MSR equals the per-sample Pinocchio path's (numerical IK, Jacobians,
    tau = J^T F) to 1e-9 relative, on feasible and infeasible reachable candidates."""
    problem = _paper()
    reference = problem.with_options(kinematics="reference")
    S = np.array([0.1, 0.3, 0.5, 0.25])
    z = np.array([0.6, 0.65, 0.7, 0.8])
    for speed in (0.4, 1.2):
        fast = problem.score(speed, S, z)
        ref = reference.score(speed, S, z)
        assert np.isfinite(ref.msr).all()
        np.testing.assert_allclose(fast.msr, ref.msr, rtol=1e-9, atol=0)
        for n in fast.worst:
            np.testing.assert_allclose(fast.worst[n], ref.worst[n], rtol=0, atol=1e-9)


def test_a_candidate_scores_the_same_alone_and_in_a_batch():
    """Each candidate's scores do not depend on the batch it is scored in."""
    problem = _paper()
    S, z = _box_sample(problem, 12, seed=7)
    batch = problem.score(0.6, S, z)
    for k in range(len(S)):
        alone = problem.score(0.6, S[k : k + 1], z[k : k + 1])
        assert alone.msr[0] == pytest.approx(batch.msr[k], rel=1e-14, nan_ok=True)
        for n in batch.worst:
            assert alone.worst[n][0] == pytest.approx(batch.worst[n][k], abs=1e-14, nan_ok=True)


def test_problems_the_kernel_does_not_cover_use_the_numpy_pipeline():
    """Natural-ZMP patterns, the Pinocchio reference and a custom constraint list do not
    go through the kernel (they still score)."""
    from gaitplan.scoring.constraints import DEFAULT_CONSTRAINTS

    base = _paper()
    for problem in (
        base.with_options(method="natural1"),
        base.with_options(kinematics="reference"),
        base.replace(constraints=DEFAULT_CONSTRAINTS[:3]),
    ):
        assert fused_inputs(problem) is None
        assert problem.score(0.4, [0.2], [0.7]).msr.shape == (1,)


def test_without_numba_the_numpy_pipeline_runs_and_says_so_once(monkeypatch):
    """Where numba cannot be imported, scoring falls back to the numpy pipeline with one
    FastPathWarning per process, and the scores are the same."""
    problem = _paper()
    S, z = np.array([0.2, 0.3]), np.array([0.7, 0.75])
    expected = problem.score(0.5, S, z)
    monkeypatch.setattr(kernels, "available", lambda: False)
    monkeypatch.setattr(kernels, "_NOTED", False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        first = problem.score(0.5, S, z)
        problem.score(0.5, S, z)
    notes = [w for w in caught if issubclass(w.category, kernels.FastPathWarning)]
    assert len(notes) == 1 and "numba" in str(notes[0].message)
    _assert_same_scores(first, expected)


def test_bad_candidates_raise_the_numpy_pipelines_errors():
    """A non-finite or non-positive S or z_c is refused with the same ParameterError as
    before (the kernel defers to the validating numpy path)."""
    from gaitplan.exceptions import ParameterError

    problem = _paper()
    for S, z in (([np.nan], [0.7]), ([0.2], [-0.7]), ([0.0], [0.7])):
        with pytest.raises(ParameterError):
            problem.score(0.4, S, z)
    assert fused.compile_seconds() is None or fused.compile_seconds() >= 0


def test_the_optimum_is_the_numpy_pipelines():
    """The optimiser finds the same optimum (S*, z_c* to 1e-4 m, J* to 1e-6) through the
    kernel as through the numpy pipeline, at two of the main job's speeds."""
    from gaitplan.search.optimizer import optimize

    problem = _paper()
    for speed in (0.4, 1.7):
        fast = optimize(problem, speed, keep_result=False)
        with numpy_pipeline():
            ref = optimize(problem, speed, keep_result=False)
        assert fast.step_length == pytest.approx(ref.step_length, abs=1e-4)
        assert fast.com_height == pytest.approx(ref.com_height, abs=1e-4)
        assert fast.msr == pytest.approx(ref.msr, rel=1e-6)
        assert fast.binding == ref.binding
