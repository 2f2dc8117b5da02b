"""The physical model's fused kernel (gaitplan/kernels/physical.py via gaitplan/scoring/fused.py)
against the numpy pipeline and the per-sample Pinocchio reference.

The numpy pipeline (gaitplan/scoring/dynamics.py ``whole_body_dynamics``) and the
kernel are independent implementations of the same model: arrays over all samples
with LU-solved sole Jacobians there, a compiled loop per sample with the closed
form's derivatives here. ``kinematics="reference"`` is a third: Pinocchio's
``rnea``, frame Jacobians and ``centerOfMass`` per sample.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gaitplan import kernels
from gaitplan.robot.biped import Robot
from gaitplan.scoring import fused
from gaitplan.scoring.fused import PhysicalInputs, fused_inputs, numpy_pipeline
from gaitplan.scoring.problem import Problem
from gaitplan.search.optimizer import default_bounds

pytestmark = pytest.mark.skipif(not kernels.available(), reason="numba is not installed")


@pytest.fixture(scope="module")
def problems() -> dict[str, Problem]:
    """The paper robot (massless legs), its anthropometric variant and Talos (legs with
    mass), under the physical model (the default)."""
    from gaitplan.robot.descriptions import robot_description
    from gaitplan.robot.urdf import paper_biped_urdf

    return {
        "paper": Problem(),
        "anthropometric": Problem(Robot.from_urdf(paper_biped_urdf(anthropometric=True))),
        "talos": robot_description("talos").problem(),
    }


def _sample(problem: Problem, k: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """k candidates: half uniform over the search box, half near the top of the legs' reach
    (z_c within 2 cm of the highest standing height, where GC and the IK bind)."""
    bounds = default_bounds(problem)
    rng = np.random.default_rng(seed)
    half = k // 2
    S = rng.uniform(*bounds.step_length, k)
    bottom, top = problem.com_height_range()  # (the box may reach below where legs stand)
    z = rng.uniform(max(bounds.com_height[0], bottom), bounds.com_height[1], k)
    S[half:] = rng.uniform(bounds.step_length[0], 0.5 * bounds.step_length[1], k - half)
    z[half:] = rng.uniform(top - 0.02, top, k - half)
    return S, z


def _assert_same(a, b, rtol: float = 1e-9) -> None:
    """MSR, energy, feasibility and every constraint's worst value, margin and verdict."""
    np.testing.assert_array_equal(np.isnan(a.msr), np.isnan(b.msr))
    np.testing.assert_allclose(a.msr, b.msr, rtol=rtol, atol=0, equal_nan=True)
    np.testing.assert_allclose(a.energy, b.energy, rtol=rtol, atol=0, equal_nan=True)
    np.testing.assert_array_equal(a.feasible, b.feasible)
    assert list(a.worst) == list(b.worst)
    for n in a.worst:
        np.testing.assert_allclose(a.worst[n], b.worst[n], rtol=rtol, atol=1e-9, err_msg=n)
        np.testing.assert_allclose(a.margin[n], b.margin[n], rtol=rtol, atol=1e-9, err_msg=n)
        np.testing.assert_array_equal(a.ok[n], b.ok[n], err_msg=n)


@pytest.mark.parametrize(
    ("robot", "speed"), [("paper", 0.4), ("paper", 0.7), ("anthropometric", 0.4), ("talos", 0.3)]
)
def test_kernel_equals_the_numpy_pipeline(problems, robot, speed):
    """Over a seeded sample of the search box and near the legs' reach, the kernel gives the
    numpy pipeline's MSR, energy, feasibility and every constraint's worst value, margin and
    verdict (GC, SC, FFL, YML lumped or on the multibody wrenches, joint and drive limits) to
    1e-9; candidates pruned by GC and candidates with a motion are both in the sample."""
    problem = problems[robot]
    assert isinstance(fused_inputs(problem), PhysicalInputs)
    S, z = _sample(problem, 16, seed=int(10 * speed))
    fast = problem.score(speed, S, z)
    with numpy_pipeline():
        ref = problem.score(speed, S, z)
    _assert_same(fast, ref)
    moving = np.isfinite(ref.msr)
    assert 3 <= moving.sum() < len(S)
    np.testing.assert_allclose(
        problem.reach_margin(speed, S, z), ref.margin["geometry"], rtol=0, atol=1e-12
    )


def test_kernel_equals_the_numpy_pipeline_on_feasible_gaits(problems):
    """Near each robot's optimum (feasible gaits, every limit judged on a real motion) the
    kernel and the numpy pipeline agree as everywhere."""
    cases = {
        "paper": (0.4, [0.1, 0.14, 0.2], [0.82, 0.8, 0.78]),
        "talos": (0.3, [0.14, 0.18, 0.22], [0.92, 0.9, 0.88]),
    }
    for robot, (speed, S, z) in cases.items():
        problem = problems[robot]
        fast = problem.score(speed, S, z)
        with numpy_pipeline():
            ref = problem.score(speed, S, z)
        _assert_same(fast, ref)
        assert np.isfinite(ref.msr).all()


