"""The fused scorer: Problem.score of the paper model in one compiled pass (docs/model.md, "Speed").

A :class:`~gaitplan.scoring.problem.Problem` scores through the kernel of
:mod:`gaitplan.kernels.paper` when it can (:func:`fused_inputs`): numba
importable, the proposed or fixed pattern, ``kinematics="fast"``, both legs
with the closed-form IK and the paper model's constraints (GC, SC, FFL, YML,
and ``joint_position`` where the URDF declares position limits).
Otherwise, or inside :func:`numpy_pipeline`, it runs the numpy pipeline,
which stays the reference (tests/test_fused.py checks the kernel against it
and against the per-sample Pinocchio path). Where numba is missing the
numpy pipeline runs and a :class:`~gaitplan.kernels.FastPathWarning` says so
once.
"""

from __future__ import annotations

import contextlib
import time
import weakref
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

import gaitplan.kernels as kernels
from gaitplan.robot.kinematics import closed_form_leg

if TYPE_CHECKING:
    from gaitplan.scoring.problem import Problem
    from gaitplan.scoring.results import Scores

#: Patterns the kernel implements.
FUSED_METHODS = ("proposed", "fixed")
#: Order of the constraints in the kernel's outputs.
FUSED_CONSTRAINTS = ("geometry", "zmp", "friction", "yaw", "joint_position")

_state: dict = {"enabled": True, "compile_s": None, "kernel": None}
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


def compile_seconds() -> float | None:
    """Seconds the first fused call of this process took (compiling or loading the cache)."""
    return _state["compile_s"]


@dataclass(frozen=True, eq=False)
class FusedInputs:
    """What the kernel needs of a problem, packed once (``score_batch``'s params)."""

    params: np.ndarray  # (126,)
    regeneration: bool
    n_samples: int
    names: tuple[str, ...]  # the problem's constraints, a prefix of FUSED_CONSTRAINTS


def fused_inputs(problem: Problem) -> FusedInputs | None:
    """The kernel's inputs for ``problem`` (packed once), or None where it cannot use them."""
    try:
        cached = _INPUTS[problem]
    except KeyError:
        cached = _INPUTS[problem] = _pack(problem)
    if cached is not None and not kernels.available():
        kernels.note_unavailable()
        return None
    return cached


def _pack(problem: Problem) -> FusedInputs | None:
    from gaitplan.robot.kinematics import backward_knee_allowed, knee_branch, leg_position_limits
    from gaitplan.scoring.constraints import DEFAULT_CONSTRAINTS, JointPositionLimit

    opts = problem.options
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


def _kernel():
    """The kernel module (imported on first use: it imports numba)."""
    module = _state.get("kernel")
    if module is None:
        from gaitplan.kernels import paper as module

        _state["kernel"] = module
    return module


def _run(inputs: FusedInputs, speed, S, z, gc_only: bool) -> np.ndarray | None:
    """The kernel's output (K, N_OUT), or None where the numpy path must run instead (it
    validates the candidates and raises the errors for bad ones)."""
    kernel = _kernel()
    S = np.asarray(S, dtype=float)
    z = np.asarray(z, dtype=float)
    if S.ndim == 0:
        S = S.reshape(1)
    if z.ndim == 0:
        z = z.reshape(1)
    if S.ndim != 1 or S.shape != z.shape or np.ndim(speed) != 0:
        return None
    # Contiguous, so that the kernel has one compiled signature (a strided slice, as the
    # optimizer passes, would compile and cache a second one).
    S, z = np.ascontiguousarray(S), np.ascontiguousarray(z)
    out = np.empty((S.shape[0], kernel.N_OUT))
    args = (float(speed), S, z, inputs.params, inputs.regeneration, inputs.n_samples, gc_only)
    if _state["compile_s"] is None:
        t0 = time.perf_counter()
        kernel.score_batch(*args, out)
        _state["compile_s"] = time.perf_counter() - t0
    else:
        kernel.score_batch(*args, out)
    if (out[:, kernel.STATUS] >= kernel.OUT_OF_RANGE).any():  # the numpy path raises
        return None
    return out


def fused_scores(problem: Problem, speed, S, z) -> Scores | None:
    """Problem.score through the kernel, or None where it does not apply (module docstring)."""
    if not _state["enabled"]:
        return None
    inputs = fused_inputs(problem)
    if inputs is None:
        return None
    out = _run(inputs, speed, S, z, False)
    if out is None:
        return None
    from gaitplan.scoring.results import Scores

    kr = _kernel()
    ok = out[:, kr.OK_ : kr.OK_ + kr.N_CON] != 0.0
    names = inputs.names
    return Scores(
        step_length=np.array(S, dtype=float).reshape(-1),
        com_height=np.array(z, dtype=float).reshape(-1),
        msr=out[:, kr.MSR],
        energy=out[:, kr.ENERGY],
        feasible=out[:, kr.FEASIBLE] != 0.0,
        ok={n: ok[:, i] for i, n in enumerate(names)},
        worst={n: out[:, kr.WORST + i] for i, n in enumerate(names)},
        time={n: out[:, kr.TIME + i] for i, n in enumerate(names)},
        margin={n: out[:, kr.MARGIN + i] for i, n in enumerate(names)},
    )


def fused_reach_margin(problem: Problem, speed, S, z) -> np.ndarray | None:
    """Problem.reach_margin (GC's margin) through the kernel, or None where it does not apply."""
    if not _state["enabled"]:
        return None
    inputs = fused_inputs(problem)
    if inputs is None:
        return None
    out = _run(inputs, speed, S, z, True)
    if out is None:
        return None
    return out[:, _kernel().MARGIN]
