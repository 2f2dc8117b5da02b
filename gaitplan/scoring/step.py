"""What the constraints see: K candidate steps, sampled, batched (docs/model.md, "Constraints").

:class:`PatternStep` holds what is known before the kinematics (the COM/ZMP
pattern, the feet, the leg force and its share); :class:`MotionStep` adds the
joint motion of both legs (q, qd, tau). Every array has the K candidates on its
first axis and the N samples on its second. Candidates without a motion (their
legs do not reach) have NaN rows in the motion arrays.

Quantities derived from the motion (joint accelerations, wrenches, motor
currents and voltages, ...) belong on :class:`MotionStep` as further fields
filled by :meth:`gaitplan.scoring.problem.Problem.motion_step`, or as
``functools.cached_property`` methods computed on first use.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gaitplan.model.pattern import COMState, GaitBatch, StepPattern, StepSamples

if TYPE_CHECKING:
    from gaitplan.scoring.drive import DriveState
    from gaitplan.scoring.dynamics import WholeBodyMotion
    from gaitplan.scoring.problem import Problem


@dataclass(frozen=True, eq=False)
class PatternStep:
    """K candidate steps up to the legs' forces (world frame, left foot supporting).

    Attributes:
        problem: The problem being scored (robot, foot, limits, motors, options).
        gaits: The K candidates' gait parameters.
        pattern: Their COM/ZMP pattern (batched).
        samples: The sampled pattern: times (K, N), phases, COM state and ZMP.
        com: Trunk-COM position (K, N, 3) [m].
        com_vel: Its velocity (K, N, 3) [m/s].
        left: Left (support) sole centre (K, N, 3) [m].
        left_vel: Its velocity (K, N, 3) [m/s].
        right: Right (swing) sole centre (K, N, 3) [m].
        right_vel: Its velocity (K, N, 3) [m/s].
        force: Total leg force on the trunk COM (K, N, 3) [N].
        share: Share w of ``force`` on the left leg (K, N) [-].
    """

    problem: Problem
    gaits: GaitBatch
    pattern: StepPattern
    samples: StepSamples
    com: np.ndarray
    com_vel: np.ndarray
    left: np.ndarray
    left_vel: np.ndarray
    right: np.ndarray
    right_vel: np.ndarray
    force: np.ndarray
    share: np.ndarray

    def __len__(self) -> int:
        return len(self.gaits)

    @property
    def t(self) -> np.ndarray:
        """Sample times (K, N) [s]; a phase boundary appears twice."""
        return self.samples.t

    @property
    def phase(self) -> np.ndarray:
        """Phase of each sample (K, N): 0 first DSP, 1 SSP, 2 last DSP."""
        return self.samples.phase

    @property
    def state(self) -> COMState:
        """The COM state and ZMP at each sample, arrays (K, N)."""
        return self.samples.state


@dataclass(frozen=True, eq=False)
class MotionStep(PatternStep):
    """A :class:`PatternStep` with both legs' joint motion.

    Joint arrays have the columns of ``problem.joint_names``; rows of the
    candidates without a motion (``~has_motion``) are NaN.

    Attributes:
        has_motion: (K,) bool, the candidates whose kinematics was solved.
        q: Joint angles (K, N, J) [rad].
        qd: Joint speeds (K, N, J) [rad/s].
        tau: Joint torques (K, N, J) [N m].
        body: The whole-body motion (physical model: floating base, joint
            accelerations, ground wrenches, multibody ZMP;
            :class:`~gaitplan.scoring.dynamics.WholeBodyMotion`), None under the
            paper's model when the scorer does not need it.
        drive: The drives' currents, voltages, motor speeds and powers (K, N, J)
            (:class:`~gaitplan.scoring.drive.DriveState`), None likewise.
    """

    has_motion: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    body: WholeBodyMotion | None = None
    drive: DriveState | None = None
