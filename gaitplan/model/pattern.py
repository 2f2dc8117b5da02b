"""The interface every COM/ZMP pattern implements, and sampling exact at phase boundaries.

A pattern describes ONE step (docs/model.md section 1): t in [-T/2, T/2], left foot
supporting, centred at (0, +W/2); the COM goes from x = -S/2 to x = +S/2 at
the constant height z_c. Patterns are batched: one object can hold K candidate
gaits (arrays of shape (K, 1)) so that the optimiser evaluates many candidates
in one numpy call; a pattern built from one :class:`~gaitplan.model.params.GaitParams`
is the batch K = 1, and the same code serves both.

Segments. Every pattern has the phase boundaries -T/2, -T_ss/2, T_ss/2, T/2,
plus its own kinks inside single support (``_ssp_kinks``). Segment 0 is the
first half double support (DSP), segments 1 .. m+1 the single-support pieces,
segment m+2 the last half DSP. Within a segment every signal is smooth; at a
boundary the acceleration and the ZMP may jump, so a sample grid holds every
boundary twice, once as the left limit and once as the right limit (their
time step is zero, so the trapezoidal rule integrates each segment exactly as
if it were alone).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from gaitplan.exceptions import ParameterError
from gaitplan.model.params import (
    DEFAULT_CLEARANCE,
    DEFAULT_DSP_RATIO,
    DEFAULT_STEP_WIDTH,
    GRAVITY,
    FootParams,
    GaitParams,
    check_period,
)

#: Phase codes used in :attr:`StepSamples.phase`.
DSP_FIRST, SSP, DSP_LAST = 0, 1, 2


@dataclass(frozen=True)
class GaitBatch:
    """K candidate gaits that share W, C, DSP ratio and g; arrays of shape (K, 1).

    The fields mirror :class:`~gaitplan.model.params.GaitParams`.
    """

    speed: np.ndarray  # V [m/s], (K, 1)
    step_length: np.ndarray  # S [m], (K, 1)
    com_height: np.ndarray  # z_c [m], (K, 1)
    step_width: float = DEFAULT_STEP_WIDTH  # W [m]
    clearance: float = DEFAULT_CLEARANCE  # C [m]
    dsp_ratio: float = DEFAULT_DSP_RATIO  # T_ds / T [-]
    gravity: float = GRAVITY  # g [m/s^2]

    def __post_init__(self) -> None:
        arrays = np.broadcast_arrays(
            *(np.asarray(getattr(self, n), dtype=float) for n in self._ARRAYS)
        )
        for name, arr in zip(self._ARRAYS, arrays, strict=True):
            arr = np.ascontiguousarray(arr).reshape(-1, 1)
            bad = ~(np.isfinite(arr) & (arr > 0))
            if bad.any():
                raise ParameterError(name, float(arr[bad][0]), "> 0 and finite")
            object.__setattr__(self, name, arr)
        check_period(self.speed, self.step_length)
        # Reuse GaitParams' checks of the shared scalars.
        GaitParams(
            1.0,
            1.0,
            1.0,
            step_width=self.step_width,
            clearance=self.clearance,
            dsp_ratio=self.dsp_ratio,
            gravity=self.gravity,
        )

    _ARRAYS = ("speed", "step_length", "com_height")

    @classmethod
    def from_params(cls, gait: GaitParams) -> GaitBatch:
        """The batch K = 1 holding ``gait``."""
        return cls(
            np.array([[gait.speed]]),
            np.array([[gait.step_length]]),
            np.array([[gait.com_height]]),
            step_width=gait.step_width,
            clearance=gait.clearance,
            dsp_ratio=gait.dsp_ratio,
            gravity=gait.gravity,
        )

    def __len__(self) -> int:
        return self.speed.shape[0]

    def params(self, k: int) -> GaitParams:
        """Candidate k as :class:`~gaitplan.model.params.GaitParams`."""
        return GaitParams(
            float(self.speed[k, 0]),
            float(self.step_length[k, 0]),
            float(self.com_height[k, 0]),
            step_width=self.step_width,
            clearance=self.clearance,
            dsp_ratio=self.dsp_ratio,
            gravity=self.gravity,
        )

    @property
    def period(self) -> np.ndarray:
        """T = S / V [s], (K, 1)."""
        return self.step_length / self.speed

    @property
    def t_ds(self) -> np.ndarray:
        """T_ds [s], (K, 1)."""
        return self.dsp_ratio * self.period

    @property
    def t_ss(self) -> np.ndarray:
        """T_ss = T - T_ds [s], (K, 1)."""
        return self.period - self.t_ds

    @property
    def omega(self) -> np.ndarray:
        """sqrt(g / z_c) [1/s], (K, 1)."""
        return np.sqrt(self.gravity / self.com_height)


@dataclass(frozen=True)
class COMState:
    """COM and ZMP at given times; every array has the shape of the times asked for."""

    x: np.ndarray  # COM forward position [m]
    y: np.ndarray  # COM lateral position [m]
    xd: np.ndarray  # [m/s]
    yd: np.ndarray  # [m/s]
    xdd: np.ndarray  # [m/s^2]
    ydd: np.ndarray  # [m/s^2]
    p: np.ndarray  # ZMP forward position [m]
    q: np.ndarray  # ZMP lateral position [m]


@dataclass(frozen=True)
class StepSamples:
    """A step sampled on a grid exact at phase boundaries; arrays of shape (K, N).

    ``t`` is non-decreasing along each row; boundary times appear twice (left
    and right limits), with ``seg`` telling which segment's formula a sample
    used and ``phase`` whether it is in the first DSP, SSP or the last DSP.
    """

    t: np.ndarray  # [s]
    seg: np.ndarray  # segment index (int)
    phase: np.ndarray  # DSP_FIRST, SSP or DSP_LAST (int)
    state: COMState


class StepPattern(ABC):
    """A COM/ZMP pattern for one step, possibly batched over K candidates.

    Subclasses implement :meth:`_setup`, :meth:`_ssp_kinks` and :meth:`_evaluate`
    with numpy broadcasting over the leading candidate axis, so that one copy
    of the maths serves a single gait and a batch.

    Args:
        gait: One gait, or a :class:`GaitBatch` of K candidates.
        foot: The sole and its allowable ZMP region (shared by the batch).
    """

    #: Name used on the command line (``--method``).
    name: str = ""

    #: Whether the pattern uses the foot's ZMP allowance eta (False: its ZMP allowance is 0).
    uses_eta: bool = True

    def __init__(self, gait: GaitParams | GaitBatch, foot: FootParams | None = None):
        self.single = isinstance(gait, GaitParams)
        self.gait = GaitBatch.from_params(gait) if isinstance(gait, GaitParams) else gait
        self.foot = foot if foot is not None else FootParams()
        self._setup()
        g = self.gait
        kinks = np.asarray(self._ssp_kinks(), dtype=float).reshape(len(g), -1)
        self._boundaries = np.hstack([-g.period / 2, -g.t_ss / 2, kinks, g.t_ss / 2, g.period / 2])

    # -- to implement -------------------------------------------------------
    @abstractmethod
    def _setup(self) -> None:
        """Compute the pattern's coefficients from ``self.gait`` and ``self.foot``."""

    @abstractmethod
    def _ssp_kinks(self) -> np.ndarray:
        """Times strictly inside single support where a formula changes, (K, m), sorted."""

    @abstractmethod
    def _evaluate(self, t: np.ndarray, seg: np.ndarray) -> COMState:
        """COM and ZMP at times ``t`` (K, N) using the formulas of segments ``seg`` (K, N)."""

    # -- provided -----------------------------------------------------------
    @property
    def eta(self) -> float:
        """The ZMP allowance factor the pattern uses [-] (0 for the fixed-ZMP baseline)."""
        return self.foot.eta if self.uses_eta else 0.0

    @property
    def boundaries(self) -> np.ndarray:
        """Segment boundaries, (K, m + 4) for a batch, (m + 4,) for a single gait [s]."""
        return self._boundaries[0] if self.single else self._boundaries

    @property
    def n_segments(self) -> int:
        """Number of segments (m + 3)."""
        return self._boundaries.shape[1] - 1

    def phase_of_segment(self, seg: np.ndarray) -> np.ndarray:
        """DSP_FIRST, SSP or DSP_LAST for each segment index."""
        last = self.n_segments - 1
        return np.where(seg == 0, DSP_FIRST, np.where(seg == last, DSP_LAST, SSP))

    def segment(self, t: np.ndarray, side: str = "right") -> np.ndarray:
        """Segment index of each time (K, N); at a boundary, the segment to its ``side``."""
        t2 = self._as_batch_times(t)
        inner = self._boundaries[:, 1:-1]
        if side == "right":
            seg = (t2[..., None] >= inner[:, None, :]).sum(-1)
        elif side == "left":
            seg = (t2[..., None] > inner[:, None, :]).sum(-1)
        else:
            raise ParameterError("side", side, '"left" or "right"')
        return seg

    def state(self, t: np.ndarray | float, side: str = "right") -> COMState:
        """COM and ZMP at times ``t``; right-continuous at boundaries unless ``side="left"``.

        For a single gait ``t`` may be a scalar or a 1-D array, and the result has
        its shape; for a batch ``t`` is (N,) (shared) or (K, N).
        """
        t_in = np.asarray(t, dtype=float)
        t2 = self._as_batch_times(t_in)
        st = self._evaluate(t2, self.segment(t2, side))
        if self.single:
            shape = t_in.shape
            st = COMState(*(np.reshape(v, shape) for v in _fields(st)))
        return st

    def pos(self, t: np.ndarray | float) -> np.ndarray:
        """COM (x, y) at ``t`` [m], shape (..., 2)."""
        s = self.state(t)
        return np.stack([s.x, s.y], axis=-1)

    def vel(self, t: np.ndarray | float) -> np.ndarray:
        """COM velocity (xd, yd) at ``t`` [m/s], shape (..., 2)."""
        s = self.state(t)
        return np.stack([s.xd, s.yd], axis=-1)

    def acc(self, t: np.ndarray | float) -> np.ndarray:
        """COM acceleration (xdd, ydd) at ``t`` [m/s^2], shape (..., 2)."""
        s = self.state(t)
        return np.stack([s.xdd, s.ydd], axis=-1)

    def zmp(self, t: np.ndarray | float) -> np.ndarray:
        """ZMP (p, q) at ``t`` [m], shape (..., 2)."""
        s = self.state(t)
        return np.stack([s.p, s.q], axis=-1)

    def sample_times(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """A grid of ``n`` uniform times plus every boundary as left and right limit.

        Returns:
            (t, seg), each (K, n + 2 (m + 2)): times sorted along each row, and the
            segment whose formula each sample uses.
        """
        if int(n) < 2:
            raise ParameterError("n_samples", n, ">= 2")
        b = self._boundaries
        k, nb = b.shape
        u = np.linspace(0.0, 1.0, int(n))[1:-1]
        t_uni = b[:, :1] + u[None, :] * (b[:, -1:] - b[:, :1])
        # Count the inner boundaries at or before each time (a loop over the few
        # boundaries is ~50x faster than summing a (K, n, m + 2) boolean array).
        seg_uni = np.zeros(t_uni.shape, dtype=int)
        for j in range(1, nb - 1):
            seg_uni += t_uni >= b[:, j : j + 1]
        # Interior boundary j (1..nb-2): left limit in segment j-1, right limit in j.
        inner = b[:, 1:-1]
        j = np.arange(1, nb - 1)
        t_b = np.concatenate([b[:, :1], inner, inner, b[:, -1:]], axis=1)
        seg_b = np.concatenate(
            [
                np.zeros((k, 1), int),
                np.broadcast_to(j - 1, inner.shape),
                np.broadcast_to(j, inner.shape),
                np.full((k, 1), nb - 2),
            ],
            axis=1,
        )
        t_all = np.concatenate([t_uni, t_b], axis=1)
        seg_all = np.concatenate([seg_uni, seg_b], axis=1)
        # Sort by time, then by segment so that a left limit precedes its right limit.
        # (Two stable argsorts: what np.lexsort does, but about 10x faster along axis 1.)
        by_seg = np.argsort(seg_all, axis=1, kind="stable")
        by_time = np.argsort(np.take_along_axis(t_all, by_seg, axis=1), axis=1, kind="stable")
        order = np.take_along_axis(by_seg, by_time, axis=1)
        return (
            np.take_along_axis(t_all, order, axis=1),
            np.take_along_axis(seg_all, order, axis=1),
        )

    def sample(self, n: int = 200) -> StepSamples:
        """The step on :meth:`sample_times` ``(n)``; arrays (K, N) (K = 1 for one gait)."""
        t, seg = self.sample_times(n)
        phase = self.phase_of_segment(seg)
        return StepSamples(t=t, seg=seg, phase=phase, state=self._evaluate(t, seg))

    def _as_batch_times(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        k = len(self.gait)
        if self.single:
            return t.reshape(1, -1)
        if t.ndim == 1:
            return np.broadcast_to(t, (k, t.shape[0]))
        if t.ndim == 2 and t.shape[0] == k:
            return t
        raise ParameterError("t", t.shape, f"shape (N,) or ({k}, N) for a batch of {k}")


def _fields(state: COMState) -> tuple[np.ndarray, ...]:
    return (state.x, state.y, state.xd, state.yd, state.xdd, state.ydd, state.p, state.q)
