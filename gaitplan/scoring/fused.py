"""The fused scorer of the paper model: Problem.score in one compiled pass (docs/model.md, "Speed").

:func:`fused_inputs` checks whether a problem can use the kernel of
:mod:`gaitplan.kernels.paper` (numba importable, the proposed or fixed
pattern, the paper model, both legs with the closed-form IK, the default
constraints) and packs what the kernel needs once per problem;
:func:`fused_scores` runs it on K candidates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitplan import kernels
from gaitplan.robot.kinematics import closed_form_leg

#: Patterns the kernel implements.
FUSED_METHODS = ("proposed", "fixed")


@dataclass(frozen=True, eq=False)
class FusedInputs:
    """What the kernel needs of a problem, packed once (see ``score_batch``)."""

    params: np.ndarray  # (76,)
    regeneration: bool
    n_samples: int


def fused_inputs(problem, shortest: float, longest: float) -> FusedInputs | None:
    """The kernel's inputs for ``problem``, or None when it cannot use the kernel.

    Args:
        problem: A :class:`~gaitplan.scoring.problem.Problem`.
        shortest, longest: GC's band of |hip - ankle| [m].
    """
    opts = problem.options
    if opts.method not in FUSED_METHODS or opts.kinematics != "fast":
        return None
    robot = problem.robot
    cfs = [closed_form_leg(robot, name) for name in ("left", "right")]
    if any(cf is None for cf in cfs) or getattr(robot, "allow_closed_form", True) is False:
        return None
    if not kernels.available():
        kernels.note_unavailable()
        return None
    foot = problem.foot
    eta = 0.0 if opts.method == "fixed" else foot.eta
    mass = float(robot.mass)
    sign = mass if opts.force_convention == "physical" else -mass
    scalars = np.array(
        [
            problem.step_width,
            problem.clearance,
            problem.dsp_ratio,
            problem.gravity,
            eta * foot.half_length,
            eta * foot.half_width,
            foot.azr_half_length,
            foot.azr_half_width,
            mass,
            sign,
            shortest,
            longest,
        ]
    )
    legs = np.zeros((2, 14))
    coef = np.zeros((2, 3, 6))
    for i, (name, cf) in enumerate(zip(("left", "right"), cfs, strict=True)):
        leg = robot.legs[name]
        r_h = robot.com_offset - cf.hip
        legs[i, 0:3] = leg.ankle + robot.com_offset - leg.hip
        legs[i, 3:6] = cf.ankle + r_h
        legs[i, 6:8] = cf.thigh, cf.shank
        legs[i, 8:11] = r_h
        cols = [problem.joint_names.index(j) for j in leg.joint_names]
        c = problem.coeffs
        coef[i] = np.array([c.a[cols], c.b[cols], c.c[cols]])
    params = np.concatenate([scalars, legs.ravel(), coef.ravel()])
    return FusedInputs(params, bool(opts.regeneration), int(opts.n_samples))


def fused_scores(inputs: FusedInputs, speed: float, S: np.ndarray, z: np.ndarray):
    """(worst (K, 4), time (K, 4), energy (K,), status (K,)) of K candidates.

    Constraint columns: geometry, zmp, friction, yaw. Status 0 ok, 1 the closed
    form cannot reach although GC holds, 2 omega T / 2 out of range.
    """
    from gaitplan.kernels.paper import score_batch

    out = np.empty((S.shape[0], 10))
    score_batch(float(speed), S, z, inputs.params, inputs.regeneration, inputs.n_samples, out)
    return out[:, 0:4], out[:, 4:8], out[:, 8], out[:, 9].astype(np.int64)
