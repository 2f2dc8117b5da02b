"""The optimisation over step length S and COM height z_c (docs/model.md, "Optimisation").

For one speed V: minimise the mechanical specific resistance J(S, z_c) subject
to the problem's constraints (by default GC, SC, FFL and YML), within bounds
on S and z_c.

Method:
1. A coarse grid over the bounds finds the basin and gives the feasibility/MSR
   map (the paper's Fig. 5). All grid points are scored in batched calls. Under
   the physical model (or where the joint ranges leave no grid point feasible)
   rows of candidates just under the reach join them: the feasible region is
   then a thin band there, which the grid's rows miss.
2. From the best feasible of these, a pattern search (a 16-point stencil,
   1 mm halved down to 1 um) moves to the best feasible neighbour until none
   is better; where the optimum lies on the reach (the pruning constraints,
   GC, found from the pattern alone: no inverse kinematics), a 1-D search
   follows the reach boundary, and the pattern search polishes again.

Which constraints bind at the optimum is decided by probing: a constraint (or
a bound) binds when a small move that would lower J is stopped by it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from gaitplan.exceptions import ParameterError
from gaitplan.scoring.problem import Problem, Scores
from gaitplan.search.results import Bounds, FeasibilityMap, Optimum


def default_bounds(problem: Problem) -> Bounds:
    """The search box for ``problem``'s robot.

    The paper's box, S in [0.05, 1.2] m and z_c in [0.35, 0.85] m, when the robot
    stands in about the same range of COM heights as the paper's (its highest
    reachable z_c within 5 cm of 0.85 m, its lowest below 0.45 m: the paper's
    robot, whose knee folds to 150 degrees, stands from 0.41 m, and GC cuts the
    box's corner below); otherwise the same box relative to the robot: z_c from
    17 % of its standing range up to 6 mm above its reach, S up to twice its leg
    length.

    Raises:
        ParameterError: the legs can stand at no z_c (naming the leg margin).
    """
    paper = Bounds()
    problem.check_can_stand()
    lo, hi = problem.com_height_range()
    if abs(hi - paper.com_height[1]) < 0.05 and lo < paper.com_height[0] + 0.1:
        return paper
    leg = min(leg.length for leg in problem.robot.legs.values())
    return Bounds(
        step_length=(paper.step_length[0], 2.0 * leg),
        com_height=(lo + 0.17 * (hi - lo), hi + 0.006),
    )


class _Objective:
    """Counts and batches calls to the problem's scorer at one speed, and memoises what
    the searches read of them.

    :meth:`msr` (J where feasible, else inf: all the pattern search and the walk along the
    reach need, from :meth:`Problem.feasible_msr`, which may end an infeasible candidate's
    pass early) scores a candidate once: the pattern search's stencils overlap (a move's
    opposite neighbour is the point it came from, and others coincide to the bit), and a
    candidate's scores do not depend on the batch it is scored in. ``n`` counts the
    candidates actually scored.
    """

    #: Candidates remembered before the memo starts afresh.
    MEMO_SIZE = 8192

    def __init__(self, problem: Problem, speed: float):
        self.problem = problem
        self.speed = speed
        self.n = 0
        self._msr: dict[tuple[float, float], float] = {}

    def score(self, S: np.ndarray, z: np.ndarray) -> Scores:
        """The problem's scores of every candidate (not memoised), remembering their J."""
        self.n += len(S)
        s = self.problem.score(self.speed, S, z)
        if len(self._msr) + len(S) > self.MEMO_SIZE:
            self._msr.clear()
        keys = zip(s.step_length.tolist(), s.com_height.tolist(), strict=True)
        self._msr.update(zip(keys, s.feasible_msr().tolist(), strict=True))
        return s

    def msr(self, S: np.ndarray, z: np.ndarray) -> np.ndarray:
        """J of each candidate where it is feasible, inf elsewhere; each scored once."""
        S, z = np.asarray(S, dtype=float).tolist(), np.asarray(z, dtype=float).tolist()
        keys = list(zip(S, z, strict=True))
        new = [k for k in dict.fromkeys(keys) if k not in self._msr]
        if new and len(self._msr) + len(new) > self.MEMO_SIZE:
            self._msr.clear()
            new = list(dict.fromkeys(keys))
        if new:
            self.n += len(new)
            m = self.problem.feasible_msr(
                self.speed, np.array([k[0] for k in new]), np.array([k[1] for k in new])
            )
            self._msr.update(zip(new, m.tolist(), strict=True))
        return np.array([self._msr[k] for k in keys])


