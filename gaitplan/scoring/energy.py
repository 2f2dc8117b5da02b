"""DC-motor energy model and the mechanical specific resistance (docs/model.md section 7).

Per joint, a geared DC motor with armature inductance, rotor inertia and
breakaway torque neglected. With joint torque tau [N m] and joint speed qdot
[rad/s], the motor current is i = (tau/n + F_v n qdot) / K_t and the voltage
u = R_a i + K_b n qdot, so the electrical power is

    P = u i = a tau^2 + b tau qdot + c qdot^2
    a = R_a / (n^2 K_t^2)
    b = 2 R_a F_v / K_t^2 + K_b / K_t
    c = n^2 (R_a F_v^2 / K_t^2 + K_b F_v / K_t)

(``coefficients="consistent"``, the default). The paper's eq. (9) prints
a = R_a / (n K_t^2) and n K_b / K_t in b; ``coefficients="as_printed"`` takes
that literally. The three terms are the heat loss, the mechanical power and the
viscous loss. E is the integral of the summed power over one step; with
``regeneration=False`` each joint's negative power counts as zero (drives that
cannot return energy). The figure of merit is J = E / (m g S).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitplan.exceptions import ParameterError
from gaitplan.model.params import MotorParams

COEFFICIENTS = ("consistent", "as_printed")


@dataclass(frozen=True)
class PowerCoefficients:
    """Per-joint coefficients of P = a tau^2 + b tau qdot + c qdot^2, arrays of shape (J,)."""

    a: np.ndarray  # [W / (N m)^2]
    b: np.ndarray  # [W / (N m rad/s)]
    c: np.ndarray  # [W / (rad/s)^2]

    def take(self, joints: Sequence[int]) -> PowerCoefficients:
        """The coefficients of a subset of the joints (e.g. one leg)."""
        idx = np.asarray(joints, dtype=int)
        return PowerCoefficients(self.a[idx], self.b[idx], self.c[idx])


def power_coefficients(
    motors: MotorParams | Sequence[MotorParams], n_joints: int, coefficients: str = "consistent"
) -> PowerCoefficients:
    """The coefficients a, b, c for each joint.

    Args:
        motors: One motor for every joint, or one per joint (length ``n_joints``).
        n_joints: Number of actuated joints.
        coefficients: "consistent" (derived from the motor equations) or
            "as_printed" (the paper's eq. 9 as printed).
    """
    if coefficients not in COEFFICIENTS:
        raise ParameterError("coefficients", coefficients, '"consistent" or "as_printed"')
    if isinstance(motors, MotorParams):
        motors = [motors] * n_joints
    motors = list(motors)
    if len(motors) != n_joints:
        raise ParameterError("motors", f"{len(motors)} motors", f"one per joint ({n_joints})")
    R_a, K_t, K_b, n, F_v = (
        np.array([getattr(m, f) for m in motors], dtype=float)
        for f in ("R_a", "K_t", "K_b", "n", "F_v")
    )
    with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
        c = n**2 * (R_a * F_v**2 / K_t**2 + K_b * F_v / K_t)
        if coefficients == "consistent":
            a = R_a / (n**2 * K_t**2)
            b = 2 * R_a * F_v / K_t**2 + K_b / K_t
        else:
            a = R_a / (n * K_t**2)
            b = 2 * R_a * F_v / K_t**2 + n * K_b / K_t
    bad = ~(np.isfinite(a) & np.isfinite(b) & np.isfinite(c))
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        m = motors[j]
        raise ParameterError(
            "motors",
            f"joint {j}: R_a {m.R_a:g}, K_t {m.K_t:g}, K_b {m.K_b:g}, n {m.n:g}, F_v {m.F_v:g}",
            "values whose power coefficients (a = R_a / (n K_t)^2, b, c = n^2 (R_a F_v^2 / "
            "K_t^2 + K_b F_v / K_t)) are finite floats",
        )
    return PowerCoefficients(a=a, b=b, c=c)


@dataclass(frozen=True)
class JointEnergy:
    """Energy of one step per joint [J]; arrays (..., J).

    ``total`` is the integral of the power that the supply delivers (with
    regeneration the signed sum of the three parts; without, each joint's
    negative power clipped to zero, so the parts no longer add up to it).
    """

    heat: np.ndarray  # integral of a tau^2 [J]
    mechanical: np.ndarray  # integral of b tau qdot [J]
    viscous: np.ndarray  # integral of c qdot^2 [J]
    total: np.ndarray  # [J]


def joint_power(
    tau: np.ndarray, qdot: np.ndarray, coeffs: PowerCoefficients
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three power terms [W] per sample and joint, each shaped like ``tau`` (..., N, J)."""
    return coeffs.a * tau**2, coeffs.b * tau * qdot, coeffs.c * qdot**2


def step_energy(
    t: np.ndarray,
    tau: np.ndarray,
    qdot: np.ndarray,
    coeffs: PowerCoefficients,
    regeneration: bool = True,
) -> JointEnergy:
    """Integrate the motor power over a sampled step (trapezoidal rule).

    Args:
        t: Sample times (..., N) [s], non-decreasing; a phase boundary may appear
            twice (left and right limits), which the rule handles exactly.
        tau: Joint torques (..., N, J) [N m].
        qdot: Joint speeds (..., N, J) [rad/s].
        coeffs: From :func:`power_coefficients`.
        regeneration: False clips each joint's negative power to zero.
    """
    heat, mech, visc = joint_power(tau, qdot, coeffs)
    power = heat + mech + visc
    if not regeneration:
        power = np.maximum(power, 0.0)
    return JointEnergy(
        heat=_trapezoid(heat, t),
        mechanical=_trapezoid(mech, t),
        viscous=_trapezoid(visc, t),
        total=_trapezoid(power, t),
    )


def supply_power(
    tau: np.ndarray, qdot: np.ndarray, coeffs: PowerCoefficients, regeneration: bool = True
) -> np.ndarray:
    """Power drawn from the supply by all joints together [W], (..., N).

    Without regeneration each joint's negative power is clipped to zero first.
    """
    heat, mech, visc = joint_power(tau, qdot, coeffs)
    power = heat + mech + visc
    if not regeneration:
        power = np.maximum(power, 0.0)
    return power.sum(axis=-1)


def integrate(values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Trapezoidal integral of ``values`` (..., N) over the sample times ``t`` (..., N)."""
    return 0.5 * np.sum(np.diff(t, axis=-1) * (values[..., 1:] + values[..., :-1]), axis=-1)


def specific_resistance(energy: np.ndarray, mass: float, gravity: float, step_length) -> np.ndarray:
    """Mechanical specific resistance J = E / (m g S) [-] (paper eq. 4)."""
    return np.asarray(energy) / (mass * gravity * np.asarray(step_length))


def _trapezoid(values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Integral over the sample axis (-2) of ``values`` (..., N, J) against ``t`` (..., N)."""
    return integrate(np.swapaxes(values, -1, -2), np.asarray(t)[..., None, :])