def test_kernel_equals_the_per_sample_pinocchio_reference(problems):
    """Talos: the kernel's MSR and verdicts equal the per-sample Pinocchio path's (rnea,
    frame Jacobians, centerOfMass; Newton IK per sample) to 1e-8."""
    talos = problems["talos"]
    reference = talos.with_options(kinematics="reference", n_samples=16)
    fast = talos.with_options(n_samples=16)
    S, z = [0.25], [0.85]
    a, b = fast.score(0.5, S, z), reference.score(0.5, S, z)
    assert isinstance(fused_inputs(fast), PhysicalInputs) and fused_inputs(reference) is None
    assert np.isfinite(b.msr).all()
    np.testing.assert_allclose(a.msr, b.msr, rtol=1e-8)
    for n in a.worst:
        np.testing.assert_allclose(a.worst[n], b.worst[n], rtol=1e-8, atol=1e-9, err_msg=n)
        assert a.ok[n][0] == b.ok[n][0], n


def test_a_lone_candidate_scores_as_in_a_batch(problems):
    """Each candidate's scores do not depend on the batch it is scored in."""
    for robot in ("paper", "talos"):
        problem = problems[robot]
        S, z = _sample(problem, 6, seed=3)
        batch = problem.score(0.4, S, z)
        for k in range(len(S)):
            alone = problem.score(0.4, S[k : k + 1], z[k : k + 1])
            assert alone.msr[0] == pytest.approx(batch.msr[k], rel=1e-14, nan_ok=True)
            assert alone.feasible[0] == batch.feasible[k]
            for n in batch.worst:
                assert alone.worst[n][0] == pytest.approx(batch.worst[n][k], abs=1e-14, nan_ok=True)


@pytest.mark.parametrize(
    ("robot", "speed"), [("anthropometric", 0.8), ("talos", 0.3), ("talos", 1.0)]
)
def test_the_lanes_pass_equals_the_scalar_pass_to_the_bit(problems, robot, speed):
    """The whole-body pass run four candidates at a time in SIMD lanes (physical_lanes) gives
    every output of the scalar pass that a lone candidate takes, to the bit: MSR, energy,
    status and every worst value and time; over a sample with pruned and moving candidates
    (more than one group of four, and a last group of fewer), with every pass to its end and
    with the passes cut short at the first violation (lanes ending at other samples), with and
    without regeneration."""
    from gaitplan.kernels import physical_lanes

    layout = fused.physical_layout
    problem = problems[robot]
    inputs = fused_inputs(problem)
    jp = inputs.arrays[layout._ARG_JP - 3]  # (after V, S, z_c)
    assert physical_lanes.eligible(inputs.arrays[1], jp.shape[1])
    S, z = _sample(problem, 24, seed=int(10 * speed))
    status = {}
    for stop, regeneration in [(inputs.never_stop, True), (inputs.stop_when_infeasible, True),
                               (inputs.never_stop, False)]:  # fmt: skip
        run = dataclasses.replace(inputs, regeneration=regeneration)
        batch = fused._run_physical(run, speed, S, z, False, stop)
        alone = np.vstack(
            [fused._run_physical(run, speed, S[k : k + 1], z[k : k + 1], False, stop)
             for k in range(len(S))]
        )  # fmt: skip
        np.testing.assert_array_equal(batch, alone)
        status[stop is inputs.never_stop] = batch[:, layout.STATUS]
    moving = (status[True] == layout.OK).sum()
    assert moving > physical_lanes.LANES, status
    assert (status[False] == layout.STOPPED).any(), status


def test_the_general_chain_equals_the_canonical_one(problems):
    """The kernel's general forward kinematics (any fixed joint rotations and axes) and its
    shortcut for the canonical closed-form chain give the same scores on Talos."""
    from gaitplan.kernels import physical

    problem = problems["talos"]
    inputs = fused_inputs(problem)
    legf = inputs.arrays[1].copy()
    assert (legf[:, physical.L_CANONICAL] == 1.0).all()
    legf[:, physical.L_CANONICAL] = 0.0
    general = dataclasses.replace(inputs, arrays=(inputs.arrays[0], legf, *inputs.arrays[2:]))
    S, z = _sample(problem, 6, seed=5)
    a = fused._run_physical(inputs, 0.3, S, z, False)
    b = fused._run_physical(general, 0.3, S, z, False)
    np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
    np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-12, equal_nan=True)