def feasibility_map(
    problem: Problem,
    speed: float,
    step_lengths: Sequence[float],
    com_heights: Sequence[float],
    batch: int = 256,
) -> FeasibilityMap:
    """Score every (S, z_c) of a grid at one speed."""
    S_axis = np.asarray(step_lengths, dtype=float)
    z_axis = np.asarray(com_heights, dtype=float)
    zz, ss = np.meshgrid(z_axis, S_axis, indexing="ij")
    S_flat, z_flat = ss.ravel(), zz.ravel()
    parts = [
        problem.score(speed, S_flat[i : i + batch], z_flat[i : i + batch])
        for i in range(0, len(S_flat), batch)
    ]
    scores = Scores.concatenate(parts)
    shape = zz.shape
    return FeasibilityMap(
        speed=float(speed),
        step_length=S_axis,
        com_height=z_axis,
        msr=scores.msr.reshape(shape),
        feasible=scores.feasible.reshape(shape),
        ok={n: v.reshape(shape) for n, v in scores.ok.items()},
        constraints=problem.constraints,
    )


def optimize(
    problem: Problem,
    speed: float,
    bounds: Bounds | None = None,
    grid_shape: tuple[int, int] = (24, 16),
    starts: int = 1,
    keep_result: bool = True,
) -> Optimum:
    """The feasible minimum of J over (S, z_c) at one speed.

    Args:
        problem: The robot, pattern and model options
            (:class:`~gaitplan.scoring.problem.Problem`).
        speed: V [m/s].
        bounds: Search box (default :func:`default_bounds`: for the paper's robot
            S in [0.05, 1.2] m, z_c in [0.35, 0.85] m).
        grid_shape: Coarse grid points (n_S, n_z) for the basin and the map.
        starts: How many of the best grid points the pattern search starts from.
        keep_result: Evaluate the optimum once more with its full trajectories.

    Returns:
        The optimum; an infeasible result (not an exception) when nothing is feasible.
    """
    if not (math.isfinite(speed) and speed > 0):
        raise ParameterError("speed", speed, "> 0")
    bounds = bounds or default_bounds(problem)
    (s_lo, s_hi), (z_lo, z_hi) = bounds.step_length, bounds.com_height
    obj = _Objective(problem, speed)
    reach = _Reach(obj, bounds)
    grid = feasibility_map(
        problem,
        speed,
        np.linspace(s_lo, s_hi, grid_shape[0]),
        np.linspace(z_lo, z_hi, grid_shape[1]),
    )
    obj.n += grid.msr.size
    cand = np.where(grid.feasible, grid.msr, np.inf)
    ss, zz = np.meshgrid(grid.step_length, grid.com_height)
    starts_S, starts_z, starts_m = ss.ravel(), zz.ravel(), cand.ravel()
    ranges_cut = "joint_position" in problem.constraint_names and not np.isfinite(cand).any()
    if problem.physical or ranges_cut:
        # Under the physical model (straight legs carry the weight with the least current),
        # or where the URDF's joint ranges leave no grid point feasible (an ankle that cannot
        # dorsiflex far keeps the knees nearly straight), the feasible region can be a thin
        # band under the reach, which the grid's rows miss: candidates on rows closer and
        # closer to the highest reachable z_c, each row from S_min to its S_max.
        band_z = reach.z_top - (z_hi - z_lo) * np.geomspace(0.002, 0.1, 16)
        band_z = band_z[band_z > z_lo]
        frac = np.linspace(0.0, 1.0, 12)
        bz = np.repeat(band_z, frac.size)
        bS = s_lo + np.tile(frac, band_z.size) * (reach.s_max_at(bz) - s_lo)
        bS = np.maximum(bS, s_lo)
        starts_S = np.concatenate([starts_S, bS])
        starts_z = np.concatenate([starts_z, bz])
        starts_m = np.concatenate([starts_m, obj.msr(bS, bz)])
    if not np.isfinite(starts_m).any():
        return Optimum(
            speed=float(speed),
            feasible=False,
            step_length=math.nan,
            com_height=math.nan,
            msr=math.nan,
            binding=(),
            grid=grid,
            message="no feasible (S, z_c) on the grid within the bounds",
            n_evaluations=obj.n,
        )
    order = np.argsort(starts_m)[: max(1, int(starts))]
    best: tuple[float, float, float] | None = None
    for i in order:
        if not np.isfinite(starts_m[i]):
            continue
        x0 = (float(starts_S[i]), float(starts_z[i]))
        x = _polish(obj, x0, bounds)
        if obj.problem.reach_margin(speed, np.array([x[0]]), np.array([x[1]]))[0] < 1e-3:
            x = _polish(obj, _follow_reach(obj, x, bounds, reach), bounds, h0=1e-4)
        m = _feasible_msr(obj, *x)
        if math.isfinite(m) and (best is None or m < best[2]):
            best = (x[0], x[1], m)
    assert best is not None  # the grid point itself is feasible
    S_opt, z_opt, msr_opt = best
    binding = _binding(obj, S_opt, z_opt, msr_opt, bounds)
    result = problem.evaluate(speed, S_opt, z_opt) if keep_result else None
    return Optimum(
        speed=float(speed),
        feasible=True,
        step_length=float(S_opt),
        com_height=float(z_opt),
        msr=float(msr_opt),
        binding=binding,
        grid=grid,
        result=result,
        n_evaluations=obj.n,
    )


