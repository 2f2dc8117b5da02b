"""Parameters of the method, as frozen dataclasses (docs/model.md sections 1, 2, 7, 8 and
"Physical model").

Defaults are the paper's (section IV, tables 1 and 2). Every field is checked
in ``__post_init__``; a bad value raises :class:`~gaitplan.exceptions.ParameterError`
naming the field, the value and the allowed range. Derived values are properties.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from gaitplan.exceptions import ParameterError

GRAVITY = 9.81  # [m/s^2], docs/model.md, "Frames and one step"
#: Defaults of the gait scalars shared by GaitParams, GaitBatch, Problem and the CLI.
DEFAULT_STEP_WIDTH = 0.12  # W [m], the paper's
DEFAULT_CLEARANCE = 0.03  # C [m]
DEFAULT_DSP_RATIO = 0.2  # T_ds / T [-]
#: Shortest step period T = S / V [s] a gait may have (docs/model.md, "Non-finite results
#: and option limits"). The swing foot's and the joints' accelerations grow as T^-2 and the
#: drives' Joule heat as T^-4, so near 1e-78 s they overflow float64 for the paper's
#: robot; this bound leaves 18 decades for other robots' masses and gears. No walk is near.
MIN_PERIOD = 1e-60
#: Least share of the step either phase may have (T_ds / T and T_ss / T): with T >=
#: MIN_PERIOD both phases last 1e-66 s or more, far from where their numbers overflow.
MIN_PHASE_SHARE = 1e-6


def check_period(speed: float | np.ndarray, step_length: float | np.ndarray) -> None:
    """Refuse a step period T = S / V below :data:`MIN_PERIOD` (the gait's numbers overflow).

    ``speed`` V [m/s] and ``step_length`` S [m] are positive finite numbers or arrays of one
    shape. The error names the factor further from a walk's scale (|log10| of S [m] or
    V [m/s]): S = 1e-300 m at 0.4 m/s names the step length, V = 1e300 m/s the speed.

    Raises:
        ParameterError: naming ``step_length`` or ``speed``.
    """
    v_all, s_all = np.broadcast_arrays(np.asarray(speed, float), np.asarray(step_length, float))
    short = np.flatnonzero(~(s_all >= MIN_PERIOD * v_all))
    if short.size == 0:
        return
    v, s = float(v_all.flat[short[0]]), float(s_all.flat[short[0]])
    why = f"(a step period S / V below {MIN_PERIOD:g} s overflows the model's numbers)"
    if abs(math.log10(s)) >= abs(math.log10(v)):
        raise ParameterError("step_length", s, f">= {v * MIN_PERIOD:.3g} m at V = {v:g} m/s {why}")
    raise ParameterError("speed", v, f"<= {s / MIN_PERIOD:.3g} m/s for S = {s:g} m {why}")


def _finite(obj: object, name: str) -> float:
    value = getattr(obj, name)
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a real number") from None
    if not math.isfinite(number):
        raise ParameterError(name, value, "a finite number")
    return number


def _positive(obj: object, name: str) -> None:
    if _finite(obj, name) <= 0.0:
        raise ParameterError(name, getattr(obj, name), "> 0")


def _non_negative(obj: object, name: str) -> None:
    if _finite(obj, name) < 0.0:
        raise ParameterError(name, getattr(obj, name), ">= 0")


def _in_open_interval(obj: object, name: str, lo: float, hi: float) -> None:
    value = _finite(obj, name)
    if not lo < value < hi:
        raise ParameterError(name, getattr(obj, name), f"in ({lo:g}, {hi:g})")


def _in_half_open(obj: object, name: str, lo: float, hi: float) -> None:
    value = _finite(obj, name)
    if not lo <= value < hi:
        raise ParameterError(name, getattr(obj, name), f"in [{lo:g}, {hi:g})")


@dataclass(frozen=True)
class GaitParams:
    """One periodic step (docs/model.md section 1).

    Attributes:
        speed: Mean forward speed V [m/s].
        step_length: Step length S [m]; the COM advances S per step.
        com_height: Constant COM height z_c above the ground [m].
        step_width: Lateral distance W between the two foot centres [m].
        clearance: Maximum swing-foot height C [m].
        dsp_ratio: Double-support share of the step, T_ds / T [-].
        gravity: Gravitational acceleration g [m/s^2].
    """

    speed: float  # V [m/s]
    step_length: float  # S [m]
    com_height: float  # z_c [m]
    step_width: float = DEFAULT_STEP_WIDTH  # W [m]
    clearance: float = DEFAULT_CLEARANCE  # C [m]
    dsp_ratio: float = DEFAULT_DSP_RATIO  # T_ds / T [-]
    gravity: float = GRAVITY  # g [m/s^2]

    def __post_init__(self) -> None:
        for name in ("speed", "step_length", "com_height", "gravity"):
            _positive(self, name)
        check_period(self.speed, self.step_length)
        _non_negative(self, "step_width")
        _non_negative(self, "clearance")
        _in_open_interval(self, "dsp_ratio", 0.0, 1.0)
        if not MIN_PHASE_SHARE <= self.dsp_ratio <= 1.0 - MIN_PHASE_SHARE:
            raise ParameterError(
                "dsp_ratio",
                self.dsp_ratio,
                f"in [{MIN_PHASE_SHARE:g}, 1 - {MIN_PHASE_SHARE:g}]: each phase at least "
                f"{MIN_PHASE_SHARE:g} of the step",
            )

    @property
    def period(self) -> float:
        """Step period T = S / V [s]."""
        return self.step_length / self.speed

    @property
    def t_ds(self) -> float:
        """Total double-support time per step T_ds [s] (two halves of T_ds/2)."""
        return self.dsp_ratio * self.period

    @property
    def t_ss(self) -> float:
        """Single-support time per step T_ss = T - T_ds [s]."""
        return self.period - self.t_ds

    @property
    def omega(self) -> float:
        """LIPM natural frequency sqrt(g / z_c) [1/s]."""
        return math.sqrt(self.gravity / self.com_height)


@dataclass(frozen=True)
class FootParams:
    """The sole and its allowable ZMP region (docs/model.md section 2).

    Attributes:
        half_length: a, half the sole length along x [m].
        half_width: b, half the sole width along y [m].
        eta: ZMP allowance factor in [0, 1): the AZR is the sole shrunk by eta
            about its centre, |p - c_x| <= eta a, |q - c_y| <= eta b.
    """

    half_length: float = 0.1  # a [m]
    half_width: float = 0.05  # b [m]
    eta: float = 0.6  # [-]

    def __post_init__(self) -> None:
        _positive(self, "half_length")
        _positive(self, "half_width")
        _in_half_open(self, "eta", 0.0, 1.0)

    @property
    def azr_half_length(self) -> float:
        """eta a: half length of the allowable ZMP region [m]."""
        return self.eta * self.half_length

    @property
    def azr_half_width(self) -> float:
        """eta b: half width of the allowable ZMP region [m]."""
        return self.eta * self.half_width


@dataclass(frozen=True)
class Limits:
    """Constraint limits (docs/model.md section 8).

    Attributes:
        mu: Friction coefficient for the friction force limit (FFL) [-].
        yaw_max: Yaw moment limit Y_max (YML) [N m].
        leg_margin: m_leg; the geometric constraint (GC) asks
            |hip - ankle| <= (1 - m_leg) (l_thigh + l_shank) [-].
    """

    mu: float = 0.5  # [-]
    yaw_max: float = 6.0  # [N m]
    leg_margin: float = 0.01  # [-]

    def __post_init__(self) -> None:
        _positive(self, "mu")
        _positive(self, "yaw_max")
        _in_half_open(self, "leg_margin", 0.0, 1.0)


def _optional_positive(obj: object, name: str) -> None:
    if getattr(obj, name) is not None:
        _positive(obj, name)


@dataclass(frozen=True)
class MotorParams:
    """A geared DC motor driving one joint (docs/model.md section 7 and "Physical model";
    Maxon 24 V 120 W).

    The paper's model reads R_a, K_t, K_b, n and F_v. The physical model's drive
    (docs/model.md, "Physical model") also reads the gear efficiency, the rotor
    inertia and the Coulomb friction, and checks the electrical and speed limits
    that are given (None: no such limit).

    Attributes:
        R_a: Armature resistance [Ohm].
        K_t: Torque constant [N m/A].
        K_b: Back-EMF constant [V s/rad].
        n: Gear ratio [-].
        F_v: Viscous friction on the motor side [N m s/rad] (decision: 0).
        eta_g: Gear efficiency in (0, 1] [-]; 1 is a lossless gear.
        J_m: Rotor inertia (with the gear's input stage) [kg m^2].
        tau_c: Coulomb friction on the motor side [N m].
        U_supply: Supply voltage: limit of |u| [V]; None: no limit.
        omega_max: Largest motor speed |n qd| [rad/s]; None: no limit.
        I_peak: Largest motor current |i| [A]; None: no limit.
        I_cont: Largest RMS current over the step (thermal) [A]; None: not checked.
    """

    R_a: float = 0.436  # [Ohm]
    K_t: float = 0.022  # [N m/A]
    K_b: float = 0.022  # [V s/rad]
    n: float = 100.0  # [-]
    F_v: float = 0.0  # [N m s/rad]
    eta_g: float = 1.0  # [-]
    J_m: float = 0.0  # [kg m^2]
    tau_c: float = 0.0  # [N m]
    U_supply: float | None = None  # [V]
    omega_max: float | None = None  # [rad/s]
    I_peak: float | None = None  # [A]
    I_cont: float | None = None  # [A]

    def __post_init__(self) -> None:
        for name in ("R_a", "K_t", "K_b", "n"):
            _positive(self, name)
        for name in ("F_v", "J_m", "tau_c"):
            _non_negative(self, name)
        if not 0.0 < _finite(self, "eta_g") <= 1.0:
            raise ParameterError("eta_g", self.eta_g, "in (0, 1]")
        for name in ("U_supply", "omega_max", "I_peak", "I_cont"):
            _optional_positive(self, name)

    @property
    def has_electrical_limits(self) -> bool:
        """Whether any of U_supply, omega_max, I_peak, I_cont is given."""
        return any(
            getattr(self, n) is not None for n in ("U_supply", "omega_max", "I_peak", "I_cont")
        )


@dataclass(frozen=True)
class BusParams:
    """The DC bus that all joint drives share (docs/model.md, "physical model").

    Attributes:
        regeneration_efficiency: eps in [0, 1]: the share of the power that
            braking joints send back to the bus and that the supply gets back
            when the bus as a whole regenerates; the supply delivers
            max(P_bus, 0) + eps min(P_bus, 0) [-].
    """

    regeneration_efficiency: float = 1.0  # eps [-]

    def __post_init__(self) -> None:
        if not 0.0 <= _finite(self, "regeneration_efficiency") <= 1.0:
            raise ParameterError(
                "regeneration_efficiency", self.regeneration_efficiency, "in [0, 1]"
            )


RPM = 2.0 * math.pi / 60.0  # [rad/s] per rpm

#: The paper robot's physical motor profile (docs/model.md, "Physical model"), ASSUMPTIONS:
#: the paper's motor read as a 24 V, 120-150 W brushed DC motor with a 100:1
#: planetary gear (the paper gives only R_a, K_t, K_b and n).
PAPER_PHYSICAL_MOTOR = MotorParams(
    F_v=1e-6,  # [N m s/rad], motor side (assumed)
    eta_g=0.7,  # [-], planetary 100:1 (assumed)
    J_m=1.4e-5,  # [kg m^2], rotor and gear input (assumed)
    tau_c=2.5e-3,  # [N m], motor side (assumed)
    U_supply=24.0,  # [V]
    omega_max=12000.0 * RPM,  # [rad/s] (12,000 rpm, assumed)
    I_peak=30.0,  # [A] (assumed)
)
#: The paper's motor model for the energy of robots whose description gives no
#: motors: :data:`PAPER_PHYSICAL_MOTOR` without its electrical and speed limits.
PAPER_DRIVE_ENERGY_ONLY = MotorParams(
    F_v=PAPER_PHYSICAL_MOTOR.F_v,
    eta_g=PAPER_PHYSICAL_MOTOR.eta_g,
    J_m=PAPER_PHYSICAL_MOTOR.J_m,
    tau_c=PAPER_PHYSICAL_MOTOR.tau_c,
)
#: The paper robot's bus (docs/model.md, "Physical model"; assumed): half of the braking
#: power comes back.
PAPER_PHYSICAL_BUS = BusParams(regeneration_efficiency=0.5)


@dataclass(frozen=True)
class BipedParams:
    """The paper's 12-DOF biped (table 1): massless legs, lumped trunk.

    Attributes:
        thigh: Hip-knee length l_thigh [m].
        shank: Knee-ankle length l_shank [m].
        body_offset: Vertical distance from the hip joints up to the trunk COM l_body [m].
        ankle_offset: Vertical distance from the sole up to the ankle joint l_ankle [m].
        hip_width: Distance between the two hip joints l_hip [m].
        sole_length: Sole length 2a [m].
        sole_width: Sole width 2b [m].
        mass: Total mass m, lumped at the trunk COM [kg].
    """

    thigh: float = 0.3  # [m]
    shank: float = 0.3  # [m]
    body_offset: float = 0.2  # [m]
    ankle_offset: float = 0.05  # [m]
    hip_width: float = 0.12  # [m]
    sole_length: float = 0.2  # [m]
    sole_width: float = 0.1  # [m]
    mass: float = 60.0  # [kg]

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "hip_width":
                _non_negative(self, f.name)
            else:
                _positive(self, f.name)

    @property
    def leg_length(self) -> float:
        """l_thigh + l_shank [m]."""
        return self.thigh + self.shank

    @property
    def foot(self) -> FootParams:
        """The sole as :class:`FootParams` (with the paper's default eta)."""
        return FootParams(half_length=self.sole_length / 2, half_width=self.sole_width / 2)