def test_problems_the_kernel_does_not_cover_use_the_numpy_pipeline(problems):
    """The Pinocchio reference, a natural-ZMP pattern and a constraint the kernel does not
    implement (a subclass of one it does) go through the numpy pipeline."""
    from gaitplan.scoring.constraints import ContactYaw

    @dataclasses.dataclass(frozen=True)
    class StricterYaw(ContactYaw):
        pass

    base = problems["anthropometric"]
    custom = base.replace(constraints=[*base.constraints[:3], StricterYaw(), *base.constraints[4:]])
    for problem in (
        base.with_options(kinematics="reference"),
        base.with_options(method="natural1"),
        custom,
    ):
        assert fused_inputs(problem) is None
    assert custom.score(0.4, [0.2], [0.6]).msr.shape == (1,)


def test_a_lone_candidate_without_motion_scores(problems):
    """A lone candidate whose legs cannot reach has NaN MSR and no verdict on the motion's
    constraints, on both paths (the numpy path judges nothing when no candidate moves)."""
    problem = problems["anthropometric"]
    _, top = problem.com_height_range()
    S, z = [0.8], [top]
    fast = problem.score(0.4, S, z)
    with numpy_pipeline():
        ref = problem.score(0.4, S, z)
    _assert_same(fast, ref)
    assert np.isnan(ref.msr[0]) and not ref.ok["geometry"][0]
    assert np.isnan(ref.worst["joint_velocity"][0]) and ref.ok["joint_velocity"][0]


def test_compile_time_is_reported(problems):
    """The first call's compile (or cache-load) time of the physical kernel is reported."""
    problems["paper"].score(0.4, [0.2], [0.8])
    seconds = fused.compile_seconds("physical")
    assert seconds is not None and seconds > 0


@pytest.mark.parametrize(
    ("robot", "speed"), [("paper", 0.4), ("paper", 1.2), ("anthropometric", 0.8), ("talos", 0.6)]
)
def test_a_pass_cut_short_at_the_first_violation_gives_the_full_passs_verdict(
    problems, robot, speed
):
    """feasible_msr (each infeasible candidate's pass ended at the first sample past a
    limit) is J where the full pass finds the candidate feasible and inf elsewhere, to the
    bit; and passes were indeed cut short (the drives' limits fail early in the step)."""
    problem = problems[robot]
    S, z = _sample(problem, 60, seed=11)
    full = problem.score(speed, S, z)
    np.testing.assert_array_equal(
        problem.feasible_msr(speed, S, z), np.where(full.feasible, full.msr, np.inf)
    )
    inputs = fused_inputs(problem)
    out = fused._run_physical(inputs, speed, S, z, False, inputs.stop_when_infeasible)
    stopped = out[:, fused.physical_layout.STATUS] == fused.physical_layout.STOPPED
    assert stopped.any() and not full.feasible[stopped].any()


def test_the_kernels_atan2_and_acos_are_within_two_ulp_of_libms():
    """The branch-free atan2 and acos that give both whole-body passes their joint angles
    (physical_common._atan2, _acos) against numpy's (libm's) over every octant, magnitudes
    from 1e-30 to 1e30, the axes, the octant boundaries and the reduction's threshold, and
    acos near -1 and 1 (where 1 - c^2 loses digits unless formed as (1 - c)(1 + c))."""
    import numba as nb

    from gaitplan.kernels.physical_common import _acos, _atan2

    @nb.njit
    def both(y, x, c):
        a = np.empty_like(y)
        b = np.empty_like(c)
        for i in range(y.size):
            a[i] = _atan2(y[i], x[i])
        for i in range(c.size):
            b[i] = _acos(c[i])
        return a, b

    rng = np.random.default_rng(7)
    n = 200_000
    ang = rng.uniform(-np.pi, np.pi, n)
    rad = 10.0 ** rng.uniform(-30, 30, n)
    t = np.tan(np.pi / 8)
    edge = [(0.0, 1.0), (-0.0, 1.0), (0.0, -1.0), (-0.0, -1.0), (1.0, 0.0), (-1.0, 0.0)]
    edge += [(s * a, u * b) for s in (1, -1) for u in (1, -1)
             for a, b in [(1, 1), (0.66, 1), (1, 0.66), (np.nextafter(0.66, 1), 1), (t, 1),
                          (1e-300, 1), (1, 1e-300)]]  # fmt: skip
    y = np.concatenate([rad * np.sin(ang), [e[0] for e in edge]])
    x = np.concatenate([rad * np.cos(ang), [e[1] for e in edge]])
    ends = 10.0 ** rng.uniform(-17, 0, n)
    c = np.concatenate([rng.uniform(-1, 1, n), 1 - ends, ends - 1, [-1.0, 0.0, 1.0]])
    a, b = both(y, x, c)
    for got, want in ((a, np.arctan2(y, x)), (b, np.arccos(c))):
        ulp = np.spacing(np.abs(want))
        assert np.all(np.abs(got - want) <= 2 * ulp), np.max(np.abs(got - want) / ulp)
        np.testing.assert_array_equal(np.signbit(got), np.signbit(want))
    assert np.isnan(both(np.array([np.nan]), np.array([1.0]), np.array([1.5]))).all()