def _feasible_msr(obj: _Objective, S: float, z: float) -> float:
    return float(obj.msr(np.array([S]), np.array([z]))[0])


def _last_reaching(margin, lo: np.ndarray, hi: np.ndarray, tol: float, n: int = 17):
    """Batched root bracketing of rows of a margin: the largest x in [lo, hi] with
    margin >= 0, to ``tol``.

    ``margin(x, rows)`` takes an (r, m) array of the rows ``rows``. One pass of ``n``
    points brackets each row's root after the last sample with margin >= 0 (so a margin
    that also fails at the low end, as GC below the lowest z_c the knee's range allows,
    still gives its upper edge); the Illinois variant of false position (one margin per
    row and iteration, the bracket's ends kept: ``lo`` always reaches) then shrinks the
    bracket below ``tol``. Returns (x, reached): x per row (lo where nothing in the row
    reaches, then reached is False).
    """
    frac = np.linspace(0.0, 1.0, n)
    rows = np.arange(lo.size)
    x = lo[:, None] + frac[None, :] * (hi - lo)[:, None]
    m = margin(x, rows)
    ok = m >= 0
    reached = ok.any(axis=1)
    last = n - 1 - np.argmax(ok[:, ::-1], axis=1)  # the last sample that reaches
    after = np.clip(last + 1, 0, n - 1)
    a, fa = x[rows, last], m[rows, last]  # reaches (where reached)
    b, fb = x[rows, after], m[rows, after]  # does not (where open: last < n - 1)
    open_ = reached & (last < n - 1)
    side = np.zeros(lo.size, dtype=int)  # the end moved last: +1 a, -1 b
    for _ in range(60):
        open_ &= (b - a) > tol
        if not open_.any():
            break
        idx = np.flatnonzero(open_)
        ai, bi, fai, fbi = a[idx], b[idx], fa[idx], fb[idx]
        with np.errstate(invalid="ignore", divide="ignore"):
            xi = (ai * fbi - bi * fai) / (fbi - fai)
        # bisect where false position is undefined or stalls at an end
        bad = ~np.isfinite(xi) | (xi <= ai) | (xi >= bi)
        xi = np.where(bad, 0.5 * (ai + bi), xi)
        fx = margin(xi[:, None], idx)[:, 0]
        good = fx >= 0
        i_a, i_b = idx[good], idx[~good]
        a[i_a], fa[i_a] = xi[good], fx[good]
        b[i_b], fb[i_b] = xi[~good], fx[~good]
        # Illinois: an end kept twice in a row has its margin halved
        fb[i_a[side[i_a] == 1]] *= 0.5
        fa[i_b[side[i_b] == -1]] *= 0.5
        side[i_a], side[i_b] = 1, -1
    return np.where(reached, a, lo), reached


