"""Evaluation of candidate gaits: pattern -> constraints -> whole body -> energy (docs/model.md).

The pipeline reads like the method (paper section III, steps 1-5):

1. the COM/ZMP pattern of one step (proposed, fixed or natural ZMP), the swing
   foot, the leg force and the support-leg load share w(t)
   (:class:`~gaitplan.scoring.step.PatternStep`),
2. the constraints that need only that (``needs="pattern"``; the geometric one
   prunes the candidates whose legs cannot reach),
3. both legs' joint angles, speeds and torques, once
   (:class:`~gaitplan.scoring.step.MotionStep`), then the constraints that need
   the motion,
4. the energy of the motors and the specific resistance J = E / (m g S).

:class:`Problem` holds everything that is fixed while S and z_c vary (robot,
foot and allowable ZMP region, limits, motors, model options, constraints).
:meth:`Problem.score` evaluates a batch of candidates for the optimiser and
:meth:`Problem.evaluate` one candidate with its sampled trajectories
(:class:`~gaitplan.scoring.results.EvalResult`): the same computation, the
second keeping what the first throws away.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from gaitplan.exceptions import ParameterError, UnreachablePoseError
from gaitplan.model.forces import com_force, support_share
from gaitplan.model.methods import make_pattern
from gaitplan.model.params import (
    DEFAULT_CLEARANCE,
    DEFAULT_DSP_RATIO,
    GRAVITY,
    PAPER_DRIVE_ENERGY_ONLY,
    PAPER_PHYSICAL_BUS,
    PAPER_PHYSICAL_MOTOR,
    BusParams,
    FootParams,
    GaitParams,
    Limits,
    MotorParams,
)
from gaitplan.model.pattern import GaitBatch, StepSamples
from gaitplan.model.swing import swing_foot, swing_foot_acceleration
from gaitplan.robot.biped import Robot, load_paper_robot
from gaitplan.robot.kinematics import leg_motion
from gaitplan.scoring import drive as drives
from gaitplan.scoring.constraints import (
    LIMIT_CONSTRAINTS,
    Constraint,
    ConstraintResult,
    paper_constraints,
    physical_constraints,
)
from gaitplan.scoring.dynamics import (
    WholeBodyMotion,
    body_model,
    reference_dynamics,
    scatter,
    whole_body_dynamics,
)
from gaitplan.scoring.energy import (
    JointEnergy,
    integrate,
    joint_power,
    power_coefficients,
    specific_resistance,
    step_energy,
    supply_power,
)
from gaitplan.scoring.fused import fused_feasible_msr, fused_reach_margin, fused_scores
from gaitplan.scoring.limits import LIMIT_NAMES, joint_limits, joint_report
from gaitplan.scoring.options import ModelOptions
from gaitplan.scoring.results import ConstraintSummary, EvalResult, Scores
from gaitplan.scoring.step import MotionStep, PatternStep

__all__ = ["EvalResult", "ModelOptions", "Problem", "Scores", "evaluate"]


@dataclass(frozen=True, eq=False)
class _Scored:
    """What one pass of the pipeline gives: the scores, the motion and each constraint's result."""

    scores: Scores
    step: MotionStep
    results: dict[str, ConstraintResult]


