"""A controller-ready walk: N steps of one evaluated step, resampled at a controller rate.

(docs/model.md, "Controller export".) From one :class:`~gaitplan.scoring.problem.EvalResult`
(one step, left foot supporting, t in [-T/2, T/2]) and the problem that computed it, the
walk of N steps is built by the mirror symmetry of the model (step k is step 0 shifted by
k S in x and k T in time, mirrored y -> -y with the legs swapped when k is odd; the same
rule as :mod:`gaitplan.model.walk`) and sampled on the uniform grid t = -T/2 + i / rate,
i = 0 .. floor(N T rate): strictly increasing times, no duplicated phase-boundary samples.

Every sample is computed, not interpolated: the pattern's closed form gives the COM, its
velocity and acceleration, the ZMP, the swing sole and the load share at each controller
time (right limits at a phase boundary), mirrored and shifted into the world for the step
it falls in; the whole body is then solved on that grid in world axes, the left leg's
share of the ground wrench being the load share of whichever foot is the left one. Under
the physical model the joint angles, speeds, accelerations and torques, the ground
wrenches, the multibody ZMP and ``q_full`` are those of the whole-body dynamics
(:mod:`gaitplan.scoring.dynamics`; the whole-body COM of ``q_full`` is the planned COM);
under the paper's model q, qd and tau are its leg kinematics (section 6) and the rest the
lumped model's, as ``evaluate`` gives them. Currents and voltages are the drives' state
(:mod:`gaitplan.scoring.drive`). ``q_full`` is the configuration of the robot with a
free-flyer root in Pinocchio's order: [base x, y, z, quaternion x, y, z, w, joints in the
model's q order], the trunk upright, the joints outside the legs at the reference posture.
"""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.exceptions import ParameterError, ResultFileError
from gaitplan.fileio import atomic_write, write_together
from gaitplan.model.params import GaitParams
from gaitplan.model.pattern import DSP_FIRST, GaitBatch
from gaitplan.model.swing import swing_foot_acceleration
from gaitplan.scoring.results import step_csv_columns

if TYPE_CHECKING:
    from gaitplan.scoring.problem import EvalResult, Problem

#: Most samples an export may have (one hour at 1 kHz).
MAX_EXPORT_SAMPLES = 3_600_000
#: The arrays of walk.npz besides ``meta``.
NPZ_ARRAYS = ("t", "step", "com", "com_vel", "com_acc", "zmp", "left_sole", "right_sole",
              "left_sole_vel", "right_sole_vel", "w_support", "force", "q", "qd", "tau",
              "qdd", "current", "voltage", "base", "zmp_mb", "wrench_left", "wrench_right",
              "q_full")  # fmt: skip


