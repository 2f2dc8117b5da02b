"""A controller-ready walk: N steps of one evaluated step, resampled at a controller rate.

(docs/model.md, "Controller export".) From one :class:`~gaitplan.scoring.problem.EvalResult`
(one step, left foot supporting, t in [-T/2, T/2]) the walk of N steps is built by
the mirror symmetry of the model (step k is step 0 shifted by k S in x and k T in
time, mirrored y -> -y with the legs swapped when k is odd; the same rule as
:mod:`gaitplan.model.walk`) and sampled on the uniform grid t = -T/2 + i / rate,
i = 0 .. floor(N T rate): strictly increasing times, no duplicated phase-boundary
samples.

Between two samples of the step, positions are interpolated by cubic Hermite
interpolation with their velocities (COM and soles: C1 across samples and across
step joins, where the model's step ends in the state the next one starts from);
accelerations, the ZMP, the leg force and the load share, which jump at phase
boundaries, linearly within each interval, taking the left and right limits the
step holds at a boundary. The joint angles, speeds and torques are then computed
on the resampled grid by the same leg kinematics as the evaluation (the legs' IK,
qdot = J^-1 v and tau = J^T w F), so they are consistent with the positions at
every controller sample. ``q_full`` is the whole-body configuration of the robot
with a free-flyer root in Pinocchio's order: [base x, y, z, quaternion x, y, z, w,
joints in the model's q order], the trunk upright, the joints outside the legs
at the reference posture.
"""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gaitplan.exceptions import ParameterError, ResultFileError
from gaitplan.fileio import atomic_write, write_together
from gaitplan.robot.biped import Robot
from gaitplan.robot.kinematics import configuration, leg_motion

#: Most samples an export may have (one hour at 1 kHz).
MAX_EXPORT_SAMPLES = 3_600_000


@dataclass(frozen=True)
class ControllerWalk:
    """A walk on a uniform controller grid (world frame: x forward, y left, z up).

    Arrays have M rows; joint arrays have one column per ``joint_names`` entry.
    """

    rate: float  # [Hz]
    n_steps: int
    joint_names: tuple[str, ...]
    q_full_names: tuple[str, ...]  # the model's joints in q_full order (after the base)
    t: np.ndarray  # (M,) [s], strictly increasing, step 1/rate
    step: np.ndarray  # (M,) index of the step
    com: np.ndarray  # (M, 3) [m]
    com_vel: np.ndarray  # (M, 3) [m/s]
    com_acc: np.ndarray  # (M, 3) [m/s^2]
    zmp: np.ndarray  # (M, 2) [m]
    left_sole: np.ndarray  # (M, 3) [m]
    right_sole: np.ndarray  # (M, 3) [m]
    left_sole_vel: np.ndarray  # (M, 3) [m/s]
    right_sole_vel: np.ndarray  # (M, 3) [m/s]
    w_support: np.ndarray  # (M,) share of the leg force on the LEFT leg [-]
    force: np.ndarray  # (M, 3) total leg force on the trunk COM [N]
    q: np.ndarray  # (M, J) [rad]
    qd: np.ndarray  # (M, J) [rad/s]
    tau: np.ndarray  # (M, J) [N m]
    q_full: np.ndarray  # (M, nq) Pinocchio configuration, free-flyer root

    def csv_columns(self) -> list[str]:
        """The step CSV's columns (:meth:`EvalResult.csv_columns`)."""
        cols = ["t", "com_x", "com_y", "com_z", "com_vx", "com_vy", "com_ax", "com_ay"]
        cols += ["zmp_x", "zmp_y", "left_sole_x", "left_sole_y", "left_sole_z"]
        cols += ["right_sole_x", "right_sole_y", "right_sole_z", "w_support"]
        for prefix in ("q", "qd", "tau"):
            cols += [f"{prefix}_{j}" for j in self.joint_names]
        return cols

    def csv_table(self) -> np.ndarray:
        """(M, columns) in the order of :meth:`csv_columns`."""
        return np.column_stack(
            [self.t, self.com, self.com_vel[:, :2], self.com_acc[:, :2], self.zmp,
             self.left_sole, self.right_sole, self.w_support, self.q, self.qd, self.tau]
        )  # fmt: skip

    def write(self, folder: str | os.PathLike[str]) -> list[Path]:
        """Write ``folder/walk.csv`` and ``folder/walk.npz`` atomically; the paths written.

        Both are written or neither (:func:`gaitplan.fileio.write_together`): if the second
        cannot be written, the first does not appear either.
        """
        folder = Path(folder)
        table, cols = self.csv_table(), self.csv_columns()

        def write_csv(f):
            w = csv.writer(f)
            w.writerow(cols)
            for row in table:
                w.writerow([repr(float(v)) for v in row])

        arrays = {
            name: getattr(self, name)
            for name in ("t", "step", "com", "com_vel", "com_acc", "zmp", "left_sole",
                         "right_sole", "left_sole_vel", "right_sole_vel", "w_support",
                         "force", "q", "qd", "tau", "q_full")
        }  # fmt: skip
        meta = {
            "format": "gaitplan.ControllerWalk/1",
            "rate": self.rate,
            "n_steps": self.n_steps,
            "joint_names": list(self.joint_names),
            "q_full_names": list(self.q_full_names),
            "q_full_layout": "base x y z [m], quaternion x y z w, joints [rad] (Pinocchio)",
        }

        def write_npz(f):
            np.savez(f, meta=np.array(json.dumps(meta)), **arrays)

        with write_together():  # both files or neither
            return [
                atomic_write(folder / "walk.csv", write_csv),
                atomic_write(folder / "walk.npz", write_npz, binary=True),
            ]