class Problem:
    """Everything fixed while (S, z_c) varies: robot, foot/AZR, limits, motors, options.

    Args:
        robot: A loaded :class:`~gaitplan.robot.biped.Robot` (default: the paper's biped).
        foot: Sole half sizes and the ZMP allowance eta.
        limits: mu, Y_max and the leg margin of GC.
        motors: One motor for all joints or one per joint (robot joint order);
            default :func:`default_motor`.
        options: The model options.
        step_width: W [m] (default None: the robot's stance width, the lateral
            distance of its soles in the reference configuration; 0.12 m for
            the paper's robot).
        clearance: C [m].
        dsp_ratio: T_ds / T.
        gravity: g [m/s^2].
        constraints: The constraints a gait must satisfy (default: under the paper's
            model :func:`~gaitplan.scoring.constraints.paper_constraints`, GC, SC,
            FFL, YML and the URDF's joint position limits; under the physical model
            :func:`~gaitplan.scoring.constraints.physical_constraints`); names must be
            unique.
        bus: The drives' shared DC bus (physical model; default: the paper robot's
            assumed eps = 0.5, :data:`~gaitplan.model.params.PAPER_PHYSICAL_BUS`).
    """

    def __init__(
        self,
        robot: Robot | None = None,
        foot: FootParams | None = None,
        limits: Limits | None = None,
        motors: MotorParams | Sequence[MotorParams] | None = None,
        options: ModelOptions | None = None,
        step_width: float | None = None,
        clearance: float = DEFAULT_CLEARANCE,
        dsp_ratio: float = DEFAULT_DSP_RATIO,
        gravity: float = GRAVITY,
        constraints: Sequence[Constraint] | None = None,
        bus: BusParams | None = None,
    ):
        self.robot = robot if robot is not None else load_paper_robot()
        self.foot = foot or FootParams()
        self.limits = limits or Limits()
        self.options = options or ModelOptions()
        #: Which constructor arguments were left to their model-dependent defaults.
        self._defaulted = {"motors": motors is None, "bus": bus is None,
                           "constraints": constraints is None}  # fmt: skip
        self.motors = motors if motors is not None else default_motor(self.robot, self.options)
        self.bus = bus if bus is not None else PAPER_PHYSICAL_BUS
        if not isinstance(self.bus, BusParams):
            raise ParameterError("bus", self.bus, "a BusParams")
        if step_width is None:
            step_width = self.robot.stance_width
        # Validate the shared gait scalars once, through GaitParams.
        GaitParams(1.0, 1.0, 1.0, step_width, clearance, dsp_ratio, gravity)
        self.step_width = float(step_width)
        self.clearance = float(clearance)
        self.dsp_ratio = float(dsp_ratio)
        self.gravity = float(gravity)
        #: The actuated leg joints, in the robot's q order (columns of q, qd, tau).
        self.joint_names = self.robot.leg_joint_names
        self.coeffs = power_coefficients(
            self.motors, len(self.joint_names), self.options.coefficients
        )
        #: The URDF's limits of the leg joints.
        self.joint_limits = joint_limits(self.robot, self.joint_names)
        #: The drives (physical model; under the paper's model the ideal drive of its
        #: section 8, which gives its currents and voltages).
        self.drive = drives.DriveParams.from_motors(
            self.motors if self.physical else _paper_motors(self.motors, self.joint_names),
            len(self.joint_names),
        )
        if constraints is None:
            constraints = physical_constraints(self) if self.physical else paper_constraints(self)
        self.constraints = _check_constraints(constraints)
        self._settings: dict | None = None

    @property
    def _trunk_com(self) -> np.ndarray:
        """Where the planned COM sits in the trunk frame, standing [m]: the trunk-COM frame
        (the paper's model), the whole-body COM of the reference posture (the physical one)."""
        if self.physical:
            return body_model(self.robot).reference_com
        return self.robot.com_offset

    @property
    def physical(self) -> bool:
        """Whether the problem uses the physical model (``options.model``)."""
        return self.options.model == "physical"

    @property
    def constraint_names(self) -> tuple[str, ...]:
        """The names of :attr:`constraints`, in order (the keys of scores and results)."""
        return tuple(c.name for c in self.constraints)

    def arguments(self) -> dict:
        """The constructor arguments that rebuild this problem.

        Motors, bus and constraints left to their defaults are None, so that a copy
        with another ``model`` gets that model's defaults.
        """
        given = {
            name: None if self._defaulted[name] else getattr(self, name)
            for name in ("motors", "bus", "constraints")
        }
        return {
            "robot": self.robot,
            "foot": self.foot,
            "limits": self.limits,
            "options": self.options,
            "step_width": self.step_width,
            "clearance": self.clearance,
            "dsp_ratio": self.dsp_ratio,
            "gravity": self.gravity,
            **given,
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

    def __getstate__(self) -> dict:
        """Pickle with the settings computed here, so that worker processes never need to
        record them (no ``git`` subprocess in a worker)."""
        state = self.__dict__.copy()
        state["_settings"] = self.settings()
        return state

    def settings(self) -> dict:
        """Everything needed to rebuild this problem, JSON-ready (computed once).

        See :func:`gaitplan.scoring.provenance.problem_settings`; the problem must
        not be changed in place after the first call.
        """
        if self._settings is None:
            from gaitplan.scoring.provenance import problem_settings

            self._settings = problem_settings(self)
        return self._settings

    # -- reach --------------------------------------------------------------
    def leg_reach(self) -> tuple[float, float]:
        """(shortest, longest) hip-to-ankle distance [m] both legs reach with the leg margin.

        Longest (1 - m_leg) l, shortest l_min + m_leg l (l the leg's straight
        length, l_min the shortest reach its knee limit allows), over both legs;
        docs/model.md, "Constraints" (GC).
        """
        m = self.limits.leg_margin
        legs = self.robot.legs.values()
        shortest = max(leg.min_length + m * leg.length for leg in legs)
        longest = (1.0 - m) * min(leg.length for leg in legs)
        return float(shortest), float(longest)

    def com_height_range(self) -> tuple[float, float]:
        """(lowest, highest) z_c [m] at which the legs can stand at all.

        Standing with the COM midway between the feet, |hip - ankle| of both legs
        within :meth:`leg_reach`: below the lowest a knee would have to bend
        beyond its limit (or the hips sink under the ankles), above the highest
        no leg reaches its sole.
        """
        shortest, longest = self.leg_reach()
        lo, hi = -math.inf, math.inf
        for leg, side in ((self.robot.legs["left"], 1.0), (self.robot.legs["right"], -1.0)):
            sole = np.array([0.0, side * self.step_width / 2, 0.0])
            d0 = (sole + leg.ankle) - (-self._trunk_com + leg.hip)  # at z_c = 0
            lateral2 = d0[0] ** 2 + d0[1] ** 2
            top = d0[2] + math.sqrt(longest**2 - lateral2) if lateral2 < longest**2 else -math.inf
            bottom = d0[2] + math.sqrt(max(shortest**2 - lateral2, 0.0))
            lo, hi = max(lo, bottom), min(hi, top)
        return float(lo), float(hi)

    def check_can_stand(self) -> None:
        """Raise ParameterError naming the leg margin when the legs can stand at no z_c.

        That happens when the knees' range keeps the legs longer than the margin
        allows (a knee that can hardly bend, say): docs/model.md section 6. A step width
        that puts a sole beyond its leg's reach sideways, or a clearance the swing foot
        cannot rise by (at least the leg's length), is named instead.
        """
        shortest, longest = self.leg_reach()
        for leg, side in ((self.robot.legs["left"], 1.0), (self.robot.legs["right"], -1.0)):
            sole = np.array([0.0, side * self.step_width / 2, 0.0])
            d0 = (sole + leg.ankle) - (-self._trunk_com + leg.hip)
            sideways = math.hypot(d0[0], d0[1])  # no square: a width of 1e300 m overflows it
            if not sideways < longest:
                raise ParameterError(
                    "step_width",
                    self.step_width,
                    f"one the legs of {self.robot.model.name} can stand at: it puts a sole "
                    f"{sideways:.4g} m sideways of its hip, beyond the leg's reach "
                    f"{longest:.4g} m",
                )
        if not self.clearance < longest:
            raise ParameterError(
                "clearance",
                self.clearance,
                f"< {longest:.4g} m, the longest reach of the legs of {self.robot.model.name} "
                "(the swing foot cannot rise by more than a leg)",
            )
        lo, hi = self.com_height_range()
        if not lo < hi:
            raise ParameterError(
                "leg_margin",
                self.limits.leg_margin,
                f"a margin at which the legs of {self.robot.model.name} can stand: their "
                f"knees' range keeps |hip - ankle| >= {shortest:.4g} m with it, its longest "
                f"reach is {longest:.4g} m",
            )

    def check_com_height(self, com_height: float) -> None:
        """Raise ParameterError naming ``com_height`` when the legs cannot stand at it (or
        naming the leg margin when they can stand at no height, :meth:`check_can_stand`)."""
        self.check_can_stand()
        lo, hi = self.com_height_range()
        if not lo < com_height <= hi:
            raise ParameterError(
                "com_height",
                com_height,
                f"in ({lo:.4g}, {hi:.4g}] m, where the legs of {self.robot.model.name} "
                f"can stand (leg margin {self.limits.leg_margin:g})",
            )

    def reach_margin(self, speed: float, S, z) -> np.ndarray:
        """The smallest margin of the pruning constraints (GC) of K candidates, no IK needed.

        +inf for every candidate when no constraint prunes.
        """
        fused = fused_reach_margin(self, speed, S, z)
        if fused is not None:
            return fused
        step = self.pattern_step(self._gaits(speed, S, z))
        margins = [
            np.asarray(c.evaluate(step).margin, dtype=float).reshape(len(step))
            for c in self.constraints
            if c.prunes
        ]
        if not margins:
            return np.full(len(step), np.inf)
        return np.minimum.reduce(margins)

    # -- the pipeline ------------------------------------------------------------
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

    def pattern_step(self, gaits: GaitBatch, times: np.ndarray | None = None) -> PatternStep:
        """Pattern, world-frame COM and sole trajectories, leg force and share of K gaits.

        Sampled on the model's grid (section 1), or at ``times`` (K, N) [s] within the step
        (a time at a phase boundary takes the right limit; the controller export's grid).
        """
        pattern = make_pattern(self.options.method, gaits, self.foot)
        if times is None:
            smp = pattern.sample(self.options.n_samples)
        else:
            t = np.asarray(times, dtype=float)
            seg = pattern.segment(t)
            smp = StepSamples(t=t, seg=seg, phase=pattern.phase_of_segment(seg),
                              state=pattern.state(t))  # fmt: skip
        st = smp.state
        k, n = smp.t.shape
        zc = np.broadcast_to(gaits.com_height, (k, n))
        zeros = np.zeros((k, n))
        sw = swing_foot(gaits, smp.t, smp.phase)
        half_w = np.full((k, n), self.step_width / 2)
        return PatternStep(
            problem=self,
            gaits=gaits,
            pattern=pattern,
            samples=smp,
            com=np.stack([st.x, st.y, zc], axis=-1),
            com_vel=np.stack([st.xd, st.yd, zeros], axis=-1),
            left=np.stack([zeros, half_w, zeros], axis=-1),
            left_vel=np.zeros((k, n, 3)),
            right=np.stack([sw.x, -half_w, sw.z], axis=-1),
            right_vel=np.stack([sw.xd, zeros, sw.zd], axis=-1),
            force=com_force(st, self.robot.mass, self.gravity, self.options.force_convention),
            share=support_share(pattern, smp),
        )

    def motion_step(self, step: PatternStep, candidates: np.ndarray) -> MotionStep:
        """``step`` with both legs' motion for the ``candidates`` (indices) whose legs reach.

        A candidate whose kinematics fails (:class:`UnreachablePoseError`) gets no
        motion; the others' rows are solved in one batch. Under the physical model
        the motion is the whole body's (:mod:`gaitplan.scoring.dynamics`) with the
        drives' state (:mod:`gaitplan.scoring.drive`).
        """
        if self.physical:
            return self._physical_motion_step(step, candidates)
        k, n = step.t.shape
        q, qd, tau = (np.full((k, n, len(self.joint_names)), np.nan) for _ in range(3))
        has_motion = np.zeros(k, dtype=bool)
        pending = [np.asarray(candidates, dtype=int)]
        while pending:
            idx = pending.pop()
            if idx.size == 0:
                continue
            try:
                motions = list(self._leg_motions(step, idx))
            except UnreachablePoseError:
                if idx.size > 1:  # find the failing candidates by halving the batch
                    pending += [idx[: idx.size // 2], idx[idx.size // 2 :]]
                continue
            rows = idx[:, None]
            for cols, m in motions:
                q[rows, :, cols], qd[rows, :, cols], tau[rows, :, cols] = (
                    np.swapaxes(a, 1, 2) for a in (m.q, m.qd, m.tau)
                )
            has_motion[idx] = True
        fields = {name: getattr(step, name) for name in PatternStep.__dataclass_fields__}
        return MotionStep(**fields, has_motion=has_motion, q=q, qd=qd, tau=tau)

    def _physical_motion_step(self, step: PatternStep, candidates: np.ndarray) -> MotionStep:
        """:meth:`motion_step` under the physical model."""
        k = len(step)
        parts: list[tuple[np.ndarray, WholeBodyMotion]] = []
        pending = [np.asarray(candidates, dtype=int)]
        while pending:
            idx = pending.pop()
            if idx.size == 0:
                continue
            try:
                parts.append((idx, self.body_motion(step, idx)))
            except UnreachablePoseError:
                if idx.size > 1:  # find the failing candidates by halving the batch
                    pending += [idx[: idx.size // 2], idx[idx.size // 2 :]]
        has_motion = np.zeros(k, dtype=bool)
        for idx, _ in parts:
            has_motion[idx] = True
        body = scatter(parts, k)
        fields = {name: getattr(step, name) for name in PatternStep.__dataclass_fields__}
        if body is None:
            nan = np.full((k, step.t.shape[1], len(self.joint_names)), np.nan)
            return MotionStep(**fields, has_motion=has_motion, q=nan, qd=nan, tau=nan,
                              drive=drives.drive_state(nan, nan, nan, self.drive))  # fmt: skip
        return MotionStep(
            **fields,
            has_motion=has_motion,
            q=body.q,
            qd=body.qd,
            tau=body.tau,
            body=body,
            drive=drives.drive_state(body.tau, body.qd, body.qdd, self.drive),
        )

    def body_motion(
        self, step: PatternStep, idx: np.ndarray, *, massless: bool = False
    ) -> WholeBodyMotion:
        """The whole-body motion of the candidates ``idx`` of ``step`` (docs/model.md,
        "Physical model"); ``massless``: the robot read as the paper's lumped model.

        Raises:
            UnreachablePoseError: a leg cannot reach its sole.
        """
        st = step.state
        acc = np.zeros((idx.size, step.t.shape[1], 3))
        acc[..., 0] = st.xdd[idx]
        acc[..., 1] = st.ydd[idx]
        swing_acc = swing_foot_acceleration(step.gaits, step.t, step.phase)[idx]
        soles = {
            "left": (step.left[idx], step.left_vel[idx], np.zeros_like(acc)),
            "right": (step.right[idx], step.right_vel[idx], swing_acc),
        }
        args = (self.robot, step.phase[idx], step.share[idx], step.com[idx], step.com_vel[idx],
                acc, soles)  # fmt: skip
        if self.options.kinematics == "reference" and not massless:
            return reference_dynamics(*args, gravity=self.gravity)
        return whole_body_dynamics(*args, t=step.t[idx], gravity=self.gravity,
                                   massless=massless)  # fmt: skip

    def _leg_motions(self, step: PatternStep, idx: np.ndarray):
        """(columns among joint_names, LegMotion) of each leg for the candidates ``idx``."""
        w = step.share[idx, :, None]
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
                t=step.t[idx],
            )
            yield [self.joint_names.index(j) for j in leg.joint_names], motion

    def _run(self, gaits: GaitBatch) -> _Scored:
        """The pipeline on K gaits: pattern constraints, kinematics once, motion constraints.

        Numbers too large for float64 (the currents of a drive whose viscous friction is
        1e140 N m s, say) become inf or NaN without a warning: such a candidate's MSR or
        limits are then not finite, which makes it infeasible with that reason
        (docs/model.md, "Non-finite results and option limits"); the gait itself is refused
        before (its period).
        """
        with np.errstate(over="ignore", invalid="ignore"):
            return self._run_pipeline(gaits)

    def _run_pipeline(self, gaits: GaitBatch) -> _Scored:
        step = self.pattern_step(gaits)
        k = len(gaits)
        results = {c.name: c.evaluate(step) for c in self.constraints if c.needs == "pattern"}
        pruning = [c.name for c in self.constraints if c.prunes]
        reach = np.ones(k, dtype=bool)
        for name in pruning:
            reach &= np.asarray(results[name].ok, dtype=bool).reshape(k)
        motion = self.motion_step(step, np.flatnonzero(reach))
        failed = reach & ~motion.has_motion
        if failed.any() and pruning:  # no motion although the legs reach: that constraint fails
            r = results[pruning[0]]
            results[pruning[0]] = replace(
                r,
                ok=np.asarray(r.ok, dtype=bool) & ~failed,
                margin=np.where(failed, np.minimum(r.margin, 0.0), r.margin),
            )
        for c in self.constraints:
            if c.needs == "motion":
                if motion.has_motion.any():
                    r = c.evaluate(motion)
                else:  # no candidate has a motion (nor a whole body) to judge
                    nan = np.full(k, np.nan)
                    r = ConstraintResult(c.name, np.ones(k, dtype=bool), nan, nan,
                                         c.limit_for(self), nan)  # fmt: skip
                none = ~motion.has_motion  # not judged: there is no motion
                results[c.name] = replace(
                    r,
                    ok=np.asarray(r.ok, dtype=bool) | none,
                    worst=np.where(none, np.nan, r.worst),
                    time=np.where(none, np.nan, r.time),
                    margin=np.where(none, np.nan, r.margin),
                )
        if self.physical:
            energy = drives.step_energy(
                step.t, motion.drive.power, self.bus, self.options.regeneration
            )
        else:
            energy = integrate(
                supply_power(motion.tau, motion.qd, self.coeffs, self.options.regeneration),
                step.t,
            )
        S = gaits.step_length[:, 0]
        msr = specific_resistance(energy, self.robot.mass, self.gravity, S)
        names = self.constraint_names
        ok = {n: np.asarray(results[n].ok, dtype=bool).reshape(k) for n in names}
        scores = Scores(
            step_length=S.copy(),
            com_height=gaits.com_height[:, 0].copy(),
            msr=msr,
            energy=energy,
            # A candidate whose MSR is not finite (e.g. S so small that T underflows) has no
            # meaningful energy: it is infeasible, whatever the constraints say.
            feasible=np.logical_and.reduce([motion.has_motion, *ok.values()]) & np.isfinite(msr),
            ok=ok,
            worst={n: np.asarray(results[n].worst, dtype=float).reshape(k) for n in names},
            time={n: np.asarray(results[n].time, dtype=float).reshape(k) for n in names},
            margin={n: np.asarray(results[n].margin, dtype=float).reshape(k) for n in names},
        )
        return _Scored(scores, motion, {n: results[n] for n in names})

    def score(self, speed: float, S, z) -> Scores:
        """Score K candidates (S[k], z[k]) at one speed; arrays (K,).

        Through the compiled fused scorer where it applies (gaitplan/scoring/fused.py),
        else the numpy pipeline; both give the same scores.
        """
        fused = fused_scores(self, speed, S, z)
        if fused is not None:
            return fused
        return self._run(self._gaits(speed, S, z)).scores

    def feasible_msr(self, speed: float, S, z) -> np.ndarray:
        """J of K candidates at one speed where they are feasible, +inf elsewhere; (K,).

        What :meth:`score` gives as ``np.where(feasible, msr, inf)``, for a search that needs
        no more: the compiled physical scorer ends an infeasible candidate's pass at the
        first sample that rules it out.
        """
        fused = fused_feasible_msr(self, speed, S, z)
        if fused is not None:
            return fused
        return self.score(speed, S, z).feasible_msr()

    def evaluate(self, speed: float, step_length: float, com_height: float) -> EvalResult:
        """One candidate with its sampled trajectories and per-joint energies.

        The same computation as :meth:`score` with K = 1, keeping the
        trajectories; a candidate that violates a constraint is returned (not
        raised) with ``feasible`` False and the reasons in
        :meth:`EvalResult.infeasible_because` (no motion, NaN energy, when the
        legs cannot reach).
        """
        gait = GaitParams(
            speed,
            step_length,
            com_height,
            self.step_width,
            self.clearance,
            self.dsp_ratio,
            self.gravity,
        )
        run = self._run(GaitBatch.from_params(gait))
        step, sc = run.step, run.scores
        st = step.state
        step = self._with_body(step)
        if self.physical:
            energy, losses = _drive_energy(step, self.drive)
            power = step.drive.power[0]
        else:  # the paper's motor model has none of the drive's other losses
            energy = step_energy(step.t, step.tau, step.qd, self.coeffs, self.options.regeneration)
            power = sum(p[0] for p in joint_power(step.tau, step.qd, self.coeffs))
            losses = dict.fromkeys(("gear", "rotor", "coulomb"), np.zeros_like(energy.total))
        extras = self._physical_outputs(step, run.results)
        cons = {
            c.name: ConstraintSummary(
                ok=bool(sc.ok[c.name][0]),
                worst=float(sc.worst[c.name][0]),
                limit=float(run.results[c.name].limit),
                time=float(sc.time[c.name][0]),
                margin=float(sc.margin[c.name][0]),
                symbol=c.symbol,
                unit=c.unit,
                quantity=c.quantity,
            )
            for c in self.constraints
        }
        acc = np.stack([st.xdd[0], st.ydd[0], np.zeros_like(st.xdd[0])], axis=-1)
        return EvalResult(
            speed=gait.speed,
            step_length=gait.step_length,
            com_height=gait.com_height,
            step_width=gait.step_width,
            clearance=gait.clearance,
            dsp_ratio=gait.dsp_ratio,
            eta=float(step.pattern.eta),
            sole_half_length=self.foot.half_length,
            sole_half_width=self.foot.half_width,
            mass=float(self.robot.mass),
            gravity=gait.gravity,
            options=self.options,
            robot_name=self.robot.model.name,
            joint_names=self.joint_names,
            msr=float(sc.msr[0]),
            energy_J=float(sc.energy[0]),
            feasible=bool(sc.feasible[0]),
            constraints=cons,
            joint_heat=energy.heat[0],
            joint_mechanical=energy.mechanical[0],
            joint_viscous=energy.viscous[0],
            joint_energy=energy.total[0],
            joint_gear=losses["gear"][0],
            joint_rotor=losses["rotor"][0],
            joint_coulomb=losses["coulomb"][0],
            t=step.t[0],
            phase=step.phase[0],
            com=step.com[0],
            com_vel=step.com_vel[0],
            com_acc=acc,
            zmp=np.stack([st.p[0], st.q[0]], axis=-1),
            left_sole=step.left[0],
            right_sole=step.right[0],
            left_sole_vel=step.left_vel[0],
            right_sole_vel=step.right_vel[0],
            w_support=step.share[0],
            force=step.force[0],
            q=step.q[0],
            qd=step.qd[0],
            tau=step.tau[0],
            power=power,
            settings=self.settings(),
            **extras,
        )

    def _with_body(self, step: MotionStep) -> MotionStep:
        """``step`` (K = 1) with its whole-body motion and drive state: under the paper's
        model the lumped model's (the robot read massless; currents and voltages of
        section 8's motor)."""
        if step.body is not None or not step.has_motion[0]:
            return step
        try:
            body = self.body_motion(step, np.array([0]), massless=True)
        except UnreachablePoseError:
            return step
        drive = drives.drive_state(step.tau, step.qd, body.qdd, self.drive)
        return replace(step, body=body, drive=drive)

    def _physical_outputs(self, step: MotionStep, results: dict) -> dict:
        """EvalResult's fields of the physical model for one candidate (NaN without motion)."""
        n, nj = step.t.shape[1], len(self.joint_names)
        nq, nv = self.robot.model.nq, self.robot.model.nv
        body, drive = step.body, step.drive
        if body is None or drive is None:
            nan = {"qdd": (n, nj), "current": (n, nj), "voltage": (n, nj),
                   "motor_speed": (n, nj), "base": (n, 3), "zmp_mb": (n, 2),
                   "wrench_left": (n, 6), "wrench_right": (n, 6), "q_full": (n, nq),
                   "v_full": (n, nv), "a_full": (n, nv)}  # fmt: skip
            out = {k: np.full(shape, np.nan) for k, shape in nan.items()}
            out["limits"] = {name: _limit_entry(None, False) for name in LIMIT_NAMES}
            out["joints"] = {}
            return out
        limits = {}
        for name, cls in LIMIT_CONSTRAINTS.items():
            if name in results:
                limits[name] = _limit_entry(results[name], True)
                continue
            con = cls()
            has_limit = name in {c.name for c in physical_constraints(self)}
            limits[name] = _limit_entry(con.evaluate(step) if has_limit else None, False)
        return {
            "qdd": body.qdd[0],
            "current": drive.current[0],
            "voltage": drive.voltage[0],
            "motor_speed": drive.omega_m[0],
            "base": body.base[0],
            "zmp_mb": body.zmp[0],
            "wrench_left": body.wrench_left[0],
            "wrench_right": body.wrench_right[0],
            "q_full": body.q_full[0],
            "v_full": body.v_full[0],
            "a_full": body.a_full[0],
            "limits": limits,
            "joints": joint_report(
                self.joint_names,
                step.t[0],
                step.tau[0],
                step.qd[0],
                drive.current[0],
                drive.voltage[0],
                drive.omega_m[0],
                self.joint_limits,
                self.drive,
            ),
        }


def _limit_entry(result: ConstraintResult | None, enforced: bool) -> dict:
    """``limits.<name>`` of :class:`EvalResult`: ok, worst, limit (None: no such limit)."""
    if result is None:
        return {"ok": True, "worst": None, "limit": None, "enforced": False}
    worst = float(np.asarray(result.worst).reshape(-1)[0])
    return {
        "ok": bool(np.asarray(result.ok).reshape(-1)[0]),
        "worst": worst if math.isfinite(worst) else None,
        "limit": float(result.limit),
        "enforced": enforced,
    }


def _drive_energy(
    step: MotionStep, drive: drives.DriveParams
) -> tuple[JointEnergy, dict[str, np.ndarray]]:
    """Per-joint energies of one step under the physical model [J], (K, J) each.

    The integrals of the parts of :func:`gaitplan.scoring.drive.drive_power_parts`:
    heat (R_a i^2), mechanical (k tau qd), viscous (k F_v omega_m^2) and total (u i) in
    the :class:`JointEnergy`; the other losses, gear, rotor and coulomb, in the dict.
    The parts add up to the total to round-off.
    """
    t = step.t

    def integral(x):
        return integrate(np.swapaxes(x, -1, -2), t[:, None, :])

    d = step.drive
    # Without a motion (legs that cannot reach) there is no body: every part is NaN.
    qdd = step.body.qdd if step.body is not None else np.full_like(step.tau, np.nan)
    parts = {
        name: integral(p)
        for name, p in drives.drive_power_parts(step.tau, step.qd, qdd, drive, d).items()
    }
    energy = JointEnergy(heat=parts["heat"], mechanical=parts["mechanical"],
                         viscous=parts["viscous"], total=integral(d.power))  # fmt: skip
    return energy, {name: parts[name] for name in ("gear", "rotor", "coulomb")}


#: gaitplan.robot.urdf.ROBOT_NAME (not imported from there: that module needs yourdfpy).
_PAPER_ROBOT_NAME = "paper_biped"


def default_motor(robot: Robot, options: ModelOptions) -> MotorParams:
    """The motor of every joint when the problem is given none.

    The paper's model: the paper's motor (:class:`~gaitplan.model.params.MotorParams`
    defaults). The physical model: for the paper's robot (and the variants ``gaitplan urdf``
    makes of it) its assumed physical profile
    (:data:`~gaitplan.model.params.PAPER_PHYSICAL_MOTOR`, with its limits); for any other
    robot the same drive for the energy, without electrical limits
    (:data:`~gaitplan.model.params.PAPER_DRIVE_ENERGY_ONLY`).
    """
    if options.model == "paper":
        return MotorParams()
    if robot.model.name.startswith(_PAPER_ROBOT_NAME):  # the paper's biped and its variants
        return PAPER_PHYSICAL_MOTOR
    return PAPER_DRIVE_ENERGY_ONLY


def _paper_motors(motors, joint_names) -> list[MotorParams]:
    """Section 8's reading of the motors: no gear loss, rotor inertia or Coulomb friction."""
    if isinstance(motors, MotorParams):
        motors = [motors] * len(joint_names)
    return [replace(m, eta_g=1.0, J_m=0.0, tau_c=0.0) for m in motors]


def _check_constraints(constraints: Sequence[Constraint]) -> tuple[Constraint, ...]:
    """The constraints as a tuple, each a :class:`Constraint`, names unique."""
    out = tuple(constraints)
    for c in out:
        if not isinstance(c, Constraint):
            raise ParameterError("constraints", c, "Constraint objects")
    names = [c.name for c in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ParameterError("constraints", dup, "constraints with unique names")
    return out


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
    model: str = "physical",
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
        model: "physical" or "paper" (docs/model.md, "Physical model").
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
            model=model,
        ),
        **problem_kwargs,
    )
    return problem.evaluate(speed, step_length, com_height)
