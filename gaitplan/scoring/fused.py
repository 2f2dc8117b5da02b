"""The fused scorers: Problem.score in one compiled pass (docs/model.md, "Speed").

A :class:`~gaitplan.scoring.problem.Problem` scores through a compiled kernel
when it can (:func:`fused_inputs`): numba importable, the proposed or fixed
pattern, ``kinematics="fast"`` and both legs with the closed-form IK; then

- the paper's model with the default constraints (GC, SC, FFL, YML) through
  :mod:`gaitplan.kernels.paper`,
- the physical model with constraints of the kinds
  :func:`~gaitplan.scoring.constraints.physical_constraints` gives (GC, SC,
  FFL, YML lumped or on the multibody wrenches, the joint and drive limits;
  any subset, in any order, with any limits) through
  :mod:`gaitplan.kernels.physical`.

Otherwise, or inside :func:`numpy_pipeline`, it runs the numpy pipeline,
which stays the reference (tests/test_fused.py and tests/test_fused_physical.py
check the kernels against it and against the per-sample Pinocchio path). Where
numba is missing the numpy pipeline runs and a
:class:`~gaitplan.kernels.FastPathWarning` says so once. A kernel runs compiled
ahead of time where it can (:mod:`gaitplan.kernels.aot`: no numba import), else
through numba's JIT (:func:`gaitplan.kernels.scorer`).
"""

from __future__ import annotations

import contextlib
import functools
import sys
import threading
import time
import weakref
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

import gaitplan.kernels as kernels
from gaitplan.kernels import paper_layout, physical_layout
from gaitplan.robot.kinematics import closed_form_leg
from gaitplan.scoring.results import NamedRows, Scores

if TYPE_CHECKING:
    from gaitplan.scoring.problem import Problem

#: Patterns the kernel implements.
FUSED_METHODS = ("proposed", "fixed")
#: Order of the constraints in the kernel's outputs.
FUSED_CONSTRAINTS = ("geometry", "zmp", "friction", "yaw", "joint_position")

_state: dict = {
    "enabled": True,
    "compile_s": None,
    "physical_compile_s": None,
}
#: Packed inputs per problem (kept beside it, not in it: a problem pickles as before).
_INPUTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


@contextlib.contextmanager
def numpy_pipeline() -> Iterator[None]:
    """Within this block every problem scores with the numpy pipeline (the reference)."""
    before = _state["enabled"]
    _state["enabled"] = False
    try:
        yield
    finally:
        _state["enabled"] = before


def compile_seconds(model: str = "paper") -> float | None:
    """Seconds the first fused call of ``model``'s kernel ("paper" or "physical") took in
    this process (compiling it, or loading numba's disk cache); None before that call."""
    return _state["physical_compile_s" if model == "physical" else "compile_s"]


@dataclass(frozen=True, eq=False)
class FusedInputs:
    """What the kernel needs of a problem, packed once (``score_batch``'s params)."""

    params: np.ndarray  # (126,)
    regeneration: bool
    n_samples: int
    names: tuple[str, ...]  # the problem's constraints, a prefix of FUSED_CONSTRAINTS

    @functools.cached_property
    def index(self) -> dict[str, int]:
        """Each constraint's row in a block of the kernel's output columns."""
        return {n: i for i, n in enumerate(self.names)}


def fused_inputs(problem: Problem) -> FusedInputs | PhysicalInputs | None:
    """The kernel's inputs for ``problem`` (packed once), or None where it cannot use them."""
    try:
        cached = _INPUTS[problem]
    except KeyError:
        cached = _INPUTS[problem] = _pack(problem)
    if cached is not None and not kernels.available():
        kernels.note_unavailable()
        return None
    return cached


