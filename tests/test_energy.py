"""The DC-motor energy model (MODEL.md section 8)."""

import numpy as np
import pytest

from gaitplan.exceptions import ParameterError
from gaitplan.model.params import MotorParams
from gaitplan.scoring.energy import power_coefficients, specific_resistance, step_energy


def _electrical_power(m: MotorParams, tau, qdot):
    """u i from the motor equations: K_t i = tau/n + F_v n qdot, u = R_a i + K_b n qdot."""
    i = (tau / m.n + m.F_v * m.n * qdot) / m.K_t
    u = m.R_a * i + m.K_b * m.n * qdot
    return u * i


@pytest.mark.parametrize("F_v", [0.0, 1e-5, 1e-4])
def test_consistent_coefficients_equal_motor_power(F_v):
    """a tau^2 + b tau qdot + c qdot^2 equals u i of the geared DC motor for any tau, qdot."""
    rng = np.random.default_rng(0)
    m = MotorParams(F_v=F_v)
    c = power_coefficients(m, 1, "consistent")
    tau = rng.normal(0, 50, 1000)
    qd = rng.normal(0, 3, 1000)
    p = c.a * tau**2 + c.b * tau * qd + c.c * qd**2
    np.testing.assert_allclose(p, _electrical_power(m, tau, qd), rtol=1e-12, atol=1e-9)


def test_as_printed_coefficients_differ_by_gear_ratio():
    """The paper's printed a and K_b term are n times the consistent ones (eq. 9 as printed)."""
    m = MotorParams(F_v=0.0)
    c = power_coefficients(m, 12, "consistent")
    p = power_coefficients(m, 12, "as_printed")
    np.testing.assert_allclose(p.a, m.n * c.a)
    np.testing.assert_allclose(p.b, m.n * c.b)
    np.testing.assert_allclose(p.c, c.c)


def test_mechanical_coefficient_is_one_for_si_motor_constants():
    """With K_b = K_t in SI units and no friction, b = 1: the middle term is tau . qdot."""
    c = power_coefficients(MotorParams(), 1)
    assert c.b[0] == pytest.approx(1.0)


def test_held_torque_energy_is_heat_times_time():
    """A constant torque with no motion for T seconds costs a tau^2 T, all of it heat."""
    m = MotorParams()
    c = power_coefficients(m, 2)
    t = np.linspace(0.0, 1.7, 11)
    tau = np.tile([30.0, -12.0], (11, 1))
    e = step_energy(t, tau, np.zeros_like(tau), c)
    np.testing.assert_allclose(e.total, c.a * np.array([30.0, -12.0]) ** 2 * 1.7, rtol=1e-13)
    np.testing.assert_allclose(e.heat, e.total)
    assert np.all(e.mechanical == 0) and np.all(e.viscous == 0)


def test_no_regeneration_clips_negative_power_per_joint():
    """Without regeneration a joint that only brakes costs its positive heat part and no more."""
    c = power_coefficients(MotorParams(), 1)
    t = np.linspace(0.0, 1.0, 2001)
    tau = np.full((t.size, 1), 10.0)
    qd = np.full((t.size, 1), -5.0)  # braking at 50 W while the heat is a * 100 = 9 W
    with_regen = step_energy(t, tau, qd, c, regeneration=True)
    without = step_energy(t, tau, qd, c, regeneration=False)
    assert with_regen.total[0] < 0  # regeneration returns energy
    assert without.total[0] == 0.0  # the heat is below the braking power
    assert without.total[0] >= with_regen.total[0]


def test_duplicated_boundary_samples_integrate_piecewise():
    """A boundary sampled twice (left and right limits) integrates a jump exactly."""
    c = power_coefficients(MotorParams(), 1)
    t = np.array([0.0, 0.5, 0.5, 1.0])
    tau = np.array([[1.0], [1.0], [3.0], [3.0]])
    e = step_energy(t, tau, np.zeros_like(tau), c)
    np.testing.assert_allclose(e.total, c.a * (0.5 * 1 + 0.5 * 9))


def test_msr_definition():
    """J = E / (m g S)."""
    assert specific_resistance(588.6, 60.0, 9.81, 0.5) == pytest.approx(2.0)


def test_bad_options_name_the_field():
    """Unknown coefficient reading and a wrong motor count raise ParameterError naming them."""
    with pytest.raises(ParameterError, match="coefficients"):
        power_coefficients(MotorParams(), 12, "printed")
    with pytest.raises(ParameterError, match="motors"):
        power_coefficients([MotorParams()] * 3, 12)
    with pytest.raises(ParameterError, match="F_v"):
        MotorParams(F_v=-1.0)


def test_single_support_pose_held_still_costs_a_tau_squared_times_T(paper_robot):
    """A pose held still on the left leg for T costs E = a sum(tau^2) T.

    tau comes from Pinocchio's own computeGeneralizedGravity on a model rooted at
    the support sole (an independent path), q from the project's IK, E from the
    project's energy integral of the project's torques.
    """
    from pinocchio_refs import gravity_torques

    from gaitplan.robot.kinematics import leg_motion

    robot = paper_robot
    T, n = 0.8, 41
    t = np.linspace(0.0, T, n)
    com = np.tile([0.03, 0.04, 0.7], (n, 1))
    sole = np.tile([0.0, 0.06, 0.0], (n, 1))
    zero = np.zeros((n, 3))
    weight = np.tile([0.0, 0.0, robot.mass * 9.81], (n, 1))
    m = leg_motion(robot, "left", com, zero, sole, zero, weight)
    coeffs = power_coefficients(MotorParams(), 6)
    energy = step_energy(t, m.tau, m.qd, coeffs)
    tau_ref = gravity_torques(robot, "left", m.q[0])
    assert np.abs(tau_ref).max() > 1.0  # a pose that does load the joints
    np.testing.assert_allclose(energy.total.sum(), coeffs.a[0] * np.sum(tau_ref**2) * T, rtol=1e-9)