class _Reach:
    """Where the legs reach (the pruning constraints, GC), from the pattern alone (no IK).

    ``z_top`` is the largest z_c at which the shortest step S_min reaches, and
    ``s_max(z)`` the largest S that reaches at z_c <= z_top: both by batched root
    bracketing (:func:`_last_reaching`), s_max on a grid of z_c and interpolated (the
    reach is smooth).
    """

    def __init__(self, obj: _Objective, bounds: Bounds, n_z: int = 25):
        (s_lo, s_hi), (z_lo, z_hi) = bounds.step_length, bounds.com_height
        gm = obj.problem.reach_margin
        V = obj.speed

        def z_margin(z, _rows):
            return gm(V, np.full(z.size, s_lo), z.ravel()).reshape(z.shape)

        top, _ = _last_reaching(z_margin, np.array([z_lo]), np.array([z_hi]), tol=1e-9)
        self.z_top = float(top[0]) - 1e-9
        self.z = np.linspace(z_lo, self.z_top, n_z)

        def s_margin(S, rows):
            zz = np.broadcast_to(self.z[rows, None], S.shape)
            return gm(V, S.ravel(), zz.ravel()).reshape(S.shape)

        # S_max to 1e-7 m at the rows; between them the interpolation, a hair inside
        lo, hi = np.full(n_z, s_lo), np.full(n_z, s_hi)
        self.s_max, _ = _last_reaching(s_margin, lo, hi, tol=1e-7)

    def s_max_at(self, z: np.ndarray) -> np.ndarray:
        """S_max at z_c <= z_top, a hair inside the reach.

        The reach is close to a circle, S_max^2 + (z_c - c)^2 = R^2, so S_max^2 is
        nearly linear in z_c and is what gets interpolated.
        """
        z = np.minimum(z, self.z_top)
        return np.sqrt(np.interp(z, self.z, self.s_max**2)) - 2e-5

    def exact_s_max(self, obj: _Objective, z: np.ndarray, bounds: Bounds) -> np.ndarray:
        """S_max at each z_c (<= z_top) to 1e-8 m, by batched root bracketing near the estimate.

        The bracket is the interpolated S_max +- 5 mm; a z_c where even its lower end
        does not reach gets S_lo.
        """
        s_lo, s_hi = bounds.step_length
        z = np.asarray(z, dtype=float)
        guess = self.s_max_at(z)

        def margin(S, rows):
            zz = np.broadcast_to(z[rows, None], S.shape)
            return obj.problem.reach_margin(obj.speed, S.ravel(), zz.ravel()).reshape(S.shape)

        lo = np.clip(guess - 5e-3, s_lo, s_hi)
        hi = np.clip(guess + 5e-3, s_lo, s_hi)
        s, ok = _last_reaching(margin, lo, hi, tol=1e-8)
        return np.where(ok, s, s_lo)