def _pack(problem: Problem) -> FusedInputs | PhysicalInputs | None:
    from gaitplan.robot.kinematics import backward_knee_allowed, knee_branch, leg_position_limits
    from gaitplan.scoring.constraints import DEFAULT_CONSTRAINTS, JointPositionLimit

    opts = problem.options
    if getattr(opts, "model", "paper") == "physical":
        return _pack_physical(problem)
    if opts.method not in FUSED_METHODS or opts.kinematics != "fast":
        return None
    constraints = tuple(problem.constraints)
    judge_q = constraints == (*DEFAULT_CONSTRAINTS, JointPositionLimit())
    if constraints != tuple(DEFAULT_CONSTRAINTS) and not judge_q:
        return None
    if getattr(opts, "model", "paper") != "paper":
        return None
    robot = problem.robot
    if getattr(robot, "allow_closed_form", True) is False:
        return None
    cfs = [closed_form_leg(robot, name) for name in ("left", "right")]
    if any(cf is None for cf in cfs):
        return None
    if any(knee_branch(robot, name) < 0 for name in ("left", "right")):
        return None  # the kernel solves the knee-forward branch only
    foot = problem.foot
    eta = 0.0 if opts.method == "fixed" else foot.eta
    mass = float(robot.mass)
    shortest, longest = problem.leg_reach()
    scalars = [
        problem.step_width,
        problem.clearance,
        problem.dsp_ratio,
        problem.gravity,
        eta * foot.half_length,
        eta * foot.half_width,
        foot.azr_half_length,
        foot.azr_half_width,
        mass,
        mass if opts.force_convention == "physical" else -mass,
        shortest,
        longest,
    ]
    legs = np.zeros((2, 14))
    coef = np.zeros((2, 3, 6))
    c = problem.coeffs
    for i, (name, cf) in enumerate(zip(("left", "right"), cfs, strict=True)):
        leg = robot.legs[name]
        r_h = robot.com_offset - cf.hip
        legs[i, 0:3] = leg.ankle + robot.com_offset - leg.hip
        legs[i, 3:6] = cf.ankle + r_h
        legs[i, 6:8] = cf.thigh, cf.shank
        legs[i, 8:11] = r_h
        cols = [problem.joint_names.index(j) for j in leg.joint_names]
        coef[i] = np.array([c.a[cols], c.b[cols], c.c[cols]])
    from gaitplan.scoring.constraints.base import TOLERANCE

    by_name = {con.name: con for con in problem.constraints}
    limits = [by_name[n].limit_for(problem) for n in FUSED_CONSTRAINTS[:4]]
    scales = [by_name[n].scale(problem) for n in FUSED_CONSTRAINTS[:4]]
    qlims = np.zeros((2, 19))
    for i, (name, cf) in enumerate(zip(("left", "right"), cfs, strict=True)):
        lower, upper = leg_position_limits(robot, name)
        qlims[i] = [*cf.signs, *lower, *upper, float(backward_knee_allowed(robot, name))]
    qpos = JointPositionLimit()
    tail = [float(judge_q), *qlims.ravel(), qpos.limit_for(problem), qpos.scale(problem)]
    params = np.concatenate([scalars, legs.ravel(), coef.ravel(), limits, scales, [TOLERANCE],
                             tail])  # fmt: skip
    return FusedInputs(
        params=params,
        regeneration=bool(opts.regeneration),
        n_samples=int(opts.n_samples),
        names=FUSED_CONSTRAINTS[: 5 if judge_q else 4],
    )


#: Seconds after which a first kernel call says on stderr that it is compiling (loading
#: numba's disk cache takes about a second, compiling tens of seconds).
COMPILE_NOTICE_S = 10.0


def _call(key: str, model: str, args: tuple, out: np.ndarray) -> None:
    """``kernels.scorer(model)(*args, out)``; the first call of the process (which finds
    the compiled kernel: loads it, or builds it where there is none yet or a stale one) is
    timed into ``_state[key]`` and, when it takes longer than :data:`COMPILE_NOTICE_S`
    (compiling), says so once on stderr instead of hanging silently."""
    if _state[key] is not None:
        kernels.scorer(model)(*args, out)
        return

    def notice() -> None:
        sys.stderr.write(
            f"gaitplan: compiling the {model} model's fused scorer (numba; once, later runs "
            "load it from its disk cache)...\n"
        )
        sys.stderr.flush()

    timer = threading.Timer(COMPILE_NOTICE_S, notice)
    timer.daemon = True
    t0 = time.perf_counter()
    timer.start()
    try:
        kernels.scorer(model)(*args, out)
    finally:
        timer.cancel()
    _state[key] = time.perf_counter() - t0


def _one_signature(x: np.ndarray) -> np.ndarray:
    """``x`` (float) contiguous and writeable, so that a kernel compiles (and caches) one
    signature: a strided slice or a read-only view (``np.broadcast_to``) would each be
    another. (The flags checked directly: np.require costs more than a small kernel call.)"""
    if x.flags.c_contiguous and x.flags.writeable:
        return x
    return np.array(x, dtype=float)


