"""Per-design summary of a sweep: top feasible speed, relative cost, the Pareto front.

A *design* here is one design point with one eta. Its

* **top speed** is the largest swept speed at which it has a feasible gait;
* **cost** is its mean, over the swept speeds at which it walks, of its MSR*
  divided by the lowest MSR* any design reaches at that speed (1 = the
  cheapest design at every speed it walks). Normalising per speed compares
  designs that walk at different speeds fairly (MSR* itself varies with V).

A design is on the **Pareto front** when no other design is at least as
fast (top speed) and at least as cheap (cost), and better in one of them.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitplan.sweeps.design import Design


@dataclass(frozen=True)
class DesignSummary:
    """One design's results across the swept speeds.

    Attributes:
        point: Its varied values (in the design file's order).
        eta: ZMP allowance factor [-].
        label: Short name for tables and plots ("n=80, l_thigh=0.3").
        speeds: The swept speeds [m/s], ascending.
        msr: MSR* at each speed [-] (NaN where infeasible).
        top_speed: Largest feasible swept speed [m/s] (NaN: none feasible).
        cost: Relative cost (see the module docstring; NaN: none feasible).
        pareto: On the cost-vs-top-speed Pareto front.
    """

    point: tuple
    eta: float
    label: str
    speeds: np.ndarray
    msr: np.ndarray
    top_speed: float
    cost: float
    pareto: bool


def _labels(design: Design) -> list[str]:
    """Column names for labels: each path's last part, or the whole path where they clash."""
    short = [p.name.split(".")[-1] for p in design.paths]
    return [s if short.count(s) == 1 else p.name for s, p in zip(short, design.paths, strict=True)]


def _label(names: Sequence[str], point: tuple, eta: float, with_eta: bool) -> str:
    parts = [
        f"{n}={v:g}" if isinstance(v, float) else f"{n}={v}"
        for n, v in zip(names, point, strict=True)
    ]
    if with_eta:
        parts.append(f"eta={eta:g}")
    return ", ".join(parts) or "design"


def pareto_front(top_speed: np.ndarray, cost: np.ndarray) -> np.ndarray:
    """Mask of the points not dominated (higher top speed and lower cost are better; NaN never)."""
    ok = np.isfinite(top_speed) & np.isfinite(cost)
    front = np.zeros(len(cost), dtype=bool)
    for i in np.flatnonzero(ok):
        better_or_equal = ok & (top_speed >= top_speed[i]) & (cost <= cost[i])
        strictly = (top_speed > top_speed[i]) | (cost < cost[i])
        front[i] = not np.any(better_or_equal & strictly)
    return front


def summarize(design: Design, rows: Sequence[dict]) -> list[DesignSummary]:
    """One :class:`DesignSummary` per design point and eta, in grid order."""
    names = [p.name for p in design.paths]
    speeds = np.array(sorted(design.speeds))
    groups: dict[tuple, np.ndarray] = {}
    for r in rows:
        key = (tuple(r[n] for n in names), r["eta"])
        msr = groups.setdefault(key, np.full(len(speeds), np.nan))
        if r["feasible"]:
            msr[int(np.searchsorted(speeds, r["speed"]))] = r["msr"]
    if not groups:
        return []
    keys = list(groups)
    table = np.array([groups[k] for k in keys])
    with warnings.catch_warnings():  # all-NaN speeds and designs give NaN, as meant
        warnings.simplefilter("ignore", RuntimeWarning)
        best = np.nanmin(table, axis=0)
        cost = np.nanmean(table / best, axis=1)
    top = np.array(
        [speeds[np.isfinite(m)].max() if np.isfinite(m).any() else math.nan for m in table]
    )
    front = pareto_front(top, cost)
    labels = _labels(design)
    with_eta = len(design.etas) > 1
    return [
        DesignSummary(
            point=point,
            eta=float(eta),
            label=_label(labels, point, eta, with_eta),
            speeds=speeds,
            msr=table[i],
            top_speed=float(top[i]),
            cost=float(cost[i]),
            pareto=bool(front[i]),
        )
        for i, (point, eta) in enumerate(keys)
    ]


def ranked(summaries: Sequence[DesignSummary]) -> list[DesignSummary]:
    """Designs by cost (cheapest first), those that never walk last."""
    return sorted(summaries, key=lambda s: (not math.isfinite(s.cost), s.cost, -s.top_speed))


def format_summary(summaries: Sequence[DesignSummary], limit: int = 10) -> str:
    """The cheapest ``limit`` designs and every Pareto one as a fixed-width table."""
    order = ranked(summaries)
    shown = [s for i, s in enumerate(order) if i < limit or s.pareto]
    width = max([len("design"), *(len(s.label) for s in shown)])
    head = f"{'design':<{width}}  {'top V [m/s]':>11}  {'cost':>6}  {'min MSR*':>8}  Pareto"
    lines = [head, "-" * len(head)]
    for s in shown:
        if not math.isfinite(s.cost):
            lines.append(f"{s.label:<{width}}  {'-':>11}  {'-':>6}  {'-':>8}  (never feasible)")
            continue
        lines.append(
            f"{s.label:<{width}}  {s.top_speed:11.2f}  {s.cost:6.3f}  "
            f"{np.nanmin(s.msr):8.4f}  {'yes' if s.pareto else ''}"
        )
    hidden = len(order) - len(shown)
    if hidden:
        lines.append(f"... and {hidden} more designs (all in sweep.csv)")
    lines.append(
        "cost: mean over the speeds it walks of MSR* / the best design's MSR* at that speed"
    )
    return "\n".join(lines)
