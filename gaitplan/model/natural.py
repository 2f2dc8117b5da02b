"""Natural-ZMP baselines of the paper's Fig. 8 (docs/model.md section 3).

A ZMP reference that moves forward under the support sole (Erbatur and Kurt,
IEEE Trans. Ind. Electron. 56(3), 2009; Taskiran et al., ICRA 2010) is turned
into a COM by the Fourier-series solution of the linear inverted pendulum
(LIPM) ``x - xdd / omega^2 = p``. The step, timing, AZR, swing foot, load
sharing and energy model are those of the proposed method; only the COM/ZMP
pattern differs.

References, in the support-foot frame of the step of docs/model.md section 1
(t in [-T/2, T/2], left foot centred at (0, +W/2)); ``h = T_ss / 2``:

    p_ref: -S/2 at -T/2, linear to -eta a at -h, linear to +eta a at +h,
           linear to +S/2 at +T/2
    q_ref (method 1): 0 at -T/2, linear to W/2 at -h, W/2 in single support,
           linear to 0 at +T/2
    q_ref (method 2, arc): as method 1 but q_ref = W/2 - eta b cos(pi t / T_ss)
           in single support

The walk repeats the step shifted by S and mirrored in y, so
``p_ref(t) = V t + r(t)`` with ``r`` of period T, and ``q_ref(t + T) = -q_ref(t)``
(period 2T). Both are expanded in closed form (no quadrature):

    r(t)     = sum_j B_j sin(j Omega t),        Omega = 2 pi / T,  j = 1 .. N
    B_j      = 4 Delta sin(j Omega h) / (T (j Omega)^2),
               Delta = 2 eta a / T_ss - (S/2 - eta a) / (T_ds/2)   (slope jump)
    q_ref(t) = sum_k A_k cos(k Omega_q t),      Omega_q = pi / T,  k = 1, 3 .. 2N+1
    A_k      = 4 W cos(k Omega_q h) / (T T_ds (k Omega_q)^2)
               - (2 eta b / T) h [sinc((alpha - w) h / pi) + sinc((alpha + w) h / pi)]
               (second line for method 2 only; w = k Omega_q, alpha = pi / T_ss,
               sinc(x) = sin(pi x) / (pi x))

Both come from integrating by parts twice: the references are continuous and
piecewise linear (plus the arc), so their second derivative is a sum of Dirac
impulses at the kinks ``+-h``, and the ends ``+-T/2`` contribute nothing
(``r(+-T/2) = 0``; ``cos(k pi / 2) = 0`` for odd k).

Harmonic j is weighted by the Lanczos factor ``sigma_j = sinc(j / (N + 1))``;
the ZMP the robot follows is the sigma-weighted series and the COM divides each
harmonic by ``1 + (frequency / omega)^2``:

    p(t) = V t + sum_j sigma_j B_j sin(j Omega t)
    x(t) = V t + sum_j sigma_j B_j / (1 + (j Omega / omega)^2) sin(j Omega t)

so ``x - xdd / omega^2 = p`` holds exactly, term by term. Decision (not in
the model, which leaves "harmonic k" open for the period-2T lateral series): the
Lanczos window is the same function of frequency in both planes,
``sigma(f) = sinc(f T / (2 pi (N + 1)))``; the lateral series therefore runs to
the odd harmonics k <= 2N + 1 of pi / T with ``sigma_k = sinc(k / (2N + 2))``,
which spans the same band as the sagittal one. ``N`` is the option
``harmonics``.

Properties that follow: ``x(+-T/2) = +-S/2``, ``p(+-T/2) = +-S/2`` and
``y(+-T/2) = q(+-T/2) = 0`` exactly (every sine term vanishes at ``j pi`` and
every odd cosine at ``k pi / 2``); every signal is infinitely differentiable, so
there is no kink inside single support and the ZMP does not jump at the phase
changes. The price: the smoothed ZMP only approximates the reference and may
leave the AZR near the reference's kinks.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitplan.exceptions import ParameterError
from gaitplan.model.azr import zmp_distance
from gaitplan.model.params import FootParams, GaitParams
from gaitplan.model.pattern import COMState, GaitBatch, StepPattern

#: Automatic choice of the number of sagittal harmonics N (option ``harmonics=None``):
#: ``N = ceil(HARMONICS_GAIN sqrt(P))`` clipped to [HARMONICS_MIN, HARMONICS_MAX], with
#: ``P = omega T (|Delta| + 2 W / T_ds + [method 2] pi eta b / T_ss) T`` [m], the
#: reference's slope jumps times the period times omega T. The COM error of the
#: sigma-weighted series falls as P / N^2 (the Lanczos factors bend the low harmonics
#: by about (pi j / N)^2 / 6, and about omega T / 4 harmonics pass the LIPM filter);
#: the gain was calibrated so that doubling N changes the COM by less than 1e-4 m
#: (tests/test_natural.py checks it over V 0.1 .. 2 m/s, S 0.05 .. 1 m, z_c 0.3 .. 0.9 m).
HARMONICS_GAIN = 20.0
HARMONICS_MIN = 16
HARMONICS_MAX = 1024

#: Largest per-candidate basis (elements) built at once when phases differ.
_BASIS_ELEMENTS = 4_000_000

#: Candidates whose sample phases t / T agree to this tolerance share one basis (fast path).
_PHASE_TOL = 1e-12


class NaturalZMPPattern(StepPattern):
    """Natural-ZMP pattern: Fourier-series LIPM solution with Lanczos sigma factors.

    Args:
        gait: One gait, or a :class:`~gaitplan.model.pattern.GaitBatch` of K candidates.
        foot: The sole and its AZR (eta a, eta b); shared by the batch.
        lateral_method: 1 (lateral ZMP reference at the sole centre line in single
            support) or 2 (on an arc from the centre to the inner AZR edge).
        harmonics: N, the number of sagittal harmonics of 2 pi / T (the lateral
            series uses the odd harmonics of pi / T up to 2N + 1): an integer for
            every candidate, a sequence of K integers (one per candidate), or None
            (default) for the automatic choice per candidate (see
            ``HARMONICS_GAIN``). Each candidate's series depends only on its own N,
            so a candidate gives the same trajectory alone or in any batch.

    Raises:
        ParameterError: ``lateral_method`` not 1 or 2, or ``harmonics`` not None,
            an integer >= 1 or K such integers.
    """

    name = "natural"

    def __init__(
        self,
        gait: GaitParams | GaitBatch,
        foot: FootParams | None = None,
        *,
        lateral_method: int = 1,
        harmonics: int | Sequence[int] | np.ndarray | None = None,
    ):
        if isinstance(lateral_method, bool) or lateral_method not in (1, 2):
            raise ParameterError("lateral_method", lateral_method, "1 (sole centre) or 2 (arc)")
        self.lateral_method = int(lateral_method)
        self._harmonics_arg = harmonics
        if type(self).name == NaturalZMPPattern.name:
            self.name = f"natural{self.lateral_method}"
        super().__init__(gait, foot)

    @property
    def harmonics(self) -> int | np.ndarray:
        """N used: an int for a single gait, (K,) ints for a batch."""
        n = self._n[:, 0]
        return int(n[0]) if self.single else n.copy()

    # -- StepPattern --------------------------------------------------------
    def _setup(self) -> None:
        g, f = self.gait, self.foot
        period, t_ss, t_ds, omega = g.period, g.t_ss, g.t_ds, g.omega  # (K, 1)
        self._period = period
        self._speed = g.speed
        # Reference slopes [m/s]: single support, and each half double support.
        self._slope_ss = 2 * f.azr_half_length / t_ss
        self._slope_ds = (g.step_length / 2 - f.azr_half_length) / (t_ds / 2)
        delta = self._slope_ss - self._slope_ds  # slope jump of p_ref at -h [m/s]
        self._n = n = self._harmonics_per_candidate(np.abs(delta))  # (K, 1)
        n_max = int(n.max())

        # The trigonometric factors depend on j, k and the phase h / T = (1 - T_ds/T) / 2
        # only, which the batch shares: 1-D arrays over the harmonics.
        frac = (1 - g.dsp_ratio) / 2  # h / T [-]
        uniq, inv = np.unique(n[:, 0], return_inverse=True)

        # Sagittal: r(t) = sum_j B_j sin(w_j t), w_j = 2 pi j / T, j <= N;
        # B_j = 4 Delta sin(w_j h) / (T w_j^2) = Delta T sin(2 pi j h/T) / (pi j)^2.
        j = np.arange(1, n_max + 1, dtype=float)
        b_ref = delta * period * (np.sin(2 * np.pi * j * frac) / (np.pi * j) ** 2)
        sig_s = _lanczos(j, uniq[:, None], uniq[:, None] + 1)[inv]
        w_s = (2 * np.pi / period) * j  # (K, N_max) [rad/s]
        p_c = sig_s * b_ref
        x_c = p_c / (1 + (w_s / omega) ** 2)

        # Lateral: q(t) = sum_k A_k cos(w_k t), w_k = pi k / T, k odd, k <= 2N + 1;
        # A_k = 4 W cos(w_k h) / (T T_ds w_k^2) = 4 W cos(pi k h/T) / (d (pi k)^2), d = T_ds/T,
        # and for the arc -(2 eta b / T) h [sinc((alpha - w_k) h/pi) + sinc((alpha + w_k) h/pi)]
        # with alpha h = pi / 2.
        k = np.arange(1, 2 * n_max + 2, 2, dtype=float)
        a_ref = 4 * g.step_width * np.cos(np.pi * k * frac) / (g.dsp_ratio * (np.pi * k) ** 2)
        if self.lateral_method == 2:
            a_ref = a_ref - 2 * f.azr_half_width * frac * (
                np.sinc(0.5 - k * frac) + np.sinc(0.5 + k * frac)
            )
        sig_q = _lanczos(k, 2 * uniq[:, None] + 1, 2 * uniq[:, None] + 2)[inv]
        w_q = (np.pi / period) * k  # (K, N_max + 1) [rad/s]
        q_c = sig_q * a_ref
        y_c = q_c / (1 + (w_q / omega) ** 2)
        a_ref = np.broadcast_to(a_ref, q_c.shape)

        # Series coefficients per output, on the basis of the phase theta = t / T.
        self._j, self._k = j, k
        self._groups = _harmonic_groups(n[:, 0])
        self._sin_s = np.stack([x_c, -x_c * w_s**2, p_c])  # x, xdd, p   on sin(2 pi j theta)
        self._cos_s = x_c * w_s  # xd on cos(2 pi j theta)
        self._cos_q = np.stack([y_c, -y_c * w_q**2, q_c])  # y, ydd, q on cos(pi k theta)
        self._sin_q = -y_c * w_q  # yd on sin(pi k theta)
        self._ref_coef = (b_ref, a_ref)

    def _harmonics_per_candidate(self, slope_jump: np.ndarray) -> np.ndarray:
        """N for each candidate, (K, 1) ints, from the option or the automatic rule."""
        g, f, arg = self.gait, self.foot, self._harmonics_arg
        if arg is None:
            jumps = slope_jump + 2 * g.step_width / g.t_ds
            if self.lateral_method == 2:
                jumps = jumps + np.pi * f.azr_half_width / g.t_ss
            size = g.omega * g.period * jumps * g.period  # P [m]
            n = np.ceil(HARMONICS_GAIN * np.sqrt(size))
            return np.clip(n, HARMONICS_MIN, HARMONICS_MAX).astype(int)
        values = np.asarray(arg)
        if (
            values.dtype == bool
            or not np.issubdtype(values.dtype, np.integer)
            or values.ndim > 1
            or (values.ndim == 1 and values.shape[0] != len(g))
            or (values < 1).any()
        ):
            raise ParameterError(
                "harmonics", arg, f"None, an integer >= 1 or {len(g)} such integers"
            )
        return np.broadcast_to(values.reshape(-1, 1), (len(g), 1)).astype(int)

    def _ssp_kinks(self) -> np.ndarray:
        return np.zeros((len(self.gait), 0))

    def _evaluate(self, t: np.ndarray, seg: np.ndarray) -> COMState:
        theta = t / self._period  # (K, M), phase in periods of one step
        if np.all(np.abs(theta - theta[:1]) <= _PHASE_TOL):
            theta = theta[:1]  # every candidate samples the same phases: one shared basis
        ang_s = 2 * np.pi * self._j
        ang_q = np.pi * self._k
        groups, lat = self._groups, [(rows, n + 1) for rows, n in self._groups]
        x_s, xdd_s, p_s = _series(self._sin_s, np.sin, ang_s, theta, groups)
        (xd_s,) = _series(self._cos_s[None], np.cos, ang_s, theta, groups)
        y, ydd, q = _series(self._cos_q, np.cos, ang_q, theta, lat)
        (yd,) = _series(self._sin_q[None], np.sin, ang_q, theta, lat)
        vt = self._speed * t
        return COMState(
            x=vt + x_s,
            y=y,
            xd=self._speed + xd_s,
            yd=yd,
            xdd=xdd_s,
            ydd=ydd,
            p=vt + p_s,
            q=q,
        )

    # -- extras -------------------------------------------------------------
    def reference_zmp(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """The piecewise reference (p_ref, q_ref) before smoothing [m].

        Exact, not a series. Times outside [-T/2, T/2] use the walk's
        continuation (shift by S and mirror in y every step). Shapes as in
        :meth:`~gaitplan.model.pattern.StepPattern.state`.
        """
        t_in = np.asarray(t, dtype=float)
        t2 = self._as_batch_times(t_in)
        g, f = self.gait, self.foot
        period, h = self._period, g.t_ss / 2
        steps = np.round(t2 / period)
        tau = t2 - steps * period  # in [-T/2, T/2]
        s_half = g.step_length / 2
        p = np.where(
            tau < -h,
            -s_half + self._slope_ds * (tau + period / 2),
            np.where(tau > h, s_half - self._slope_ds * (period / 2 - tau), self._slope_ss * tau),
        )
        p = p + steps * g.step_length
        w_half = g.step_width / 2
        ramp = w_half * (period / 2 - np.abs(tau)) / (g.t_ds / 2)
        ssp = np.full_like(tau, w_half)
        if self.lateral_method == 2:
            ssp = ssp - f.azr_half_width * np.cos(np.pi * tau / g.t_ss)
        q = np.where(np.abs(tau) > h, ramp, ssp) * np.where(steps % 2 == 0, 1.0, -1.0)
        if self.single:
            return p.reshape(t_in.shape), q.reshape(t_in.shape)
        return p, q

    def reference_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """Fourier coefficients of the references before the sigma factors.

        Returns:
            (B, A): ``B`` (K, N) of ``r(t) = sum_j B_j sin(2 pi j t / T)`` [m] and
            ``A`` (K, N + 1) of ``q_ref(t) = sum_k A_k cos(pi k t / T)``, k = 1, 3 ..
            2N + 1 [m], N the batch's largest (the series of a candidate with a
            smaller N stops earlier; these coefficients go on).
        """
        return self._ref_coef


class Natural1Pattern(NaturalZMPPattern):
    """Natural ZMP, lateral method 1 (sole centre line in single support)."""

    name = "natural1"

    def __init__(
        self,
        gait: GaitParams | GaitBatch,
        foot: FootParams | None = None,
        *,
        harmonics: int | Sequence[int] | np.ndarray | None = None,
    ):
        super().__init__(gait, foot, lateral_method=1, harmonics=harmonics)


class Natural2Pattern(NaturalZMPPattern):
    """Natural ZMP, lateral method 2 (arc from the sole centre to the inner AZR edge)."""

    name = "natural2"

    def __init__(
        self,
        gait: GaitParams | GaitBatch,
        foot: FootParams | None = None,
        *,
        harmonics: int | Sequence[int] | np.ndarray | None = None,
    ):
        super().__init__(gait, foot, lateral_method=2, harmonics=harmonics)


@dataclass(frozen=True)
class AZRExcursion:
    """Where and by how much a pattern's ZMP leaves its allowed region, per candidate.

    Scalars for a single gait, (K,) arrays for a batch. The distance is that of
    :func:`~gaitplan.model.azr.zmp_distance` (the SC constraint): to the support
    sole's AZR in single support, to the hull of both AZRs in double support.

    Attributes:
        worst: Largest signed distance outside the allowed region [m] (<= 0: inside,
            its magnitude the smallest margin).
        time: Time of the worst sample in the step [s].
        phase: DSP_FIRST, SSP or DSP_LAST at that sample.
        p: Forward ZMP there [m] (support-foot frame).
        q: Lateral ZMP there [m].
        fraction: Share of the step's samples that lie outside [-].
    """

    worst: np.ndarray | float
    time: np.ndarray | float
    phase: np.ndarray | int
    p: np.ndarray | float
    q: np.ndarray | float
    fraction: np.ndarray | float


def azr_excursion(pattern: StepPattern, n_samples: int = 400) -> AZRExcursion:
    """Where the ZMP a pattern follows leaves the AZR (or its DSP hull), and by how much.

    A reading of :func:`~gaitplan.model.azr.zmp_distance` on the step sampled by
    :meth:`~gaitplan.model.pattern.StepPattern.sample`; any pattern works, it is meant for
    the natural-ZMP baselines whose smoothed ZMP may cross the AZR edge near the
    reference's kinks.

    Args:
        pattern: The pattern (one gait or a batch).
        n_samples: Uniform samples per step (plus the phase boundaries).
    """
    samples = pattern.sample(n_samples)
    dist = zmp_distance(samples, pattern)
    idx = np.argmax(dist, axis=1)[:, None]

    def at(a: np.ndarray) -> np.ndarray:
        return np.take_along_axis(a, idx, axis=1)[:, 0]

    st = samples.state
    out = (
        at(dist),
        at(samples.t),
        at(samples.phase),
        at(st.p),
        at(st.q),
        (dist > 0).mean(axis=1),
    )
    if pattern.single:
        return AZRExcursion(*(a[0].item() for a in out))
    return AZRExcursion(*out)


def _lanczos(index: np.ndarray, last: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Lanczos factors sinc(index / width) for index <= last, 0 beyond (broadcast)."""
    x = np.pi * index / width
    return np.where(index <= last, np.sin(x) / x, 0.0)


