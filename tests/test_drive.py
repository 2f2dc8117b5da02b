"""The drive model of the physical model (docs/model.md, "physical model": drive)."""

import numpy as np
import pytest

from gaitplan.exceptions import ParameterError
from gaitplan.model.params import BusParams, MotorParams
from gaitplan.scoring import drive as dm
from gaitplan.scoring.energy import power_coefficients
from gaitplan.scoring.energy import step_energy as paper_step_energy


def _random_motion(seed=0, n=400, j=12):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0.0, 0.8, n))
    return (
        t,
        rng.normal(0, 40, (n, j)),
        rng.normal(0, 3, (n, j)),
        rng.normal(0, 30, (n, j)),
    )


@pytest.mark.parametrize("F_v", [0.0, 1e-5, 1e-4])
@pytest.mark.parametrize("regeneration", [True, False])
def test_ideal_drive_is_the_papers_model(F_v, regeneration):
    """eta_g = 1, J_m = 0, tau_c = 0, eps = 1 gives section 8's energy to 1e-12 (any motion)."""
    t, tau, qd, qdd = _random_motion()
    motor = MotorParams(F_v=F_v)
    drive = dm.DriveParams.from_motors(motor, 12)
    state = dm.drive_state(tau, qd, qdd, drive)
    coeffs = power_coefficients(motor, 12)
    p_paper = coeffs.a * tau**2 + coeffs.b * tau * qd + coeffs.c * qd**2
    np.testing.assert_allclose(state.power, p_paper, rtol=1e-12, atol=1e-12)
    e = dm.step_energy(t, state.power, BusParams(1.0), regeneration)
    e_paper = paper_step_energy(t, tau, qd, coeffs, regeneration).total.sum()
    assert e == pytest.approx(e_paper, rel=1e-12)


def test_gear_efficiency_by_power_direction():
    """With no resistance and friction, the motor gives tau qd / eta_g driving, gets eta_g tau qd
    braking."""
    motor = MotorParams(R_a=1e-300, eta_g=0.7)
    drive = dm.DriveParams.from_motors(motor, 2)
    tau = np.array([[10.0, -10.0]])
    qd = np.array([[2.0, 2.0]])
    p = dm.drive_state(tau, qd, np.zeros_like(qd), drive).power
    np.testing.assert_allclose(p, [[10.0 * 2.0 / 0.7, -10.0 * 2.0 * 0.7]], rtol=1e-12)


def test_rotor_inertia_energy_returns_over_a_cycle():
    """The rotor's kinetic energy J_m (n qd)^2 / 2: its power integrates to zero over a
    period and equals its rate of change (no resistance, no friction, no load)."""
    motor = MotorParams(R_a=1e-300, J_m=1.4e-5)
    drive = dm.DriveParams.from_motors(motor, 1)
    t = np.linspace(0.0, 1.0, 20001)
    w = 2 * np.pi
    qd = (0.5 * np.sin(w * t))[:, None]
    qdd = (0.5 * w * np.cos(w * t))[:, None]
    p = dm.drive_state(np.zeros_like(qd), qd, qdd, drive).power[:, 0]
    kinetic = 0.5 * motor.J_m * (motor.n * qd[:, 0]) ** 2
    np.testing.assert_allclose(p, np.gradient(kinetic, t), atol=1e-3 * np.abs(p).max())
    e = dm.step_energy(t, p[:, None], BusParams(1.0))
    assert abs(e) < 1e-9


def test_coulomb_friction_costs_torque_times_motor_angle():
    """With no resistance and no load, Coulomb friction costs tau_c times the motor angle run."""
    motor = MotorParams(R_a=1e-300, tau_c=2.5e-3)
    drive = dm.DriveParams.from_motors(motor, 1)
    t = np.linspace(0.0, 1.0, 4001)
    qd = (np.cos(2 * np.pi * t))[:, None]
    p = dm.drive_state(np.zeros_like(qd), qd, np.zeros_like(qd), drive).power
    e = dm.step_energy(t, p, BusParams(1.0))
    angle = motor.n * np.trapezoid(np.abs(qd[:, 0]), t)
    assert e == pytest.approx(motor.tau_c * angle, rel=1e-9)


def test_a_joint_at_rest_does_not_flip_with_round_off():
    """A joint whose speed is round-off (+-1e-17 rad/s) holds its load: the same current for
    either sign, the motor driving, no Coulomb friction."""
    motor = MotorParams(eta_g=0.7, tau_c=2.5e-3)
    drive = dm.DriveParams.from_motors(motor, 1)
    tau = np.array([[10.0], [10.0]])
    qd = np.array([[1e-17], [-1e-17]])
    i = dm.drive_state(tau, qd, np.zeros_like(qd), drive).current
    np.testing.assert_allclose(i, 10.0 / (motor.n * 0.7 * motor.K_t), rtol=1e-12)


def test_bus_regeneration_efficiency():
    """The supply delivers max(P_bus, 0) + eps min(P_bus, 0): one joint's braking first feeds
    the others; only the bus's net negative power is returned, scaled by eps."""
    bus = BusParams(0.5)
    power = np.array([[30.0, -10.0], [-30.0, 10.0], [-5.0, -5.0]])
    np.testing.assert_allclose(dm.supply_power(power, bus), [20.0, -10.0, -5.0])
    np.testing.assert_allclose(dm.supply_power(power, bus, regeneration=False), [30.0, 10.0, 0.0])


