"""PNG plots of a design sweep (:mod:`gaitplan.sweeps`).

* ``sweep_msr_vs_speed.png``: MSR* against V, one line per design, the
  cheapest few highlighted and named;
* ``sweep_top_speed.png``: each design's top feasible speed;
* ``sweep_pareto.png``: relative cost against top speed, the Pareto front
  drawn and its designs named.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from gaitplan.sweeps.summary import DesignSummary, ranked
from gaitplan.viz.plots import _pyplot, _save

#: How many of the cheapest designs the MSR plot highlights.
HIGHLIGHT = 5
#: Above this many designs the top-speed plot draws a ranked curve, not labelled bars.
MAX_BARS = 30


def plot_msr_vs_speed(
    summaries: Sequence[DesignSummary], path: str | os.PathLike[str], highlight: int = HIGHLIGHT
) -> Path:
    """MSR* against V per design; the ``highlight`` cheapest in colour with their names."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    best = {id(s) for s in ranked(summaries)[:highlight] if math.isfinite(s.cost)}
    for s in summaries:
        if id(s) not in best:
            ax.plot(s.speeds, s.msr, "-", color="0.75", lw=0.8, zorder=1)
    for s in ranked(summaries)[:highlight]:
        if id(s) in best:
            ax.plot(s.speeds, s.msr, "o-", ms=4, lw=1.8, label=f"{s.label} (cost {s.cost:.3f})")
    ax.set_xlabel("mean forward speed V [m/s]")
    ax.set_ylabel("min MSR J* [-]")
    ax.set_title(f"MSR* against speed, {len(summaries)} designs (cheapest {len(best)} named)")
    ax.grid(alpha=0.3)
    if best:
        ax.legend(fontsize=8)
    fig.tight_layout()
    out = _save(fig, path)
    plt.close(fig)
    return out


def plot_top_speed(summaries: Sequence[DesignSummary], path: str | os.PathLike[str]) -> Path:
    """Top feasible speed per design (labelled bars, or a ranked curve for many designs)."""
    plt = _pyplot()
    order = sorted(  # fastest first, the cheaper of equally fast ones first
        summaries,
        key=lambda s: (-np.nan_to_num(s.top_speed, nan=-1.0), np.nan_to_num(s.cost, nan=np.inf)),
    )
    top = np.array([s.top_speed for s in order])
    if len(order) <= MAX_BARS:
        fig, ax = plt.subplots(figsize=(7, 1.5 + 0.3 * len(order)))
        y = np.arange(len(order))
        ax.barh(y, np.nan_to_num(top), color=["C0" if s.pareto else "C7" for s in order])
        ax.set_yticks(y, [s.label for s in order], fontsize=8)
        ax.invert_yaxis()
        for yi, t in zip(y, top, strict=True):
            if not math.isfinite(t):
                ax.text(0, yi, " never feasible", va="center", fontsize=8)
        ax.set_xlabel("top feasible speed [m/s] (blue: on the Pareto front)")
    else:
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.step(np.arange(1, len(order) + 1), top, where="mid")
        ax.set_xlabel("design rank")
        ax.set_ylabel("top feasible speed [m/s]")
    ax.set_title("Top feasible speed of each design (of the swept speeds)")
    ax.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    out = _save(fig, path)
    plt.close(fig)
    return out


def plot_pareto(summaries: Sequence[DesignSummary], path: str | os.PathLike[str]) -> Path:
    """Relative cost against top speed; the Pareto front as a line with its designs named."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    ok = [s for s in summaries if math.isfinite(s.cost)]
    ax.scatter([s.top_speed for s in ok], [s.cost for s in ok], s=14, c="0.6", label="designs")
    front = sorted((s for s in ok if s.pareto), key=lambda s: s.top_speed)
    if front:
        ax.plot(
            [s.top_speed for s in front],
            [s.cost for s in front],
            "o-",
            color="C3",
            label="Pareto front",
        )
        for s in front:
            ax.annotate(
                s.label, (s.top_speed, s.cost), xytext=(4, 4), textcoords="offset points",
                fontsize=8,
            )  # fmt: skip
    ax.set_xlabel("top feasible speed [m/s]")
    ax.set_ylabel("relative cost [-] (1 = cheapest at every speed it walks)")
    ax.set_title("Cost against top speed")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out = _save(fig, path)
    plt.close(fig)
    return out


def plot_sweep_summary(
    summaries: Sequence[DesignSummary], folder: str | os.PathLike[str]
) -> list[Path]:
    """The three plots into ``folder``."""
    folder = Path(folder)
    return [
        plot_msr_vs_speed(summaries, folder / "sweep_msr_vs_speed.png"),
        plot_top_speed(summaries, folder / "sweep_top_speed.png"),
        plot_pareto(summaries, folder / "sweep_pareto.png"),
    ]