def _candidates(speed, S, z) -> tuple[np.ndarray, np.ndarray] | None:
    """(S, z) as 1-D float arrays of one signature for either kernel, or None where the
    call is not a scalar speed with S and z of one shape (the numpy path then runs)."""
    S = np.asarray(S, dtype=float)
    z = np.asarray(z, dtype=float)
    if S.ndim == 0:
        S = S.reshape(1)
    if z.ndim == 0:
        z = z.reshape(1)
    scalar = isinstance(speed, float) or np.ndim(speed) == 0  # (np.ndim alone costs 1 us)
    if S.ndim != 1 or S.shape != z.shape or not scalar:
        return None
    return _one_signature(S), _one_signature(z)


def _run(inputs: FusedInputs, speed, S, z, gc_only: bool) -> np.ndarray | None:
    """The kernel's output (K, N_OUT), or None where the numpy path must run instead (it
    validates the candidates and raises the errors for bad ones)."""
    kernel = paper_layout
    cands = _candidates(speed, S, z)
    if cands is None:
        return None
    S, z = cands
    out = np.empty((S.shape[0], kernel.N_OUT))
    args = (float(speed), S, z, inputs.params, inputs.regeneration, inputs.n_samples, gc_only)
    _call("compile_s", "paper", args, out)
    if out.size and out[:, kernel.STATUS].max() >= kernel.OUT_OF_RANGE:  # numpy path raises
        return None
    return out


def fused_scores(problem: Problem, speed, S, z) -> Scores | None:
    """Problem.score through the kernel, or None where it does not apply (module docstring)."""
    if not _state["enabled"]:
        return None
    inputs = fused_inputs(problem)
    if inputs is None:
        return None
    if isinstance(inputs, PhysicalInputs):
        return _physical_scores(problem, inputs, speed, S, z)
    out = _run(inputs, speed, S, z, False)
    if out is None:
        return None
    kr = paper_layout
    index = inputs.index
    cols = out.T  # (N_OUT, K): a constraint's values are a row
    nc = len(index)
    return Scores(
        step_length=np.array(S, dtype=float).reshape(-1),
        com_height=np.array(z, dtype=float).reshape(-1),
        msr=cols[kr.MSR],
        energy=cols[kr.ENERGY],
        feasible=cols[kr.FEASIBLE] != 0.0,
        ok=NamedRows(index, cols[kr.OK_ : kr.OK_ + nc] != 0.0),
        worst=NamedRows(index, cols[kr.WORST : kr.WORST + nc]),
        time=NamedRows(index, cols[kr.TIME : kr.TIME + nc]),
        margin=NamedRows(index, cols[kr.MARGIN : kr.MARGIN + nc]),
    )


def fused_reach_margin(problem: Problem, speed, S, z) -> np.ndarray | None:
    """Problem.reach_margin (GC's margin) through the kernel, or None where it does not apply."""
    if not _state["enabled"]:
        return None
    inputs = fused_inputs(problem)
    if inputs is None:
        return None
    if isinstance(inputs, PhysicalInputs):
        out = _run_physical(inputs, speed, S, z, True)
        if out is None:
            return None
        gc = inputs.gc
        return (gc.limit - out[:, physical_layout.WORST + gc.kind]) / gc.scale
    out = _run(inputs, speed, S, z, True)
    if out is None:
        return None
    return out[:, paper_layout.MARGIN]


# -- the physical model ----------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Judged:
    """One constraint of the problem as the physical kernel computes it."""

    name: str
    kind: int  # the kernel's kind (gaitplan.kernels.physical)
    limit: float
    scale: float
    motion: bool  # judged on the motion (NaN, ok, without one)