def test_current_and_voltage_follow_the_motor_equations():
    """K_t i = tau_m and u = R_a i + K_b n qd for the motor-side torque of every sample."""
    _, tau, qd, qdd = _random_motion(1)
    motor = MotorParams(F_v=1e-6, eta_g=0.7, J_m=1.4e-5, tau_c=2.5e-3)
    drive = dm.DriveParams.from_motors(motor, 12)
    s = dm.drive_state(tau, qd, qdd, drive)
    gear = np.where(tau * qd >= 0, 1 / (motor.n * 0.7), 0.7 / motor.n)
    tau_m = tau * gear + motor.J_m * motor.n * qdd + motor.tau_c * np.sign(qd)
    tau_m += motor.F_v * motor.n * qd
    np.testing.assert_allclose(s.current * motor.K_t, tau_m, rtol=1e-12)
    np.testing.assert_allclose(s.voltage, motor.R_a * s.current + motor.K_b * motor.n * qd)


def test_rms_of_a_sine_current():
    """The RMS of a sin over whole periods is amplitude / sqrt(2)."""
    t = np.linspace(0.0, 2.0, 8001)
    i = 3.0 * np.sin(2 * np.pi * t)[:, None]
    assert dm.rms(i, t)[0] == pytest.approx(3.0 / np.sqrt(2), rel=1e-6)


@pytest.mark.parametrize(
    "field, value",
    [("eta_g", 0.0), ("eta_g", 1.2), ("J_m", -1.0), ("tau_c", -1e-3), ("U_supply", 0.0),
     ("I_peak", -3.0), ("omega_max", float("nan"))],
)  # fmt: skip
def test_bad_drive_parameters_are_named(field, value):
    """A bad drive parameter is refused with its name."""
    with pytest.raises(ParameterError, match=field):
        MotorParams(**{field: value})


def test_bad_regeneration_efficiency_is_named():
    with pytest.raises(ParameterError, match="regeneration_efficiency"):
        BusParams(1.5)


@pytest.mark.parametrize("K_b", [0.022, 0.03])
def test_the_power_parts_add_up_and_each_is_its_physical_loss(K_b):
    """The named parts of u i add up to it at every sample (any motion, a motor with K_b != K_t
    too); each loss is what it names: the gear's is >= 0 and zero at eta_g = 1, the rotor's is
    J_m n^2 qd qdd (scaled by K_b/K_t), Coulomb's tau_c |n qd| and viscous F_v (n qd)^2."""
    _, tau, qd, qdd = _random_motion(seed=3)
    motor = MotorParams(K_b=K_b, F_v=1e-5, eta_g=0.8, J_m=2e-5, tau_c=3e-3)
    drive = dm.DriveParams.from_motors(motor, 12)
    state = dm.drive_state(tau, qd, qdd, drive)
    parts = dm.drive_power_parts(tau, qd, qdd, drive, state)
    assert set(parts) == set(dm.DRIVE_TERMS)
    np.testing.assert_allclose(sum(parts.values()), state.power, rtol=1e-12, atol=1e-9)
    k, n = K_b / motor.K_t, motor.n
    assert np.all(parts["gear"] >= -1e-12)
    np.testing.assert_allclose(parts["rotor"], k * motor.J_m * n**2 * qd * qdd, rtol=1e-12)
    np.testing.assert_allclose(parts["coulomb"], k * motor.tau_c * np.abs(n * qd), rtol=1e-12)
    np.testing.assert_allclose(parts["viscous"], k * motor.F_v * (n * qd) ** 2, rtol=1e-12)
    np.testing.assert_allclose(parts["heat"], motor.R_a * state.current**2, rtol=1e-12)
    ideal = dm.DriveParams.from_motors(MotorParams(K_b=K_b, eta_g=1.0), 12)
    p_ideal = dm.drive_power_parts(tau, qd, qdd, ideal, dm.drive_state(tau, qd, qdd, ideal))
    np.testing.assert_allclose(p_ideal["gear"], 0.0, atol=1e-9)


@pytest.mark.parametrize("model", ["physical", "paper"])
def test_a_results_energy_breakdown_adds_up_and_survives_its_file(model, tmp_path):
    """An evaluated step's per-joint parts (heat, mechanical, viscous, gear, rotor, Coulomb)
    add up to each joint's energy; under the paper's model the drive's extra parts are zero;
    the .npz keeps them."""
    from gaitplan.scoring.options import ModelOptions
    from gaitplan.scoring.problem import EvalResult, Problem

    r = Problem(options=ModelOptions(model=model)).evaluate(0.4, 0.12, 0.83)
    parts = [r.joint_heat, r.joint_mechanical, r.joint_viscous, r.joint_gear, r.joint_rotor,
             r.joint_coulomb]  # fmt: skip
    np.testing.assert_allclose(sum(parts), r.joint_energy, rtol=1e-12, atol=1e-9)
    if model == "paper":
        assert not r.joint_gear.any() and not r.joint_coulomb.any() and not r.joint_rotor.any()
    else:
        assert r.joint_gear.sum() > 0 and r.joint_coulomb.sum() > 0
    back = EvalResult.load(r.save(tmp_path / "r.npz"))
    np.testing.assert_array_equal(back.joint_coulomb, r.joint_coulomb)
    assert set(r.summary()["joint_energy_J"]["left_knee"]) >= {"gear", "rotor", "coulomb"}