def controller_walk(
    result, robot: Robot, n_steps: int = 6, rate: float = 1000.0, kinematics: str = "fast"
) -> ControllerWalk:
    """The walk of ``n_steps`` steps of ``result`` on ``robot``, sampled at ``rate`` Hz.

    Args:
        result: An :class:`~gaitplan.scoring.problem.EvalResult` (one step).
        robot: The robot it was computed for.
        n_steps: Steps N >= 1.
        rate: Controller rate [Hz] > 0.
        kinematics: Leg kinematics ("fast" or "reference"), as in the evaluation.

    Raises:
        ParameterError: bad ``n_steps``/``rate``, or more than
            :data:`MAX_EXPORT_SAMPLES` samples.
        ResultFileError: the result is not of this robot, or has no finite trajectory.
        UnreachablePoseError: a leg cannot reach a resampled pose.
    """
    if isinstance(n_steps, bool) or int(n_steps) != n_steps or n_steps < 1:
        raise ParameterError("n_steps", n_steps, "an integer >= 1")
    if not (math.isfinite(rate) and rate > 0):
        raise ParameterError("rate", rate, "a finite number > 0 [Hz]")
    leg_joints = {leg.name: leg.joint_names for leg in robot.legs.values()}
    if set(result.joint_names) != {j for names in leg_joints.values() for j in names}:
        raise ResultFileError(
            result.robot_name, f"was computed for other joints than {robot.model.name}'s legs"
        )
    step_arrays = (result.com, result.left_sole, result.right_sole, result.q)
    if not all(np.isfinite(a).all() for a in step_arrays):
        raise ResultFileError(
            result.robot_name, "the step has no finite trajectory (its legs do not reach)"
        )
    period = result.period
    count = math.floor(n_steps * period * rate + 1e-9) + 1
    if count > MAX_EXPORT_SAMPLES:
        raise ParameterError(
            "rate", rate, f"at most {MAX_EXPORT_SAMPLES} samples in all ({count} asked)"
        )
    t0 = float(result.t[0])
    times = t0 + np.arange(count) / rate
    k = np.clip(np.floor((times - t0) / period + 1e-12).astype(int), 0, n_steps - 1)
    local = np.clip(times - k * period, result.t[0], result.t[-1])
    interp = _StepInterpolator(result.t, local)

    com, com_vel = interp.hermite(result.com, result.com_vel)
    left, left_vel = interp.hermite(result.left_sole, result.left_sole_vel)
    right, right_vel = interp.hermite(result.right_sole, result.right_sole_vel)
    com_acc = interp.linear(result.com_acc)
    zmp = interp.linear(result.zmp)
    force = interp.linear(result.force)
    w = interp.linear(result.w_support)

    odd = (k % 2 == 1)[:, None]
    mirror = np.array([1.0, -1.0, 1.0])
    shift = np.stack([k * result.step_length, np.zeros(count), np.zeros(count)], axis=-1)

    def place(a: np.ndarray, moves: bool = True) -> np.ndarray:
        """Step k's world value: mirrored when k is odd, shifted by k S when a position."""
        out = np.where(odd, a * mirror[: a.shape[1]], a)
        return out + shift[:, : a.shape[1]] if moves else out

    com, zmp = place(com), place(zmp)
    com_vel, com_acc, force = place(com_vel, False), place(com_acc, False), place(force, False)
    # Odd steps swap the legs: the left sole does what the right one did in step 0.
    left_w = np.where(odd, place(right), place(left))
    right_w = np.where(odd, place(left), place(right))
    left_wv = np.where(odd, place(right_vel, False), place(left_vel, False))
    right_wv = np.where(odd, place(left_vel, False), place(right_vel, False))
    w_left = np.where(odd[:, 0], 1.0 - w, w)

    names = tuple(result.joint_names)
    q, qd, tau = (np.empty((count, len(names))) for _ in range(3))
    leg_q = {}
    for side, sole, sole_vel, share in (
        ("left", left_w, left_wv, w_left),
        ("right", right_w, right_wv, 1.0 - w_left),
    ):
        leg = robot.legs[side]
        leg_force = share[:, None] * force
        motion = leg_motion(robot, leg, com[None], com_vel[None], sole[None], sole_vel[None],
                            leg_force[None], method=kinematics, t=times[None])  # fmt: skip
        cols = [names.index(j) for j in leg.joint_names]
        q[:, cols], qd[:, cols], tau[:, cols] = motion.q[0], motion.qd[0], motion.tau[0]
        leg_q[side] = motion.q[0]
    q_full = configuration(robot, com, leg_q, robot.q_ref)
    return ControllerWalk(
        rate=float(rate),
        n_steps=int(n_steps),
        joint_names=names,
        q_full_names=tuple(robot.model.names)[2:],
        t=times,
        step=k,
        com=com,
        com_vel=com_vel,
        com_acc=com_acc,
        zmp=zmp,
        left_sole=left_w,
        right_sole=right_w,
        left_sole_vel=left_wv,
        right_sole_vel=right_wv,
        w_support=w_left,
        force=force,
        q=q,
        qd=qd,
        tau=tau,
        q_full=q_full,
    )


