"""Evaluation of candidate gaits: pattern -> whole body -> energy -> constraints.

The pipeline reads like the method (paper section III, steps 1-5):

1. the COM/ZMP pattern of one step (proposed, fixed or natural ZMP),
2. the swing foot and the support-leg load share w(t),
3. both legs' joint angles, speeds and torques (Pinocchio IK and Jacobians,
   or the vectorised closed form on the paper's leg),
4. the energy of the 12 DC motors and the specific resistance J = E / (m g S),
5. the four constraints GC, SC, FFL, YML with their worst values and times.

:class:`Problem` holds everything that is fixed while S and z_c vary (robot,
foot and allowable ZMP region, limits, motors, model options);
:meth:`Problem.score` evaluates a batch of candidates for the optimiser and
:meth:`Problem.evaluate` one candidate with its sampled trajectories
(:class:`EvalResult`, savable to .npz and exportable to CSV).
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import numpy as np

from gaitplan.exceptions import ParameterError, UnreachablePoseError
from gaitplan.fileio import atomic_write
from gaitplan.model.forces import com_force, support_share
from gaitplan.model.methods import METHODS, make_pattern
from gaitplan.model.params import GRAVITY, FootParams, GaitParams, Limits, MotorParams
from gaitplan.model.pattern import GaitBatch
from gaitplan.model.swing import swing_foot
from gaitplan.robot.biped import Robot, load_paper_robot
from gaitplan.robot.kinematics import leg_extension, leg_motion
from gaitplan.scoring import constraints as con
from gaitplan.scoring.energy import (
    COEFFICIENTS,
    integrate,
    joint_power,
    power_coefficients,
    specific_resistance,
    step_energy,
    supply_power,
)

#: The four constraints, in the order of the paper (section II.2).
CONSTRAINT_NAMES = ("geometry", "zmp", "friction", "yaw")
FORCE_CONVENTIONS = ("physical", "as_printed")
KINEMATICS = ("fast", "reference")


@dataclass(frozen=True)
class ModelOptions:
    """The named choices of MODEL.md (defaults as decided there).

    Attributes:
        method: Pattern: "proposed", "fixed", "natural1" or "natural2".
        force_convention: "physical" F = m (xdd, ydd, g) or "as_printed" m (-xdd, -ydd, g).
        coefficients: Energy coefficients "consistent" or "as_printed" (MODEL.md section 8).
        regeneration: True: signed energy; False: negative joint power counts as zero.
        n_samples: Uniform samples per step (phase boundaries are added, twice each).
        kinematics: "fast" (closed form where the leg allows it) or "reference" (Pinocchio).
    """

    method: str = "proposed"
    force_convention: str = "physical"
    coefficients: str = "consistent"
    regeneration: bool = True
    n_samples: int = 64
    kinematics: str = "fast"

    def __post_init__(self) -> None:
        choices = {
            "method": tuple(METHODS),
            "force_convention": FORCE_CONVENTIONS,
            "coefficients": COEFFICIENTS,
            "kinematics": KINEMATICS,
        }
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise ParameterError(name, getattr(self, name), " or ".join(map(repr, allowed)))
        if not isinstance(self.regeneration, bool):
            raise ParameterError("regeneration", self.regeneration, "True or False")
        if int(self.n_samples) != self.n_samples or self.n_samples < 8:
            raise ParameterError("n_samples", self.n_samples, "an integer >= 8")


@dataclass(frozen=True)
class Scores:
    """Scores of K candidates, arrays of shape (K,).

    ``margin`` is each constraint's normalised slack (>= 0 where it holds);
    ``msr`` and ``energy`` are NaN where the legs cannot reach (GC violated).
    """

    step_length: np.ndarray  # [m]
    com_height: np.ndarray  # [m]
    msr: np.ndarray  # [-]
    energy: np.ndarray  # [J]
    feasible: np.ndarray  # bool
    ok: dict[str, np.ndarray]
    worst: dict[str, np.ndarray]
    time: dict[str, np.ndarray]
    margin: dict[str, np.ndarray]

    @staticmethod
    def concatenate(parts: Sequence[Scores]) -> Scores:
        """Join scores of several batches in order."""

        def cat(get):
            return np.concatenate([get(p) for p in parts])

        def cat_dict(name):
            return {n: cat(lambda p, n=n: getattr(p, name)[n]) for n in CONSTRAINT_NAMES}

        return Scores(
            step_length=cat(lambda p: p.step_length),
            com_height=cat(lambda p: p.com_height),
            msr=cat(lambda p: p.msr),
            energy=cat(lambda p: p.energy),
            feasible=cat(lambda p: p.feasible),
            ok=cat_dict("ok"),
            worst=cat_dict("worst"),
            time=cat_dict("time"),
            margin=cat_dict("margin"),
        )


@dataclass(frozen=True)
class ConstraintSummary:
    """One constraint of one candidate: whether it holds, its worst value and when."""

    ok: bool
    worst: float  # in the constraint's unit (see gaitplan.scoring.constraints)
    limit: float
    time: float  # [s], time of the worst sample

    def as_dict(self) -> dict:
        return {
            "ok": bool(self.ok),
            "worst": json_number(self.worst),
            "limit": json_number(self.limit),
            "time": json_number(self.time),
        }


@dataclass(frozen=True)
class EvalResult:
    """One evaluated step (left foot supporting, t from -T/2 to T/2; MODEL.md section 1).

    Sample arrays have N rows; a phase boundary appears twice (left and right limits).
    Joint arrays have 12 columns in the order of ``joint_names``.
    """

    # the candidate
    speed: float  # V [m/s]
    step_length: float  # S [m]
    com_height: float  # z_c [m]
    step_width: float  # W [m]
    clearance: float  # C [m]
    dsp_ratio: float  # [-]
    eta: float  # [-]
    sole_half_length: float  # a [m]
    sole_half_width: float  # b [m]
    mass: float  # [kg]
    gravity: float  # [m/s^2]
    options: ModelOptions
    robot_name: str
    joint_names: tuple[str, ...]
    # scores
    msr: float  # J [-]
    energy_J: float  # E [J]
    feasible: bool
    constraints: dict[str, ConstraintSummary]
    joint_heat: np.ndarray  # (12,) [J]
    joint_mechanical: np.ndarray  # (12,) [J]
    joint_viscous: np.ndarray  # (12,) [J]
    joint_energy: np.ndarray  # (12,) [J]
    # trajectories
    t: np.ndarray  # (N,) [s]
    phase: np.ndarray  # (N,) 0 first DSP, 1 SSP, 2 last DSP
    com: np.ndarray  # (N, 3) [m]
    com_vel: np.ndarray  # (N, 3) [m/s]
    com_acc: np.ndarray  # (N, 3) [m/s^2]
    zmp: np.ndarray  # (N, 2) [m]
    left_sole: np.ndarray  # (N, 3) [m]
    right_sole: np.ndarray  # (N, 3) [m]
    left_sole_vel: np.ndarray  # (N, 3) [m/s]
    right_sole_vel: np.ndarray  # (N, 3) [m/s]
    w_support: np.ndarray  # (N,) share of the force on the support (left) leg [-]
    force: np.ndarray  # (N, 3) total leg force on the trunk COM [N]
    q: np.ndarray  # (N, 12) [rad]
    qd: np.ndarray  # (N, 12) [rad/s]
    tau: np.ndarray  # (N, 12) [N m]
    power: np.ndarray  # (N, 12) electrical power per joint [W]

    @property
    def period(self) -> float:
        """T = S / V [s]."""
        return self.step_length / self.speed

    def infeasible_because(self) -> list[str]:
        """Why the gait is infeasible: the violated constraints, and ``"msr not finite"``
        when the energy per metre is not a finite number; empty when it is feasible."""
        why = [name for name, c in self.constraints.items() if not c.ok]
        if not math.isfinite(self.msr):
            why.append("msr not finite")
        return why

    def summary(self) -> dict:
        """JSON-ready scores and parameters (no trajectories)."""
        return {
            "robot": self.robot_name,
            "speed": self.speed,
            "step_length": self.step_length,
            "com_height": self.com_height,
            "step_time": self.period,
            "eta": self.eta,
            "options": asdict(self.options),
            "msr": json_number(self.msr),
            "energy_J": json_number(self.energy_J),
            "feasible": bool(self.feasible),
            "infeasible_because": self.infeasible_because(),
            "constraints": {n: c.as_dict() for n, c in self.constraints.items()},
            "joint_energy_J": {
                name: {
                    "total": json_number(self.joint_energy[i]),
                    "heat": json_number(self.joint_heat[i]),
                    "mechanical": json_number(self.joint_mechanical[i]),
                    "viscous": json_number(self.joint_viscous[i]),
                }
                for i, name in enumerate(self.joint_names)
            },
        }

    # -- files ------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write a lossless .npz (arrays as they are, the rest as JSON), atomically."""
        meta = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in _ARRAYS}
        meta["options"] = asdict(self.options)
        meta["constraints"] = {n: asdict(c) for n, c in self.constraints.items()}
        meta["joint_names"] = list(self.joint_names)
        meta["format"] = "gaitplan.EvalResult/1"
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        path = Path(path)

        def write(f):
            np.savez(f, meta=np.array(json.dumps(meta)), **arrays)

        return atomic_write(path, write, binary=True)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> EvalResult:
        """Read a file written by :meth:`save`, every member and field checked first.

        Raises:
            ResultFileError: not such a file, or a member or field is not what it
                should be (see :mod:`gaitplan.scoring.resultfile`).
        """
        from gaitplan.scoring.resultfile import read_result

        return cls(**read_result(path, cls, _ARRAYS))

    def csv_columns(self) -> list[str]:
        """Column names of :meth:`to_csv`."""
        cols = ["t", "com_x", "com_y", "com_z", "com_vx", "com_vy", "com_ax", "com_ay"]
        cols += ["zmp_x", "zmp_y", "left_sole_x", "left_sole_y", "left_sole_z"]
        cols += ["right_sole_x", "right_sole_y", "right_sole_z", "w_support"]
        for prefix in ("q", "qd", "tau"):
            cols += [f"{prefix}_{j}" for j in self.joint_names]
        return cols

    def csv_table(self) -> np.ndarray:
        """The sampled step as an (N, columns) array in the order of :meth:`csv_columns`."""
        return np.column_stack(
            [
                self.t,
                self.com,
                self.com_vel[:, :2],
                self.com_acc[:, :2],
                self.zmp,
                self.left_sole,
                self.right_sole,
                self.w_support,
                self.q,
                self.qd,
                self.tau,
            ]
        )

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write the sampled step, one row per sample, SI units, atomically.

        Values are written with 17 significant digits (``repr``), so reading the
        CSV back gives the arrays exactly.
        """
        table = self.csv_table()
        cols = self.csv_columns()

        def write(f):
            w = csv.writer(f)
            w.writerow(cols)
            for row in table:
                w.writerow([repr(float(v)) for v in row])

        return atomic_write(path, write)


#: The array fields of an EvalResult (stored as .npz arrays; the rest goes in its JSON).
_ARRAYS = (
    "joint_heat",
    "joint_mechanical",
    "joint_viscous",
    "joint_energy",
    "t",
    "phase",
    "com",
    "com_vel",
    "com_acc",
    "zmp",
    "left_sole",
    "right_sole",
    "left_sole_vel",
    "right_sole_vel",
    "w_support",
    "force",
    "q",
    "qd",
    "tau",
    "power",
)


def json_number(x: float) -> float | None:
    """x as a float for JSON, None where it is not finite (JSON has no NaN)."""
    x = float(x)
    return x if math.isfinite(x) else None


@dataclass(frozen=True)
class _Step:
    """One batch of candidates up to the legs: what Problem.score and evaluate share."""

    gaits: GaitBatch
    pattern: object
    smp: object
    com: np.ndarray
    com_vel: np.ndarray
    left: np.ndarray
    left_vel: np.ndarray
    right: np.ndarray
    right_vel: np.ndarray
    force: np.ndarray
    w: np.ndarray
    results: dict
    reachable: np.ndarray  # indices of the candidates whose legs reach (GC holds)


class Problem:
    """Everything fixed while (S, z_c) varies: robot, foot/AZR, limits, motors, options.

    Args:
        robot: A loaded :class:`~gaitplan.robot.biped.Robot` (default: the paper's biped).
        foot: Sole half sizes and the ZMP allowance eta.
        limits: mu, Y_max and the leg margin of GC.
        motors: One motor for all joints or one per joint (robot joint order).
        options: The model options.
        step_width: W [m] (default None: the robot's stance width, the lateral
            distance of its soles in the reference configuration; 0.12 m for
            the paper's robot).
        clearance: C [m].
        dsp_ratio: T_ds / T.
        gravity: g [m/s^2].
    """

    def __init__(
        self,
        robot: Robot | None = None,
        foot: FootParams | None = None,
        limits: Limits | None = None,
        motors: MotorParams | Sequence[MotorParams] | None = None,
        options: ModelOptions | None = None,
        step_width: float | None = None,
        clearance: float = 0.03,
        dsp_ratio: float = 0.2,
        gravity: float = GRAVITY,
    ):
        self.robot = robot if robot is not None else load_paper_robot()
        self.foot = foot or FootParams()
        self.limits = limits or Limits()
        self.motors = motors if motors is not None else MotorParams()
        self.options = options or ModelOptions()
        if step_width is None:
            step_width = self.robot.stance_width
        # Validate the shared gait scalars once, through GaitParams.
        GaitParams(1.0, 1.0, 1.0, step_width, clearance, dsp_ratio, gravity)
        self.step_width = float(step_width)
        self.clearance = float(clearance)
        self.dsp_ratio = float(dsp_ratio)
        self.gravity = float(gravity)
        leg_joints = {j for leg in self.robot.legs.values() for j in leg.joint_names}
        #: The 12 actuated leg joints, in the robot's q order (columns of q, qd, tau).
        self.joint_names = tuple(j for j in self.robot.joint_names if j in leg_joints)
        self.coeffs = power_coefficients(
            self.motors, len(self.joint_names), self.options.coefficients
        )

    def arguments(self) -> dict:
        """The constructor arguments that rebuild this problem."""
        return {
            "robot": self.robot,
            "foot": self.foot,
            "limits": self.limits,
            "motors": self.motors,
            "options": self.options,
            "step_width": self.step_width,
            "clearance": self.clearance,
            "dsp_ratio": self.dsp_ratio,
            "gravity": self.gravity,
        }

    def replace(self, **changes) -> Problem:
        """A copy (of the same class) with some constructor arguments changed."""
        kwargs = self.arguments()
        unknown = set(changes) - set(kwargs)
        if unknown:
            raise ParameterError("Problem.replace", sorted(unknown), f"among {sorted(kwargs)}")
        return type(self)(**{**kwargs, **changes})

    def with_options(self, **changes) -> Problem:
        """A copy with some model options changed."""
        return self.replace(options=replace(self.options, **changes))

    def com_height_range(self) -> tuple[float, float]:
        """(lowest, highest) z_c [m] at which the legs can stand at all.

        Standing with the COM midway between the feet: below the lowest the hips
        would be under the ankles, above the highest no leg reaches its sole
        within (1 - leg_margin) of its length.
        """
        lo, hi = -math.inf, math.inf
        for leg, side in ((self.robot.legs["left"], 1.0), (self.robot.legs["right"], -1.0)):
            sole = np.array([0.0, side * self.step_width / 2, 0.0])
            d0 = (sole + leg.ankle) - (-self.robot.com_offset + leg.hip)  # at z_c = 0
            reach = (1.0 - self.limits.leg_margin) * leg.length
            lateral2 = d0[0] ** 2 + d0[1] ** 2
            top = d0[2] + math.sqrt(reach**2 - lateral2) if lateral2 < reach**2 else -math.inf
            lo, hi = max(lo, d0[2]), min(hi, top)
        return float(lo), float(hi)

    def check_com_height(self, com_height: float) -> None:
        """Raise ParameterError naming ``com_height`` when the legs cannot stand at it."""
        lo, hi = self.com_height_range()
        if not lo < com_height <= hi:
            raise ParameterError(
                "com_height",
                com_height,
                f"in ({lo:.4g}, {hi:.4g}] m, where the legs of {self.robot.model.name} "
                f"can stand (leg margin {self.limits.leg_margin:g})",
            )

    # -- batch ----------------------------------------------------------------
    def _gaits(self, speed, S, z) -> GaitBatch:
        S = np.atleast_1d(np.asarray(S, dtype=float))
        z = np.atleast_1d(np.asarray(z, dtype=float))
        V = np.broadcast_to(np.asarray(speed, dtype=float), S.shape)
        return GaitBatch(
            V,
            S,
            z,
            step_width=self.step_width,
            clearance=self.clearance,
            dsp_ratio=self.dsp_ratio,
            gravity=self.gravity,
        )

    def _geometry(self, gaits: GaitBatch):
        """Pattern samples and world-frame COM and sole trajectories (K, N, 3)."""
        pattern = make_pattern(self.options.method, gaits, self.foot)
        smp = pattern.sample(self.options.n_samples)
        st = smp.state
        k, n = smp.t.shape
        zc = np.broadcast_to(gaits.com_height, (k, n))
        zeros = np.zeros((k, n))
        com = np.stack([st.x, st.y, zc], axis=-1)
        com_vel = np.stack([st.xd, st.yd, zeros], axis=-1)
        sw = swing_foot(gaits, smp.t, smp.phase)
        half_w = np.full((k, n), self.step_width / 2)
        left = np.stack([zeros, half_w, zeros], axis=-1)
        left_vel = np.zeros((k, n, 3))
        right = np.stack([sw.x, -half_w, sw.z], axis=-1)
        right_vel = np.stack([sw.xd, zeros, sw.zd], axis=-1)
        return pattern, smp, com, com_vel, left, left_vel, right, right_vel

    def _gc(self, smp, com, left, right) -> con.ConstraintResult:
        legs = self.robot.legs
        ext = np.maximum(
            leg_extension(self.robot, legs["left"], com, left),
            leg_extension(self.robot, legs["right"], com, right),
        )
        reach = (1.0 - self.limits.leg_margin) * min(leg.length for leg in legs.values())
        return con.geometry_result(ext, smp.t, reach)

    def geometry_margin(self, speed, S, z) -> np.ndarray:
        """GC slack (reach - max |hip - ankle|) / reach of K candidates, no IK needed."""
        gaits = self._gaits(speed, S, z)
        _, smp, com, _, left, _, right, _ = self._geometry(gaits)
        gc = self._gc(smp, com, left, right)
        return (gc.limit - np.asarray(gc.worst)) / gc.limit

    def _step(self, speed, S, z) -> _Step:
        """Pattern, world trajectories, leg forces and the four constraints of K candidates."""
        gaits = self._gaits(speed, S, z)
        pattern, smp, com, com_vel, left, left_vel, right, right_vel = self._geometry(gaits)
        results = {"geometry": self._gc(smp, com, left, right)}
        force = com_force(smp.state, self.robot.mass, self.gravity, self.options.force_convention)
        w = support_share(pattern, smp)
        results["zmp"] = con.zmp_stability(smp, pattern, self.foot)
        results["friction"] = con.friction(smp, pattern, self.limits)
        results["yaw"] = con.yaw_moment(
            smp, pattern, self.robot.mass, self.limits, self.options.force_convention, w
        )
        reach = np.asarray(results["geometry"].ok, dtype=bool).reshape(len(gaits))
        return _Step(gaits, pattern, smp, com, com_vel, left, left_vel, right, right_vel, force, w,
                     results, np.flatnonzero(reach))  # fmt: skip

    def _energies(self, step: _Step, idx: np.ndarray) -> np.ndarray:
        """Energy of one step [J] of the candidates ``idx``; NaN where the IK fails."""
        try:
            power = sum(
                supply_power(m.tau, m.qd, self.coeffs.take(cols), self.options.regeneration)
                for _, cols, m in self._leg_motions(step, idx)
            )
        except UnreachablePoseError:
            if idx.size == 1:
                return np.array([np.nan])
            return np.concatenate([self._energies(step, idx[i : i + 1]) for i in range(idx.size)])
        return integrate(power, step.smp.t[idx])

    def _leg_motions(self, step: _Step, idx: np.ndarray | None = None):
        """(leg, its columns among joint_names, LegMotion) for candidates ``idx``.

        By default, every candidate whose legs reach (GC holds).
        """
        idx = step.reachable if idx is None else idx
        w = step.w[idx, :, None]
        for leg, sole, sole_vel, share in (
            (self.robot.legs["left"], step.left, step.left_vel, w),
            (self.robot.legs["right"], step.right, step.right_vel, 1.0 - w),
        ):
            motion = leg_motion(
                self.robot,
                leg,
                step.com[idx],
                step.com_vel[idx],
                sole[idx],
                sole_vel[idx],
                share * step.force[idx],
                method=self.options.kinematics,
                t=step.smp.t[idx],
            )
            cols = [self.joint_names.index(j) for j in leg.joint_names]
            yield leg, cols, motion

    def score(self, speed: float, S, z) -> Scores:
        """Score K candidates (S[k], z[k]) at one speed; arrays (K,)."""
        step = self._step(speed, S, z)
        k = len(step.gaits)
        e_total = np.full(k, np.nan)
        if step.reachable.size:
            e_total[step.reachable] = self._energies(step, step.reachable)
        msr = specific_resistance(
            e_total, self.robot.mass, self.gravity, step.gaits.step_length[:, 0]
        )
        results = step.results
        ok = {n: np.asarray(r.ok, dtype=bool).reshape(k) for n, r in results.items()}
        # A pose the IK cannot reach although GC holds (e.g. a knee folded flat) is a
        # geometric failure too.
        ok["geometry"] = ok["geometry"] & np.isfinite(e_total)
        worst = {n: np.asarray(r.worst, dtype=float).reshape(k) for n, r in results.items()}
        time = {n: np.asarray(r.time, dtype=float).reshape(k) for n, r in results.items()}
        margin = {n: _margin(n, results[n], self.foot) for n in CONSTRAINT_NAMES}
        # A candidate whose MSR is not finite (e.g. S so small that T underflows) has no
        # meaningful energy: it is infeasible, whatever the constraints say.
        feasible = np.logical_and.reduce([ok[n] for n in CONSTRAINT_NAMES]) & np.isfinite(msr)
        return Scores(
            step_length=step.gaits.step_length[:, 0].copy(),
            com_height=step.gaits.com_height[:, 0].copy(),
            msr=msr,
            energy=e_total,
            feasible=feasible,
            ok=ok,
            worst=worst,
            time=time,
            margin=margin,
        )

    def evaluate(self, speed: float, step_length: float, com_height: float) -> EvalResult:
        """One candidate with its sampled trajectories and per-joint energies."""
        gait = GaitParams(
            speed,
            step_length,
            com_height,
            self.step_width,
            self.clearance,
            self.dsp_ratio,
            self.gravity,
        )
        step = self._step(gait.speed, gait.step_length, gait.com_height)
        smp, results = step.smp, step.results
        n, nj = smp.t.shape[1], len(self.joint_names)
        q, qd, tau = (np.full((1, n, nj), np.nan) for _ in range(3))
        if step.reachable.size:
            for _, cols, m in self._leg_motions(step):
                q[..., cols], qd[..., cols], tau[..., cols] = m.q, m.qd, m.tau
        energy = step_energy(smp.t, tau, qd, self.coeffs, self.options.regeneration)
        e_total = energy.total.sum(axis=-1)
        msr = specific_resistance(e_total, self.robot.mass, self.gravity, gait.step_length)
        st = smp.state
        cons = {
            n: ConstraintSummary(
                ok=bool(np.asarray(results[n].ok).reshape(-1)[0]),
                worst=float(np.asarray(results[n].worst).reshape(-1)[0]),
                limit=float(results[n].limit),
                time=float(np.asarray(results[n].time).reshape(-1)[0]),
            )
            for n in CONSTRAINT_NAMES
        }
        reach = cons["geometry"].ok
        acc = np.stack([st.xdd[0], st.ydd[0], np.zeros_like(st.xdd[0])], axis=-1)
        power = sum(p[0] for p in joint_power(tau, qd, self.coeffs))
        eta = 0.0 if self.options.method == "fixed" else self.foot.eta
        return EvalResult(
            speed=gait.speed,
            step_length=gait.step_length,
            com_height=gait.com_height,
            step_width=gait.step_width,
            clearance=gait.clearance,
            dsp_ratio=gait.dsp_ratio,
            eta=eta,
            sole_half_length=self.foot.half_length,
            sole_half_width=self.foot.half_width,
            mass=float(self.robot.mass),
            gravity=gait.gravity,
            options=self.options,
            robot_name=self.robot.model.name,
            joint_names=self.joint_names,
            msr=float(msr[0]) if reach else math.nan,
            energy_J=float(e_total[0]) if reach else math.nan,
            feasible=all(c.ok for c in cons.values()) and bool(np.isfinite(msr[0])),
            constraints=cons,
            joint_heat=energy.heat[0],
            joint_mechanical=energy.mechanical[0],
            joint_viscous=energy.viscous[0],
            joint_energy=energy.total[0],
            t=smp.t[0],
            phase=smp.phase[0],
            com=step.com[0],
            com_vel=step.com_vel[0],
            com_acc=acc,
            zmp=np.stack([st.p[0], st.q[0]], axis=-1),
            left_sole=step.left[0],
            right_sole=step.right[0],
            left_sole_vel=step.left_vel[0],
            right_sole_vel=step.right_vel[0],
            w_support=step.w[0],
            force=step.force[0],
            q=q[0],
            qd=qd[0],
            tau=tau[0],
            power=power,
        )


def _margin(name: str, res: con.ConstraintResult, foot: FootParams) -> np.ndarray:
    """Normalised slack of a constraint, >= 0 where it holds."""
    worst = np.asarray(res.worst, dtype=float).reshape(-1)
    if name == "zmp":  # worst is a signed distance outside the region [m], limit 0
        return (res.limit - worst) / foot.half_length
    return (res.limit - worst) / res.limit


def evaluate(
    speed: float,
    step_length: float,
    com_height: float,
    *,
    robot: Robot | None = None,
    eta: float = 0.6,
    method: str = "proposed",
    force_convention: str = "physical",
    coefficients: str = "consistent",
    regeneration: bool = True,
    motors: MotorParams | Sequence[MotorParams] | None = None,
    limits: Limits | None = None,
    **problem_kwargs,
) -> EvalResult:
    """One candidate gait, evaluated: a shortcut for ``Problem(...).evaluate(V, S, z_c)``.

    Args:
        speed: V [m/s].
        step_length: S [m].
        com_height: z_c [m].
        robot: The robot (default: the paper's biped).
        eta: ZMP allowance factor in [0, 1).
        method: "proposed", "fixed", "natural1" or "natural2".
        force_convention: "physical" or "as_printed".
        coefficients: "consistent" or "as_printed".
        regeneration: Whether braking joints return energy.
        motors: One motor for every joint, or one per joint.
        limits: mu, Y_max, leg margin.
        **problem_kwargs: Further :class:`Problem` arguments (step_width, clearance, ...).
    """
    problem = Problem(
        robot,
        foot=FootParams(eta=eta),
        limits=limits,
        motors=motors,
        options=ModelOptions(
            method=method,
            force_convention=force_convention,
            coefficients=coefficients,
            regeneration=regeneration,
        ),
        **problem_kwargs,
    )
    return problem.evaluate(speed, step_length, com_height)