def _harmonic_groups(n: np.ndarray) -> list[tuple[slice | np.ndarray, int]]:
    """Candidates grouped by N rounded up to a power of two: [(rows, largest N), ...].

    A candidate's coefficients vanish beyond its own N, so each group's series can
    stop at the group's largest N: the batch does not pay the largest N of all.
    """
    n_max = int(n.max())
    bins = np.ceil(np.log2(n)).astype(int)
    if (bins == bins[0]).all():
        return [(slice(None), n_max)]
    return [(np.flatnonzero(bins == b), int(n[bins == b].max())) for b in np.unique(bins)]


def _series(
    coef: np.ndarray,
    trig: np.ufunc,
    angle: np.ndarray,
    theta: np.ndarray,
    groups: list[tuple[slice | np.ndarray, int]],
) -> np.ndarray:
    """Sum ``coef[..., n] trig(angle[n] theta)`` over n for stacked coefficient sets.

    Args:
        coef: (S, K, H) coefficients, S signals sharing one basis.
        trig: ``np.sin`` or ``np.cos``.
        angle: (H,) basis angles per unit phase [rad].
        theta: (K, M) phases t / T, or (1, M) when every candidate samples the same
            phases (the grid of :meth:`~gaitplan.model.pattern.StepPattern.sample` does,
            as the DSP ratio is shared by a batch).
        groups: Candidate rows and how many terms they need (see
            :func:`_harmonic_groups`).

    Returns:
        (S, K, M). A shared (1, M) phase row builds one (M, H) basis and each group
        of candidates is one matrix product; otherwise each candidate gets its own
        basis, built for a few candidates at a time.
    """
    n_sig, k, _ = coef.shape
    n_t = theta.shape[1]
    out = np.empty((n_sig, k, n_t))
    if theta.shape[0] == 1:
        basis = trig(theta[0][:, None] * angle)  # (M, H)
        for rows, h in groups:
            c = coef[:, rows, :h]
            # One 2-D GEMM per group: numpy's stacked matmul can miss BLAS for some layouts.
            prod = c.reshape(-1, h) @ basis[:, :h].T
            out[:, rows] = prod.reshape(n_sig, c.shape[1], n_t)
        return out
    for rows, h in groups:
        idx = np.arange(k)[rows]
        chunk = max(1, _BASIS_ELEMENTS // (n_t * h))  # bound the (chunk, M, H) basis
        for start in range(0, idx.size, chunk):
            r = idx[start : start + chunk]
            basis = trig(theta[r, :, None] * angle[:h])
            out[:, r] = np.einsum("skh,kmh->skm", coef[:, r, :h], basis)
    return out