@dataclass(frozen=True)
class ControllerWalk:
    """A walk on a uniform controller grid (world frame: x forward, y left, z up).

    Arrays have M rows; joint arrays have one column per ``joint_names`` entry.
    """

    rate: float  # [Hz]
    n_steps: int
    model: str  # "physical" or "paper": the model that computed the step
    joint_names: tuple[str, ...]
    q_full_names: tuple[str, ...]  # the model's joints in q_full order (after the base)
    t: np.ndarray  # (M,) [s], strictly increasing, step 1/rate
    step: np.ndarray  # (M,) index of the step
    com: np.ndarray  # (M, 3) planned COM [m] (the whole body's under the physical model)
    com_vel: np.ndarray  # (M, 3) [m/s]
    com_acc: np.ndarray  # (M, 3) [m/s^2]
    zmp: np.ndarray  # (M, 2) planned ZMP [m]
    left_sole: np.ndarray  # (M, 3) [m]
    right_sole: np.ndarray  # (M, 3) [m]
    left_sole_vel: np.ndarray  # (M, 3) [m/s]
    right_sole_vel: np.ndarray  # (M, 3) [m/s]
    w_support: np.ndarray  # (M,) share of the leg force on the LEFT leg [-]
    force: np.ndarray  # (M, 3) total leg force on the trunk COM [N] (the pattern's)
    q: np.ndarray  # (M, J) [rad]
    qd: np.ndarray  # (M, J) [rad/s]
    tau: np.ndarray  # (M, J) [N m]
    qdd: np.ndarray  # (M, J) [rad/s^2]
    current: np.ndarray  # (M, J) motor current [A]
    voltage: np.ndarray  # (M, J) motor voltage [V]
    base: np.ndarray  # (M, 3) root link origin [m]
    zmp_mb: np.ndarray  # (M, 2) multibody ZMP [m]
    wrench_left: np.ndarray  # (M, 6) ground wrench at the left sole centre [N, N m]
    wrench_right: np.ndarray  # (M, 6) the same at the right sole
    q_full: np.ndarray  # (M, nq) Pinocchio configuration, free-flyer root

    def csv_columns(self) -> list[str]:
        """The step CSV's columns (:meth:`EvalResult.csv_columns`)."""
        return step_csv_columns(self.joint_names)

    def csv_table(self) -> np.ndarray:
        """(M, columns) in the order of :meth:`csv_columns`."""
        return np.column_stack(
            [self.t, self.com, self.com_vel[:, :2], self.com_acc[:, :2], self.zmp,
             self.left_sole, self.right_sole, self.w_support, self.q, self.qd, self.tau,
             self.base, self.zmp_mb, self.wrench_left, self.wrench_right, self.qdd,
             self.current, self.voltage]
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

        arrays = {name: getattr(self, name) for name in NPZ_ARRAYS}
        meta = {
            "format": "gaitplan.ControllerWalk/2",
            "rate": self.rate,
            "n_steps": self.n_steps,
            "model": self.model,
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
    result: EvalResult, problem: Problem, n_steps: int = 6, rate: float = 1000.0
) -> ControllerWalk:
    """The walk of ``n_steps`` steps of ``result`` sampled at ``rate`` Hz.

    Args:
        result: An :class:`~gaitplan.scoring.problem.EvalResult` (one step).
        problem: The problem that computed it (its robot, pattern method, foot, model,
            kinematics and drives; e.g. ``problem_from_settings(result.settings)``).
        n_steps: Steps N >= 1.
        rate: Controller rate [Hz] > 0.

    Raises:
        ParameterError: bad ``n_steps``/``rate``, or more than
            :data:`MAX_EXPORT_SAMPLES` samples.
        ResultFileError: the result is not of this problem's robot or model, or has no
            finite trajectory.
        UnreachablePoseError: a leg cannot reach a resampled pose.
    """
    from gaitplan.robot.kinematics import leg_motion
    from gaitplan.scoring import drive as drives
    from gaitplan.scoring.dynamics import reference_dynamics, whole_body_dynamics

    if isinstance(n_steps, bool) or int(n_steps) != n_steps or n_steps < 1:
        raise ParameterError("n_steps", n_steps, "an integer >= 1")
    if not (math.isfinite(rate) and rate > 0):
        raise ParameterError("rate", rate, "a finite number > 0 [Hz]")
    robot = problem.robot
    if tuple(result.joint_names) != tuple(problem.joint_names):
        raise ResultFileError(
            result.robot_name, f"was computed for other joints than {robot.model.name}'s legs"
        )
    if result.options.model != problem.options.model:
        raise ResultFileError(
            result.robot_name,
            f"was computed under model {result.options.model!r}, the problem is "
            f"{problem.options.model!r}",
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
    gait = GaitParams(result.speed, result.step_length, result.com_height, result.step_width,
                      result.clearance, result.dsp_ratio, result.gravity)  # fmt: skip
    gaits = GaitBatch.from_params(gait)
    ps = problem.pattern_step(gaits, times=local[None])
    st = ps.state
    zeros = np.zeros(count)
    com_acc_l = np.stack([st.xdd[0], st.ydd[0], zeros], axis=-1)
    swing_acc_l = swing_foot_acceleration(gaits, ps.t, ps.phase)[0]

    odd = (k % 2 == 1)[:, None]
    mirror = np.array([1.0, -1.0, 1.0])
    shift = np.stack([k * result.step_length, zeros, zeros], axis=-1)

    def place(a: np.ndarray, moves: bool = True) -> np.ndarray:
        """Step k's world value: mirrored when k is odd, shifted by k S when a position."""
        out = np.where(odd, a * mirror[: a.shape[1]], a)
        return out + shift[:, : a.shape[1]] if moves else out

    def swap(left: np.ndarray, right: np.ndarray, moves: bool) -> tuple[np.ndarray, np.ndarray]:
        """The world's left and right soles: odd steps swap the legs."""
        a, b = place(left, moves), place(right, moves)
        return np.where(odd, b, a), np.where(odd, a, b)

    com, zmp = place(ps.com[0]), place(np.stack([st.p[0], st.q[0]], axis=-1))
    com_vel, com_acc = place(ps.com_vel[0], False), place(com_acc_l, False)
    force = place(ps.force[0], False)
    left, right = swap(ps.left[0], ps.right[0], True)
    left_vel, right_vel = swap(ps.left_vel[0], ps.right_vel[0], False)
    left_acc, right_acc = swap(np.zeros((count, 3)), swing_acc_l, False)
    w_left = np.where(odd[:, 0], 1.0 - ps.share[0], ps.share[0])

    # The whole body in world axes: every sample coded as double support, so that the left
    # sole's share of the ground wrench is w_left (1 or 0 in single support).
    phase = np.full((1, count), DSP_FIRST)
    soles = {"left": (left[None], left_vel[None], left_acc[None]),
             "right": (right[None], right_vel[None], right_acc[None])}  # fmt: skip
    args = (robot, phase, w_left[None], com[None], com_vel[None], com_acc[None], soles)
    if problem.physical and problem.options.kinematics == "reference":
        body = reference_dynamics(*args, gravity=problem.gravity)
    else:
        body = whole_body_dynamics(*args, t=times[None], gravity=problem.gravity,
                                   massless=not problem.physical)  # fmt: skip
    names = tuple(problem.joint_names)
    cols = [body.joint_names.index(j) for j in names]
    qdd = body.qdd[0][:, cols]
    if problem.physical:
        q, qd, tau = (a[0][:, cols] for a in (body.q, body.qd, body.tau))
    else:  # the paper's leg kinematics with its own leg force (section 6)
        q, qd, tau = (np.empty((count, len(names))) for _ in range(3))
        for side, sole, sole_vel, share in (
            ("left", left, left_vel, w_left),
            ("right", right, right_vel, 1.0 - w_left),
        ):
            leg = robot.legs[side]
            motion = leg_motion(robot, leg, com[None], com_vel[None], sole[None],
                                sole_vel[None], (share[:, None] * force)[None],
                                method=problem.options.kinematics, t=times[None])  # fmt: skip
            c = [names.index(j) for j in leg.joint_names]
            q[:, c], qd[:, c], tau[:, c] = motion.q[0], motion.qd[0], motion.tau[0]
    drive = drives.drive_state(tau, qd, qdd, problem.drive)
    return ControllerWalk(
        rate=float(rate),
        n_steps=int(n_steps),
        model=problem.options.model,
        joint_names=names,
        q_full_names=tuple(robot.model.names)[2:],
        t=times,
        step=k,
        com=com,
        com_vel=com_vel,
        com_acc=com_acc,
        zmp=zmp,
        left_sole=left,
        right_sole=right,
        left_sole_vel=left_vel,
        right_sole_vel=right_vel,
        w_support=w_left,
        force=force,
        q=q,
        qd=qd,
        tau=tau,
        qdd=qdd,
        current=drive.current,
        voltage=drive.voltage,
        base=body.base[0],
        zmp_mb=body.zmp[0],
        wrench_left=body.wrench_left[0],
        wrench_right=body.wrench_right[0],
        q_full=body.q_full[0],
    )
