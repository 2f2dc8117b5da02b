"""The joint drives of the physical model: gear, rotor, friction, motor and the shared bus.

docs/model.md, "physical model" (drive). Per joint, with joint torque tau [N m],
speed qd [rad/s] and acceleration qdd [rad/s^2], gear ratio n, motor speed
omega_m = n qd:

    tau_m = tau / (n eta_g)        where tau qd >= 0 (the motor drives the load)
    tau_m = tau eta_g / n          where tau qd < 0  (the load drives the motor)
    tau_m += J_m n qdd + tau_c sign(qd) + F_v omega_m

(a joint with |qd| <= 1e-9 rad/s is at rest: it drives, sign(qd) = 0).
    i = tau_m / K_t,   u = R_a i + K_b omega_m,   P = u i

All joints share one DC bus. Its power is the instantaneous sum of the joints'
P, P_bus, and the supply delivers max(P_bus, 0) + eps min(P_bus, 0), eps the
regeneration efficiency. E is its integral over the step.

With eta_g = 1, J_m = 0, tau_c = 0 and eps = 1 this is the paper's model
(section 8: P = a tau^2 + b tau qd + c qd^2 summed over the joints). The
paper's ``regeneration=False`` (each joint's negative power counts as zero)
stays that per-joint clipping; eps is then not used.

Everything is vectorised over any leading axes (K candidates, N samples) with
the joints on the last axis.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitplan.exceptions import ParameterError
from gaitplan.model.params import BusParams, MotorParams
from gaitplan.scoring.energy import integrate

_FIELDS = ("R_a", "K_t", "K_b", "n", "F_v", "eta_g", "J_m", "tau_c")
#: Joint speed below which a joint counts as at rest [rad/s] (sign of qd undefined).
QD_TOLERANCE = 1e-9
_LIMITS = ("U_supply", "omega_max", "I_peak", "I_cont")


@dataclass(frozen=True, eq=False)
class DriveParams:
    """The drives of J joints as arrays (J,), read from one MotorParams per joint.

    Limits not given are +inf.
    """

    R_a: np.ndarray  # [Ohm]
    K_t: np.ndarray  # [N m/A]
    K_b: np.ndarray  # [V s/rad]
    n: np.ndarray  # [-]
    F_v: np.ndarray  # [N m s/rad], motor side
    eta_g: np.ndarray  # [-]
    J_m: np.ndarray  # [kg m^2]
    tau_c: np.ndarray  # [N m], motor side
    U_supply: np.ndarray  # [V]
    omega_max: np.ndarray  # [rad/s], motor side
    I_peak: np.ndarray  # [A]
    I_cont: np.ndarray  # [A]

    @classmethod
    def from_motors(cls, motors: MotorParams | Sequence[MotorParams], n_joints: int) -> DriveParams:
        """One motor for every joint, or one per joint (length ``n_joints``)."""
        if isinstance(motors, MotorParams):
            motors = [motors] * n_joints
        motors = list(motors)
        if len(motors) != n_joints:
            raise ParameterError("motors", f"{len(motors)} motors", f"one per joint ({n_joints})")
        values = {f: np.array([getattr(m, f) for m in motors], dtype=float) for f in _FIELDS}
        for f in _LIMITS:
            values[f] = np.array(
                [np.inf if getattr(m, f) is None else getattr(m, f) for m in motors], dtype=float
            )
        return cls(**values)


@dataclass(frozen=True)
class DriveState:
    """Motor-side quantities per sample and joint, arrays (..., N, J).

    Attributes:
        tau_m: Motor torque (at the rotor, before the gear) [N m].
        omega_m: Motor speed n qd [rad/s].
        current: Motor current i [A].
        voltage: Motor voltage u [V].
        power: Electrical power u i [W] (negative: the joint returns energy).
    """

    tau_m: np.ndarray  # [N m]
    omega_m: np.ndarray  # [rad/s]
    current: np.ndarray  # [A]
    voltage: np.ndarray  # [V]
    power: np.ndarray  # [W]


def drive_state(tau: np.ndarray, qd: np.ndarray, qdd: np.ndarray, drive: DriveParams) -> DriveState:
    """Motor torque, speed, current, voltage and power of every joint (module docstring).

    Args:
        tau: Joint torques (..., N, J) [N m].
        qd: Joint speeds (..., N, J) [rad/s].
        qdd: Joint accelerations (..., N, J) [rad/s^2].
        drive: The joints' drives.
    """
    tau, qd, qdd = (np.asarray(a, dtype=float) for a in (tau, qd, qdd))
    n = drive.n
    omega_m = n * qd
    # A joint that does not move in theory (hip yaw, say) has |qd| of round-off: it holds
    # its load (driving, no Coulomb friction) instead of flipping with the round-off's sign.
    moving = np.abs(qd) > QD_TOLERANCE
    driving = (tau * qd >= 0.0) | ~moving
    tau_m = np.where(driving, tau / (n * drive.eta_g), tau * (drive.eta_g / n))
    coulomb = drive.tau_c * np.where(moving, np.sign(qd), 0.0)
    tau_m = tau_m + drive.J_m * n * qdd + coulomb + drive.F_v * omega_m
    current = tau_m / drive.K_t
    voltage = drive.R_a * current + drive.K_b * omega_m
    return DriveState(
        tau_m=tau_m, omega_m=omega_m, current=current, voltage=voltage, power=voltage * current
    )


#: The named parts of a drive's electrical energy (:func:`drive_power_parts`).
DRIVE_TERMS = ("heat", "mechanical", "gear", "rotor", "coulomb", "viscous")


def drive_power_parts(
    tau: np.ndarray, qd: np.ndarray, qdd: np.ndarray, drive: DriveParams, state: DriveState
) -> dict[str, np.ndarray]:
    """The electrical power u i of every joint split into named parts [W], each (..., N, J).

    With k = K_b / K_t (1 for a motor in SI units), u i = R_a i^2 + k omega_m tau_m and
    omega_m tau_m = tau qd + (gear loss) + J_m n^2 qd qdd + tau_c |omega_m| + F_v omega_m^2:

    - ``heat``: R_a i^2 (copper loss);
    - ``mechanical``: k tau qd (the power delivered to the joint);
    - ``gear``: k (omega_m tau_load - tau qd) >= 0, tau_load the gear's input torque
      (tau qd (1/eta_g - 1) driving, tau qd (eta_g - 1) braking);
    - ``rotor``: k J_m n^2 qd qdd (the rotor's kinetic energy; zero over a periodic step);
    - ``coulomb``: k tau_c |omega_m| (a moving joint);
    - ``viscous``: k F_v omega_m^2.

    They add up to ``state.power`` to round-off (the same masks as :func:`drive_state`).
    """
    tau, qd, qdd = (np.asarray(a, dtype=float) for a in (tau, qd, qdd))
    n, k = drive.n, drive.K_b / drive.K_t
    omega_m = state.omega_m
    moving = np.abs(qd) > QD_TOLERANCE
    driving = (tau * qd >= 0.0) | ~moving
    load = np.where(driving, tau / (n * drive.eta_g), tau * (drive.eta_g / n))
    mech = tau * qd
    return {
        "heat": drive.R_a * state.current**2,
        "mechanical": k * mech,
        "gear": k * (omega_m * load - mech),
        "rotor": k * drive.J_m * n**2 * qd * qdd,
        "coulomb": k * drive.tau_c * np.where(moving, np.abs(omega_m), 0.0),
        "viscous": k * drive.F_v * omega_m**2,
    }


def supply_power(power: np.ndarray, bus: BusParams, regeneration: bool = True) -> np.ndarray:
    """Power drawn from the supply [W], (..., N), from the joints' powers (..., N, J).

    With regeneration: P_bus = sum over joints, then max(P_bus, 0) + eps min(P_bus, 0).
    Without: each joint's negative power counts as zero (the paper's reading).
    """
    power = np.asarray(power, dtype=float)
    if not regeneration:
        return np.maximum(power, 0.0).sum(axis=-1)
    p_bus = power.sum(axis=-1)
    eps = bus.regeneration_efficiency
    return np.maximum(p_bus, 0.0) + eps * np.minimum(p_bus, 0.0)


def step_energy(
    t: np.ndarray, power: np.ndarray, bus: BusParams, regeneration: bool = True
) -> np.ndarray:
    """Energy drawn from the supply over the sampled step [J], (...,).

    Args:
        t: Sample times (..., N) [s] (phase boundaries twice: left and right limit).
        power: Joint powers (..., N, J) [W], :attr:`DriveState.power`.
        bus: The bus (regeneration efficiency eps).
        regeneration: False: the paper's per-joint clipping (eps unused).
    """
    return integrate(supply_power(power, bus, regeneration), np.asarray(t, dtype=float))


def rms(values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Root mean square over the step of ``values`` (..., N, J) sampled at ``t`` (..., N).

    sqrt(integral of values^2 dt / T), T the step's duration; (..., J).
    """
    t = np.asarray(t, dtype=float)
    sq = integrate(np.swapaxes(np.asarray(values, dtype=float) ** 2, -1, -2), t[..., None, :])
    duration = (t[..., -1] - t[..., 0])[..., None]
    return np.sqrt(sq / duration)
