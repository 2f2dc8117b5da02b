"""The analytic reach (gaitplan/robot/reach.py) against dense sampling of the step.

The reference is independent of the root finder: |hip - ankle| of each leg from
the pattern's sampled COM and the swing foot (leg_extension), on a dense grid
with every boundary, then zoomed: a second dense grid around the sampled
extreme (the extreme of a smooth segment is within one sample of it), so that
the sampled extreme is itself accurate to far below 1e-9 m.
"""

from __future__ import annotations

import numpy as np
import pytest

from gaitplan.model.methods import make_pattern
from gaitplan.model.pattern import GaitBatch
from gaitplan.model.swing import swing_foot
from gaitplan.robot.kinematics import leg_extension
from gaitplan.robot.reach import leg_reach
from gaitplan.scoring.problem import Problem
from gaitplan.search.optimizer import default_bounds

SPEEDS = (0.1, 0.4, 1.0, 2.0)


def _extension(problem: Problem, pattern, t: np.ndarray, side: str) -> dict[str, np.ndarray]:
    """|hip - ankle| of both legs at times t (K, N) (right-continuous at boundaries)."""
    gaits = pattern.gait
    st = pattern.state(t)
    phase = pattern.phase_of_segment(pattern.segment(t))
    k, n = t.shape
    com = np.stack([st.x, st.y, np.broadcast_to(gaits.com_height, (k, n))], axis=-1)
    half_w = np.full((k, n), problem.step_width / 2)
    zeros = np.zeros((k, n))
    sw = swing_foot(gaits, t, phase)
    sole = {
        "left": np.stack([zeros, half_w, zeros], axis=-1),
        "right": np.stack([sw.x, -half_w, sw.z], axis=-1),
    }[side]
    return leg_extension(problem.robot, side, com, sole)


def _dense_extremes(problem: Problem, pattern, side: str, n: int = 1500):
    """(largest, smallest) |hip - ankle| of ``side`` by dense sampling, zoomed twice."""
    t, _ = pattern.sample_times(n)
    out = []
    for sign in (1.0, -1.0):  # largest, then smallest
        tt = t
        for _ in range(3):
            e = sign * _extension(problem, pattern, tt, side)
            i = np.argmax(e, axis=1)
            centre = tt[np.arange(len(tt)), i]
            half = (tt[:, -1] - tt[:, 0]) / (tt.shape[1] - 1) * 2.0
            lo = np.maximum(centre - half, t[:, 0])
            hi = np.minimum(centre + half, t[:, -1])
            best = sign * e[np.arange(len(tt)), i]
            tt = lo[:, None] + np.linspace(0.0, 1.0, n)[None, :] * (hi - lo)[:, None]
        e = sign * _extension(problem, pattern, tt, side)
        out.append(sign * np.maximum(sign * best, e.max(axis=1)))
    return out


def _batch(problem: Problem, speed: float, k: int, seed: int) -> GaitBatch:
    bounds = default_bounds(problem)
    rng = np.random.default_rng(seed)
    return GaitBatch(
        np.full(k, speed),
        rng.uniform(*bounds.step_length, k),
        rng.uniform(*bounds.com_height, k),
        step_width=problem.step_width,
        clearance=problem.clearance,
        dsp_ratio=problem.dsp_ratio,
        gravity=problem.gravity,
    )


@pytest.fixture(scope="module")
def talos_problem():
    from gaitplan.robot.descriptions import robot_description

    return robot_description("talos").problem()


@pytest.mark.parametrize(
    ("robot", "method", "k"),
    [
        ("paper", "proposed", 40),
        ("paper", "fixed", 40),
        ("paper", "natural1", 8),
        ("paper", "natural2", 8),
        ("talos", "proposed", 25),
    ],
)
def test_reach_equals_dense_sampling_over_the_search_box(robot, method, k, talos_problem):
    """Longest and shortest |hip - ankle| of both legs equal the zoomed dense sampling to
    1e-9 m, for random (S, z_c) over the search box at speeds 0.1 .. 2 m/s; and no sample of
    the step lies beyond them (they bound the continuous step, not only a grid)."""
    problem = (talos_problem if robot == "talos" else Problem()).with_options(method=method)
    for j, speed in enumerate(SPEEDS):
        gaits = _batch(problem, speed, k, seed=10 * j + 1)
        pattern = make_pattern(method, gaits, problem.foot)
        reach = leg_reach(problem.robot, pattern)
        t, _ = pattern.sample_times(400)
        for side in ("left", "right"):
            longest, shortest = _dense_extremes(problem, pattern, side)
            np.testing.assert_allclose(reach[side].longest, longest, rtol=0, atol=1e-9)
            np.testing.assert_allclose(reach[side].shortest, shortest, rtol=0, atol=1e-9)
            e = _extension(problem, pattern, t, side)
            assert (e.max(axis=1) <= reach[side].longest + 1e-12).all()
            assert (e.min(axis=1) >= reach[side].shortest - 1e-12).all()
            # The reported times give the reported distances.
            for value, when in (
                (reach[side].longest, reach[side].t_longest),
                (reach[side].shortest, reach[side].t_shortest),
            ):
                at = _extension(problem, pattern, when[:, None], side)[:, 0]
                np.testing.assert_allclose(at, value, rtol=0, atol=1e-9)


def test_reach_of_a_batch_equals_each_candidate_alone():
    """A candidate's reach does not depend on the batch it is in (the compressed Newton
    brackets of the other candidates are padding for it)."""
    problem = Problem()
    gaits = _batch(problem, 0.4, 12, seed=5)
    batch = leg_reach(problem.robot, make_pattern("proposed", gaits, problem.foot))
    for k in range(len(gaits)):
        alone = leg_reach(
            problem.robot,
            make_pattern("proposed", GaitBatch.from_params(gaits.params(k)), problem.foot),
        )
        for side in ("left", "right"):
            assert alone[side].longest[0] == pytest.approx(batch[side].longest[k], abs=1e-12)
            assert alone[side].shortest[0] == pytest.approx(batch[side].shortest[k], abs=1e-12)