@dataclass(frozen=True, eq=False)
class PhysicalInputs:
    """What the physical kernel needs of a problem, packed once (``score_batch``'s arrays)."""

    arrays: tuple  # scal .. jp of score_batch, in its order
    need: np.ndarray  # (N_KIND,) bool
    gc: _Judged  # the pruning constraint (GC)
    constraints: tuple[_Judged, ...]  # in the problem's order
    regeneration: bool
    n_samples: int
    tolerance: float  # of every verdict (constraints.base.TOLERANCE)

    @functools.cached_property
    def names(self) -> tuple[str, ...]:
        """The constraints' names, in the problem's order."""
        return tuple(c.name for c in self.constraints)

    @functools.cached_property
    def index(self) -> dict[str, int]:
        """Each constraint's row in the (C, K) blocks of its scores."""
        return {n: i for i, n in enumerate(self.names)}

    @functools.cached_property
    def never_stop(self) -> np.ndarray:
        """(N_KIND,) +inf: the kernel's ``stop`` that runs every candidate's pass to its end."""
        return np.full(physical_layout.N_KIND, np.inf)

    @functools.cached_property
    def stop_when_infeasible(self) -> np.ndarray:
        """(N_KIND,) the kernel's ``stop`` for a verdict alone: each judged kind's limit plus
        the verdicts' tolerance (the smallest where two constraints share a kind), past which
        a candidate is infeasible whatever the rest of its step holds; +inf for the others."""
        stop = np.full(physical_layout.N_KIND, np.inf)
        for kind, threshold in zip(self.kinds, self.thresholds, strict=True):
            stop[kind] = min(stop[kind], threshold)
        return stop

    @functools.cached_property
    def kinds(self) -> np.ndarray:
        """(C,) the constraints' kinds in the kernel."""
        return np.array([c.kind for c in self.constraints], dtype=np.int64)

    @functools.cached_property
    def limits(self) -> np.ndarray:
        """(C,) the constraints' limits."""
        return np.array([c.limit for c in self.constraints], dtype=float)

    @functools.cached_property
    def thresholds(self) -> np.ndarray:
        """(C,) each constraint's limit plus the verdicts' tolerance: it holds where its worst
        value is at most this (also the kernel's stop, :attr:`stop_when_infeasible`)."""
        return self.limits + self.tolerance

    @functools.cached_property
    def scales(self) -> np.ndarray:
        """(C,) the normalisations of their margins."""
        return np.array([c.scale for c in self.constraints], dtype=float)

    @functools.cached_property
    def on_motion(self) -> np.ndarray:
        """(C,) bool: judged on the motion (no verdict without one)."""
        return np.array([c.motion for c in self.constraints], dtype=bool)

    @functools.cached_property
    def worst_when_columns(self) -> np.ndarray:
        """(2C,) the kernel's output columns of the constraints' worst values, then times."""
        kr = physical_layout
        return np.concatenate([kr.WORST + self.kinds, kr.TIME + self.kinds])

    @functools.cached_property
    def columns(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(C, 1) views of :attr:`thresholds`, :attr:`limits`, :attr:`scales` and
        :attr:`on_motion`, against a (C, K) block."""
        rows = (self.thresholds, self.limits, self.scales, self.on_motion)
        return tuple(a[:, None] for a in rows)

    @functools.cached_property
    def gc_index(self) -> int:
        """The pruning constraint's position among the constraints."""
        return self.constraints.index(self.gc)


def _kinds() -> dict[type, str]:
    """The kernel's kind of each constraint class it implements."""
    from gaitplan.scoring import constraints as c

    return {
        c.Geometry: "GEOMETRY",
        c.WholeBodyGeometry: "WB_GEOMETRY",
        c.ZMPStability: "ZMP",
        c.MultibodyZMP: "MB_ZMP",
        c.Friction: "FRICTION",
        c.ContactFriction: "CONTACT_FRICTION",
        c.YawMoment: "YAW",
        c.ContactYaw: "CONTACT_YAW",
        c.JointPositionLimit: "JOINT_POSITION",
        c.JointVelocityLimit: "JOINT_VELOCITY",
        c.JointEffortLimit: "JOINT_EFFORT",
        c.MotorSpeedLimit: "MOTOR_SPEED",
        c.VoltageLimit: "VOLTAGE",
        c.CurrentLimit: "CURRENT",
        c.RMSCurrentLimit: "RMS_CURRENT",
    }


def _limit_bounds(problem: Problem, kind: str) -> np.ndarray | None:
    """The per-joint bounds a limit constraint compares with (None for the other kinds)."""
    lim, drive = problem.joint_limits, problem.drive
    return {
        "JOINT_POSITION": np.concatenate([lim.lower, lim.upper]),
        "JOINT_VELOCITY": lim.velocity,
        "JOINT_EFFORT": lim.effort,
        "MOTOR_SPEED": drive.omega_max,
        "VOLTAGE": drive.U_supply,
        "CURRENT": drive.I_peak,
        "RMS_CURRENT": drive.I_cont,
    }.get(kind)


#: The joint axes of a closed-form leg, trunk to foot (robot/kinematics.py).
_CANONICAL_AXES = np.array(
    [[0, 0, 1], [1, 0, 0], [0, 1, 0], [0, 1, 0], [0, 1, 0], [1, 0, 0]], float
)


def _pack_physical(problem: Problem) -> PhysicalInputs | None:
    from gaitplan.robot.kinematics import backward_knee_allowed, knee_branch
    from gaitplan.scoring.constraints.base import TOLERANCE
    from gaitplan.scoring.dynamics import body_model

    opts = problem.options
    robot = problem.robot
    if opts.method not in FUSED_METHODS or opts.kinematics != "fast":
        return None
    if getattr(robot, "allow_closed_form", True) is False:
        return None
    cfs = [closed_form_leg(robot, name) for name in ("left", "right")]
    if any(cf is None for cf in cfs):
        return None
    if any(knee_branch(robot, name) < 0 for name in ("left", "right")):
        return None  # the kernel solves the knee-forward branch only
    kinds = _kinds()
    judged, gcs = [], []
    for con in problem.constraints:
        kind = kinds.get(type(con))  # exact classes: a subclass may judge otherwise
        if kind is None:
            return None
        default = type(con)()
        if con.needs != default.needs or con.prunes != default.prunes:
            return None
        bounds = _limit_bounds(problem, kind)
        if bounds is not None and not np.isfinite(bounds).any():
            return None  # no joint has this limit: the numpy path says what it makes of it
        j = _Judged(
            con.name,
            getattr(physical_layout, kind),
            con.limit_for(problem),
            con.scale(problem),
            con.needs == "motion",
        )
        judged.append(j)
        if kind in ("GEOMETRY", "WB_GEOMETRY"):
            gcs.append(j)
        elif con.prunes:
            return None
    if len(gcs) != 1 or not any(c.prunes for c in problem.constraints):
        return None
    bm = body_model(robot)
    foot = problem.foot
    eta = 0.0 if opts.method == "fixed" else foot.eta
    shortest, longest = problem.leg_reach()
    scal = np.array(
        [
            problem.step_width,
            problem.clearance,
            problem.dsp_ratio,
            problem.gravity,
            eta * foot.half_length,
            eta * foot.half_width,
            foot.azr_half_length,
            foot.azr_half_width,
            float(robot.mass),
            bm.mass,
            bm.upper_mass,
            *bm.upper_com,
            *bm.reference_com,
            shortest,
            longest,
            gcs[0].limit,
            TOLERANCE,
            problem.bus.regeneration_efficiency,
        ]
    )
    legf = np.zeros((2, 29))
    pos = np.zeros((2, 6, 3))
    rot = np.zeros((2, 6, 3, 3))
    rot_eye = np.zeros((2, 6), dtype=bool)
    axes = np.zeros((2, 6, 3))
    ax_k = np.full((2, 6), -1, dtype=np.int64)
    lcom = np.zeros((2, 6, 3))
    lmass = np.zeros((2, 6))
    linertia = np.zeros((2, 6, 3, 3))
    cols = np.zeros((2, 6), dtype=np.int64)
    for i, (name, cf) in enumerate(zip(("left", "right"), cfs, strict=True)):
        leg, body = robot.legs[name], bm.legs[name]
        legf[i, 0:3] = leg.ankle + robot.com_offset - leg.hip
        legf[i, 3:6] = cf.hip
        legf[i, 6:9] = cf.ankle
        legf[i, 9:11] = cf.thigh, cf.shank
        legf[i, 11:17] = cf.signs
        legf[i, 17:20] = body.sole_pos
        legf[i, 20:23] = leg.hip
        legf[i, 23:26] = leg.ankle
        legf[i, 26] = float(body.mass.sum())
        pos[i], rot[i], axes[i] = body.pos, body.rot, body.axes
        rot_eye[i] = [bool((r == np.eye(3)).all()) for r in body.rot]
        for j, axis in enumerate(body.axes):
            k = int(np.argmax(np.abs(axis)))
            if abs(abs(axis[k]) - 1.0) < 1e-15:  # as dynamics._rotate
                ax_k[i, j] = k
        lcom[i], lmass[i], linertia[i] = body.com, body.mass, body.inertia
        canonical = rot_eye[i].all() and (body.axes == cf.signs[:, None] * _CANONICAL_AXES).all()
        legf[i, 27] = 1.0 if canonical else 0.0
        legf[i, 28] = float(backward_knee_allowed(robot, name))
        cols[i] = [problem.joint_names.index(j) for j in leg.joint_names]
    drive, lim = problem.drive, problem.joint_limits
    jp = np.array(
        [
            drive.n,
            drive.eta_g,
            drive.J_m,
            drive.tau_c,
            drive.F_v,
            drive.K_t,
            drive.R_a,
            drive.K_b,
            lim.lower,
            lim.upper,
            lim.velocity,
            lim.effort,
            drive.omega_max,
            drive.U_supply,
            drive.I_peak,
            drive.I_cont,
        ],
        dtype=float,
    )
    need = np.zeros(physical_layout.N_KIND, dtype=bool)
    for j in judged:
        need[j.kind] = True
    arrays = (
        scal,
        legf,
        pos,
        rot,
        rot_eye,
        axes,
        ax_k,
        lcom,
        lmass,
        linertia,
        cols,
        jp,
        need,
        gcs[0].kind,
    )
    return PhysicalInputs(
        arrays=arrays,
        need=need,
        gc=gcs[0],
        constraints=tuple(judged),
        regeneration=bool(opts.regeneration),
        n_samples=int(opts.n_samples),
        tolerance=TOLERANCE,
    )


def _run_physical(
    inputs: PhysicalInputs, speed, S, z, gc_only: bool, stop: np.ndarray | None = None
) -> np.ndarray | None:
    """The physical kernel's output (K, N_OUT), or None where the numpy path must run
    (``stop``: the kernel's thresholds, default :attr:`PhysicalInputs.never_stop`)."""
    kernel = physical_layout
    cands = _candidates(speed, S, z)
    if cands is None:
        return None
    S, z = cands
    out = np.empty((S.shape[0], kernel.N_OUT))
    stop = inputs.never_stop if stop is None else stop
    args = (float(speed), S, z, *inputs.arrays, stop, inputs.regeneration, inputs.n_samples,
            gc_only)  # fmt: skip
    _call("physical_compile_s", "physical", args, out)
    if out.size and out[:, kernel.STATUS].max() >= kernel.OUT_OF_RANGE:  # numpy path raises
        return None
    return out


def fused_feasible_msr(problem: Problem, speed, S, z) -> np.ndarray | None:
    """Problem.feasible_msr through the physical kernel, each pass ending where the candidate
    is found infeasible; None where it does not apply (the paper's kernel included: its
    infeasible candidates fail GC, which it judges before any other work)."""
    if not _state["enabled"]:
        return None
    inputs = fused_inputs(problem)
    if not isinstance(inputs, PhysicalInputs):
        return None
    out = _run_physical(inputs, speed, S, z, False, inputs.stop_when_infeasible)
    if out is None:
        return None
    return _physical_outputs(inputs, S, z, out).feasible_msr()  # STOPPED: no motion


def _physical_scores(problem: Problem, inputs: PhysicalInputs, speed, S, z) -> Scores | None:
    """Problem.score of the physical model through its kernel (None: the numpy path runs)."""
    out = _run_physical(inputs, speed, S, z, False)
    if out is None:
        return None
    return _physical_outputs(inputs, S, z, out)


def _physical_outputs(inputs: PhysicalInputs, S, z, out: np.ndarray) -> Scores:
    """The scores in the physical kernel's output ``out`` (a few numpy calls on small
    arrays: for a lone candidate their count, not their size, is the cost)."""
    kr = physical_layout
    status = out[:, kr.STATUS]
    motion = status == kr.OK
    msr = out[:, kr.MSR].copy()
    # All constraints at once, (C, K) blocks of one (2C, K) copy: worst and time as the
    # kernel gives them (NaN without a motion for those judged on it), verdicts and margins
    # as worst_over_step.
    worst_when = out[:, inputs.worst_when_columns].T.copy()
    nc = inputs.kinds.shape[0]
    worst, when = worst_when[:nc], worst_when[nc:]
    thresholds, limits, scales, on_motion = inputs.columns
    ok = worst <= thresholds
    ok |= on_motion > motion  # judged on a motion that is not there
    margin = (limits - worst) / scales
    if np.maximum.reduce(status) >= kr.UNREACHABLE:  # (cheaper than == and any())
        failed = status == kr.UNREACHABLE  # the legs reach (GC holds), the placement fails
        g = inputs.gc_index  # no motion although GC holds: GC fails
        ok[g] &= ~failed
        margin[g] = np.where(failed, np.minimum(margin[g], 0.0), margin[g])
    index = inputs.index
    motion &= ok.all(axis=0)
    return Scores(
        step_length=np.array(S, dtype=float).reshape(-1),
        com_height=np.array(z, dtype=float).reshape(-1),
        msr=msr,
        energy=out[:, kr.ENERGY].copy(),
        feasible=motion & np.isfinite(msr),
        ok=NamedRows(index, ok),
        worst=NamedRows(index, worst),
        time=NamedRows(index, when),
        margin=NamedRows(index, margin),
    )