class _StepInterpolator:
    """Interpolation of step samples (t non-decreasing, boundaries duplicated) at ``at``.

    Each query time falls in an interval [t_i, t_j], t_i < t_j, of consecutive
    samples; at a duplicated boundary the interval starts at its right limit, so
    a quantity that jumps there is taken on the correct side.
    """

    def __init__(self, t: np.ndarray, at: np.ndarray):
        t = np.asarray(t, dtype=float)
        i = np.searchsorted(t, at, side="right") - 1
        i = np.clip(i, 0, len(t) - 2)
        # The last sample (and a boundary sitting exactly at it) closes the previous interval.
        while np.any(same := t[i + 1] <= t[i]):
            i = np.where(same, i - 1, i)
        self.i, self.j = i, i + 1
        self.h = (t[self.j] - t[self.i])[:, None]
        self.s = ((at - t[self.i]) / (t[self.j] - t[self.i]))[:, None]

    def linear(self, a: np.ndarray) -> np.ndarray:
        a = np.asarray(a, dtype=float)
        flat = a.reshape(len(a), -1)
        out = (1 - self.s) * flat[self.i] + self.s * flat[self.j]
        return out.reshape(-1, *a.shape[1:])

    def hermite(self, p: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cubic Hermite position and its derivative from samples ``p`` and velocities ``v``."""
        s, h = self.s, self.h
        p0, p1, v0, v1 = p[self.i], p[self.j], v[self.i], v[self.j]
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        pos = h00 * p0 + h10 * h * v0 + h01 * p1 + h11 * h * v1
        d00, d10 = (6 * s**2 - 6 * s) / h, 3 * s**2 - 4 * s + 1
        d01, d11 = (-6 * s**2 + 6 * s) / h, 3 * s**2 - 2 * s
        vel = d00 * p0 + d10 * v0 + d01 * p1 + d11 * v1
        return pos, vel
