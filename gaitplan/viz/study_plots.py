"""PNG plots of the paper's Figs. 7 and 8 (Figs. 5 and 6 use :mod:`gaitplan.viz.plots`).

matplotlib is imported inside each function with the non-interactive Agg
backend, as in :mod:`gaitplan.viz.plots`.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from gaitplan.studies.records import Fig7Study, Fig8Study
from gaitplan.viz.plots import _pyplot, _save


def plot_eta(study: Fig7Study, path: str | os.PathLike[str], title: str = "") -> Path:
    """Minimum MSR, S* and z_c* against the ZMP allowance eta at one speed (Fig. 7).

    The eta = 0 optimum with SC relaxed (a point AZR) is drawn as an open square.
    """
    plt = _pyplot()
    eta = np.array([o.eta for o in study.optima])
    fig, axes = plt.subplots(3, 1, figsize=(6, 8), sharex=True)
    for ax, key, label in zip(
        axes,
        ("msr", "step_length", "com_height"),
        ("min MSR J* [-]", "optimal S* [m]", "optimal z_c* [m]"),
        strict=True,
    ):
        ax.plot(100 * eta, [getattr(o, key) for o in study.optima], "o-", ms=4, label="SC")
        z = study.zero_relaxed
        if z is not None and z.feasible:
            ax.plot(0.0, getattr(z, key), "s", mfc="none", ms=8, label="eta 0, SC relaxed")
            ax.legend(fontsize=7)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("ZMP allowance eta [%] (0: fixed ZMP)")
    fig.suptitle(title or f"Optimum against eta at V = {study.speed:.2f} m/s (cf. paper Fig. 7)")
    fig.tight_layout()
    out = _save(fig, path)
    plt.close(fig)
    return out


def plot_methods(study: Fig8Study, path: str | os.PathLike[str], title: str = "") -> Path:
    """Minimum MSR against V for the proposed pattern and both baselines (Fig. 8).

    Solid lines: SC enforced for every method; dashed: SC relaxed for the baselines.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    v = [o.speed for o in study.proposed]
    ax.plot(v, [o.msr for o in study.proposed], "o-", color="k", label="proposed")
    colours = {"natural1": "tab:blue", "natural2": "tab:orange"}
    for (m, variant), opts in study.baselines.items():
        relaxed = variant == "sc_relaxed"
        ax.plot(
            [o.speed for o in opts],
            [o.msr for o in opts],
            "s--" if relaxed else "s-",
            color=colours.get(m),
            alpha=0.6 if relaxed else 1.0,
            ms=4,
            label=f"{m.replace('natural', 'method ')}" + (" (SC relaxed)" if relaxed else ""),
        )
    ax.set_xlabel("mean forward speed V [m/s]")
    ax.set_ylabel("min MSR J* [-]")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.suptitle(title or "Proposed vs natural-ZMP baselines (cf. paper Fig. 8)")
    fig.tight_layout()
    out = _save(fig, path)
    plt.close(fig)
    return out