def _follow_reach(
    obj: _Objective, x: tuple[float, float], bounds: Bounds, reach: _Reach
) -> tuple[float, float]:
    """A batched 1-D search along the GC boundary S = S_max(z_c) near ``x``.

    Where the optimum lies on the reach, J falls steeply towards it and a
    pattern search stalls on the curved boundary; following the boundary itself
    in z_c (with S_max found exactly at each z_c) does not.
    """
    (s_lo, s_hi), z_lo = bounds.step_length, bounds.com_height[0]
    best, m_best = x, _feasible_msr(obj, *x)
    for half in (1e-2, 1e-3, 1e-4, 1e-5):
        z = np.clip(best[1] + np.linspace(-half, half, 21), z_lo, reach.z_top)
        # sorted: drop the repeats the clip made (np.unique would import numpy.ma, about
        # 40 ms in each worker's first job)
        z = z[np.r_[True, z[1:] != z[:-1]]]
        S = np.clip(reach.exact_s_max(obj, z, bounds) - 1e-7, s_lo, s_hi)
        m = obj.msr(S, z)
        i = int(np.argmin(m))
        if m[i] < m_best:
            best, m_best = (float(S[i]), float(z[i])), float(m[i])
    return best


_STENCIL = np.array(
    [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1),
     (2, 1), (2, -1), (-2, 1), (-2, -1), (1, 2), (1, -2), (-1, 2), (-1, -2)],
    dtype=float,
)  # fmt: skip


def _polish(
    obj: _Objective, x: tuple[float, float], bounds: Bounds, h0: float = 1e-3, h_min: float = 1e-6
) -> tuple[float, float]:
    """Pattern search: move to the best feasible stencil neighbour until none is better."""
    (s_lo, s_hi), (z_lo, z_hi) = bounds.step_length, bounds.com_height
    best = np.asarray(x, dtype=float)
    m_best = _feasible_msr(obj, *best)
    h = h0
    for _ in range(200):
        pts = best + h * _STENCIL
        pts[:, 0] = np.clip(pts[:, 0], s_lo, s_hi)
        pts[:, 1] = np.clip(pts[:, 1], z_lo, z_hi)
        m = obj.msr(pts[:, 0], pts[:, 1])
        i = int(np.argmin(m))
        if m[i] < m_best:
            best, m_best = pts[i], float(m[i])
        elif h > h_min:
            h /= 2
        else:
            break
    return float(best[0]), float(best[1])


def _binding(
    obj: _Objective, S: float, z: float, msr: float, bounds: Bounds, h: float = 5e-4
) -> tuple[str, ...]:
    """Constraints and bounds that stop a small move that would lower J."""
    (s_lo, s_hi), (z_lo, z_hi) = bounds.step_length, bounds.com_height
    pts = np.array([S, z]) + h * _STENCIL[:8]
    names: set[str] = set()
    out_lo_s, out_hi_s = pts[:, 0] < s_lo, pts[:, 0] > s_hi
    out_lo_z, out_hi_z = pts[:, 1] < z_lo, pts[:, 1] > z_hi
    # Beyond a bound too (the box is not physics), but never at S or z_c <= 0.
    s = obj.score(np.maximum(pts[:, 0], 1e-6), np.maximum(pts[:, 1], 1e-6))
    for i in range(len(pts)):
        blocked = []
        if out_lo_s[i]:
            blocked.append("S_lower")
        if out_hi_s[i]:
            blocked.append("S_upper")
        if out_lo_z[i]:
            blocked.append("z_c_lower")
        if out_hi_z[i]:
            blocked.append("z_c_upper")
        blocked += [n for n, ok in s.ok.items() if not ok[i]]
        if not blocked:
            continue
        m = s.msr[i]
        # A blocked move binds if J would have been lower there (or is unknown
        # because the legs cannot reach, which only happens past GC).
        if (not math.isfinite(m)) or m < msr:
            names.update(blocked)
    order = [*s.ok, *_BOUND_NAMES]
    return tuple(sorted(names, key=order.index))


#: How the bounds of the search box appear in the binding report.
_BOUND_NAMES = ("S_lower", "S_upper", "z_c_lower", "z_c_upper")
