"""The (S, z_c) optimiser and speed sweeps."""

import numpy as np
import pytest

from gaitplan.scoring.options import ModelOptions
from gaitplan.scoring.problem import Problem
from gaitplan.search.optimizer import Bounds, default_bounds, optimize

#: The paper's model (these tests check the optimiser on its smooth objective).
PAPER = ModelOptions(model="paper")


@pytest.fixture(scope="module")
def problem(paper_robot):
    return Problem(paper_robot, options=PAPER)


@pytest.fixture(scope="module")
def optimum(problem):
    return optimize(problem, 0.4)


def test_optimum_is_feasible_and_inside_bounds(optimum):
    """The reported optimum satisfies every constraint and lies within the search box."""
    assert optimum.feasible
    b = Bounds()
    assert b.step_length[0] <= optimum.step_length <= b.step_length[1]
    assert b.com_height[0] <= optimum.com_height <= b.com_height[1]
    assert optimum.result is not None and optimum.result.feasible
    assert optimum.result.msr == pytest.approx(optimum.msr, rel=1e-12)


def test_optimum_beats_every_feasible_point_of_a_fine_grid_around_it(problem, optimum):
    """No feasible point of a 2 mm grid within +-2 cm of the optimum (and the bounds) is better."""
    b = Bounds()
    S = optimum.step_length + np.arange(-0.02, 0.0201, 0.002)
    z = optimum.com_height + np.arange(-0.02, 0.0201, 0.002)
    S = S[(S >= b.step_length[0]) & (S <= b.step_length[1])]
    z = z[(z >= b.com_height[0]) & (z <= b.com_height[1])]
    ss, zz = np.meshgrid(S, z)
    s = problem.score(0.4, ss.ravel(), zz.ravel())
    feasible_msr = s.msr[s.feasible]
    assert feasible_msr.size > 0
    assert optimum.msr <= feasible_msr.min() * (1 + 1e-9)


def test_optimum_beats_the_coarse_grid(optimum):
    """The refined optimum is no worse than the best feasible point of its coarse grid."""
    g = optimum.grid
    assert optimum.msr <= np.nanmin(np.where(g.feasible, g.msr, np.nan)) * (1 + 1e-12)


def test_binding_constraints_stop_improvement(problem, optimum):
    """Each binding constraint is violated by some nearby point with a lower MSR."""
    for name in optimum.binding:
        if name.startswith(("S_", "z_c_")):
            continue
        S = optimum.step_length + 1e-3 * np.cos(np.linspace(0, 2 * np.pi, 16, endpoint=False))
        z = optimum.com_height + 1e-3 * np.sin(np.linspace(0, 2 * np.pi, 16, endpoint=False))
        s = problem.score(0.4, S, z)
        blocked = ~s.ok[name] & (~np.isfinite(s.msr) | (s.msr < optimum.msr))
        assert blocked.any(), name


def test_infeasible_everywhere_is_a_result_not_an_exception(problem):
    """Bounds that hold no feasible gait give feasible = False and a message."""
    opt = optimize(problem, 0.4, bounds=Bounds(com_height=(0.86, 0.9)), grid_shape=(6, 4))
    assert not opt.feasible
    assert np.isnan(opt.msr)
    assert "feasible" in opt.message


def test_interior_optimum_beats_a_fine_grid_around_it(paper_robot):
    """With viscous friction the optimum at 1.7 m/s leaves the bounds: no grid point beats it."""
    from gaitplan.model.params import MotorParams

    problem = Problem(paper_robot, motors=MotorParams(F_v=1e-4), options=PAPER)
    opt = optimize(problem, 1.7)
    assert opt.feasible and not any(b.startswith(("S_", "z_c_")) for b in opt.binding)
    S = opt.step_length + np.arange(-0.01, 0.01001, 0.001)
    z = opt.com_height + np.arange(-0.01, 0.01001, 0.001)
    ss, zz = np.meshgrid(S, z)
    s = problem.score(1.7, ss.ravel(), zz.ravel())
    assert opt.msr <= s.msr[s.feasible].min() * (1 + 1e-9)


def test_a_bound_that_stops_the_optimum_is_reported(problem):
    """With z_c capped below the reach, the optimum sits on the cap and says z_c_upper binds."""
    opt = optimize(problem, 0.4, bounds=Bounds(com_height=(0.35, 0.7)))
    assert opt.com_height == pytest.approx(0.7, abs=1e-6)
    assert "z_c_upper" in opt.binding


def test_default_box_is_the_papers_and_follows_a_taller_robot(problem):
    """The paper's robot gets the paper's box; a longer-legged variant gets a box reaching its
    full standing height, where its optimum then lies (GC binds, not the box)."""
    from gaitplan.model.params import BipedParams
    from gaitplan.robot.biped import Robot
    from gaitplan.robot.urdf import paper_biped_urdf

    assert default_bounds(problem) == Bounds()
    tall_robot = Robot.from_urdf(paper_biped_urdf(BipedParams(thigh=0.45, shank=0.45)))
    tall = Problem(tall_robot, options=PAPER)
    box = default_bounds(tall)
    lo, hi = tall.com_height_range()
    assert box.com_height[0] > lo and box.com_height[1] >= hi
    opt = optimize(tall, 0.5, grid_shape=(12, 10), keep_result=False)
    assert opt.feasible and "z_c_upper" not in opt.binding and "geometry" in opt.binding


def test_the_objective_scores_each_candidate_once_and_as_the_problem_does(problem):
    """The optimiser's memo: a batch with repeats, and candidates scored before, cost only
    the distinct new candidates, and J (inf where infeasible) is the problem's own, in the
    batch's order."""
    from gaitplan.search.optimizer import _Objective

    calls = []

    class Counting(Problem):
        def score(self, speed, S, z):
            calls.append(len(S))
            return super().score(speed, S, z)

    obj = _Objective(Counting(problem.robot, options=PAPER), 0.4)
    first = obj.msr(np.array([0.2, 0.3]), np.array([0.8, 0.8]))
    S = np.array([0.3, 0.25, 0.2, 0.25, 0.3, 1.1])
    z = np.array([0.8, 0.78, 0.8, 0.78, 0.8, 0.5])
    got = obj.msr(S, z)
    assert calls == [2, 2] and obj.n == 4
    want = problem.score(0.4, S, z)
    assert want.feasible[:5].all() and not want.feasible[5]
    np.testing.assert_array_equal(got, np.where(want.feasible, want.msr, np.inf))
    assert obj.msr(np.array([0.2]), np.array([0.8]))[0] == first[0] and calls == [2, 2]
