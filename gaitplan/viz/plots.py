"""PNG plots of the optimisation results (the paper's Figs. 5 and 6).

matplotlib is imported inside each function with the non-interactive Agg
backend, so importing gaitplan never needs a display.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from gaitplan.search.results import FeasibilityMap, Optimum

#: Colours of the constraints that set none, by their position in the map.
_PALETTE = ("#b2abd2", "#a6dba0", "#fdb863", "#e7d4e8", "#fb9a99", "#ffff99", "#80cdc1", "#bf812d")


def cut_styles(grid: FeasibilityMap) -> list[tuple[str, str]]:
    """(legend label, colour) of each constraint of ``grid``, in the order of ``grid.ok``.

    The label is "cut by <name> (<symbol>)"; the colour is the constraint's own, else a
    palette colour by position. A map without its constraints (rebuilt from its data)
    takes the symbols and colours of the default constraints of the same names.
    """
    from gaitplan.scoring.constraints import DEFAULT_CONSTRAINTS, LIMIT_CONSTRAINTS

    known = {c.name: c for c in DEFAULT_CONSTRAINTS}
    known.update({name: cls() for name, cls in LIMIT_CONSTRAINTS.items()})
    known.update({c.name: c for c in grid.constraints})
    found = [known.get(name) for name in grid.ok]
    # Palette colours go to the constraints without their own, skipping those taken, so
    # that no two cuts of one map share a colour.
    taken = {c.colour for c in found if c is not None and c.colour}
    free = [p for p in _PALETTE if p not in taken] or list(_PALETTE)
    styles, j = [], 0
    for name, c in zip(grid.ok, found, strict=True):
        label = f"cut by {c.label}" if c is not None else f"cut by {name}"
        if c is not None and c.colour:
            colour = c.colour
        else:
            colour, j = free[j % len(free)], j + 1
        styles.append((label, colour))
    return styles


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def import_for_drawing() -> None:
    """Import matplotlib (Agg) in a process that only draws figures, without the help texts
    of its artists' ``set`` methods.

    matplotlib builds each Artist subclass's ``set`` docstring at import, from every
    setter's docstring (``matplotlib.artist.kwdoc``): about 0.3 s of the 1 s its pyplot
    takes to import here, for text that only ``help()`` shows. A process of gaitplan's
    own that draws and ends (the main job's plot process) skips it; the figures are the
    same to the pixel (tests/test_figures.py). Nothing is changed where matplotlib is
    already imported, nor in a user's process (the plotting functions import it plainly).
    """
    import sys

    if "matplotlib" not in sys.modules:
        import matplotlib.artist

        matplotlib.artist.kwdoc = lambda artist: ""
    _pyplot()


def _save(fig, path: str | os.PathLike[str]) -> Path:
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp.png")
    # zlib level 1: 13 % larger files than the default 6, and the save about 20 % faster
    # (the encoding was a sixth of drawing Fig. 6).
    fig.savefig(tmp, dpi=120, pil_kwargs={"compress_level": 1})
    os.replace(tmp, path)
    return path


def plot_sweep(
    optima: Sequence[Optimum], path: str | os.PathLike[str], title: str = "", frame=None
) -> Path:
    """Minimum MSR, optimal S and optimal z_c against V (Fig. 6); ``frame`` as for
    :func:`sweep_figure`."""
    plt = _pyplot()
    fig = sweep_figure(optima, title, frame)
    out = _save(fig, path)
    plt.close(fig)
    return out


#: Relative spread below which a curve is drawn and labelled as a constant.
_CONSTANT = 1e-6


#: Fig. 6's panels: the y label and the unit of each.
_SWEEP_PANELS = (("min MSR J* [-]", ""), ("optimal S* [m]", " m"), ("optimal z_c* [m]", " m"))


def sweep_frame(title: str = "", ticks: int = 0):
    """Fig. 6 without its data: (the figure, its three axes), for :func:`sweep_figure`.

    ``ticks`` makes that many ticks on each axis now (matplotlib makes them at the first
    draw otherwise; a draw uses as many as it needs of those it has, and copies new ones
    from the first, so the figure is the same): the main job's plot process makes the
    frame while it waits for the sweep's last speed, which Fig. 6 then no longer waits on.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(6, 8), sharex=True)
    for ax, (label, _unit) in zip(axes, _SWEEP_PANELS, strict=True):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.ticklabel_format(axis="y", useOffset=False)
        if ticks:
            ax.xaxis.get_major_ticks(ticks)
            ax.yaxis.get_major_ticks(ticks)
    axes[-1].set_xlabel("mean forward speed V [m/s]")
    fig.suptitle(title or "Optimal gait against speed (cf. paper Fig. 6)")
    # Fixed margins: a layout engine (tight_layout) draws the figure once more to measure
    # its texts, which costs about as much as the save; the labels here are all short.
    fig.subplots_adjust(left=0.14, right=0.97, bottom=0.07, top=0.94, hspace=0.12)
    return fig, axes


def sweep_figure(optima: Sequence[Optimum], title: str = "", frame=None):
    """The figure of :func:`plot_sweep` (a matplotlib Figure; close it when done).

    Every panel's y axis starts at zero (the three quantities are positive), so a
    constant reads as a flat line, and a constant curve is labelled as one. The
    lowest MSR is starred; when it lies at an end of the speed range the legend
    says so, since the range does not show a minimum there. ``frame``: a
    :func:`sweep_frame` to draw in (its title then stands), else one made here.
    """
    fig, axes = sweep_frame(title) if frame is None else frame
    v = np.array([o.speed for o in optima])
    msr = np.array([o.msr for o in optima])
    s = np.array([o.step_length for o in optima])
    z = np.array([o.com_height for o in optima])
    for ax, y, (_label, unit) in zip(axes, (msr, s, z), _SWEEP_PANELS, strict=True):
        ax.plot(v, y, "o-", ms=4)
        if np.isfinite(y).any():
            lo, hi = np.nanmin(y), np.nanmax(y)
            ax.set_ylim(min(0.0, lo * 1.1), max(hi * 1.15, 1e-9))
            if hi - lo <= _CONSTANT * max(abs(hi), 1e-12):
                # below the line, which the y range puts at 1 / 1.15 of the panel's height
                ax.text(0.02, 0.75, f"constant: {hi:.4g}{unit} at every speed",
                        transform=ax.transAxes, va="top")  # fmt: skip
    if np.isfinite(msr).any():
        i = int(np.nanargmin(msr))
        finite = np.flatnonzero(np.isfinite(msr))
        if i in (finite[0], finite[-1]) and finite.size > 1:
            end = "fastest" if i == finite[-1] else "slowest"
            label = f"lowest at the {end} speed of the range ({v[i]:.2f} m/s): no minimum inside"
        else:
            label = f"lowest at V = {v[i]:.2f} m/s"
        axes[0].plot(v[i], msr[i], "r*", ms=12, label=label, clip_on=False, zorder=5)
        axes[0].legend(fontsize=8)
    return fig


def plot_feasibility(
    grid: FeasibilityMap,
    path: str | os.PathLike[str],
    optimum: Optimum | None = None,
    slices: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
    title: str = "",
    styles: Sequence[tuple[str, str]] | None = None,
) -> Path:
    """Write :func:`feasibility_figure` to the PNG ``path`` (Fig. 5)."""
    plt = _pyplot()
    fig = feasibility_figure(grid, optimum, slices, title, styles)
    out = _save(fig, path)
    plt.close(fig)
    return out


def feasibility_figure(
    grid: FeasibilityMap,
    optimum: Optimum | None = None,
    slices: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
    title: str = "",
    styles: Sequence[tuple[str, str]] | None = None,
):
    """Feasible region over (S, z_c) coloured by the constraint that cuts it off (Fig. 5).

    MSR contours over the feasible region with a colourbar; a legend with the cuts
    that occur on the map and the optimum (a star drawn unclipped on the edge).

    Args:
        grid: The map to draw.
        optimum: Marked with a star when given.
        slices: Optional {"S": (S values, MSR), "z_c": (z values, MSR)}: MSR along S at
            the optimal z_c and along z_c at the optimal S (Fig. 5 b, c).
        title: Figure title.
        styles: (legend label, colour) of each constraint of ``grid.ok``, in its order
            (default :func:`cut_styles`; given, the map's constraints are not read, so a
            process that only draws need not import them).
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    plt = _pyplot()
    ncols = 1 + (2 if slices else 0)
    fig, axes = plt.subplots(1, ncols, figsize=(7 + 4 * (ncols - 1), 5), squeeze=False)
    ax = axes[0, 0]
    S, Z = grid.step_length, grid.com_height
    cut_codes = grid.cut_by()
    cut = cut_codes.astype(float)
    cut[cut < 0] = np.nan
    styles = cut_styles(grid) if styles is None else list(styles)
    if len(styles) != len(grid.ok):
        raise ValueError(f"{len(styles)} styles for the map's {len(grid.ok)} constraints")
    cmap = ListedColormap([colour for _, colour in styles])
    extent = (S[0], S[-1], Z[0], Z[-1])
    ax.imshow(
        cut,
        origin="lower",
        extent=extent,
        aspect="auto",
        cmap=cmap,
        vmin=-0.5,
        vmax=len(styles) - 0.5,
        interpolation="nearest",
    )
    feas_msr = np.where(grid.feasible, grid.msr, np.nan)
    if np.isfinite(feas_msr).sum() >= 4:
        lo, hi = np.nanpercentile(feas_msr, [0, 95])
        levels = np.unique(np.linspace(lo, hi, 12))
        if levels.size >= 2:
            cs = ax.contour(S, Z, feas_msr, levels=levels, cmap="viridis")
            ax.clabel(cs, fontsize=7, fmt="%.3f")
            fig.colorbar(cs, ax=ax, label="MSR J [-] (contours, feasible region)")
    # Only the cuts that occur on this map, and the optimum, in the legend.
    handles = [
        Patch(color=colour, label=label)
        for k, (label, colour) in enumerate(styles)
        if np.any(cut_codes == k)
    ]
    if optimum is not None and optimum.feasible:
        ax.plot(optimum.step_length, optimum.com_height, "r*", ms=14, clip_on=False, zorder=5)
        star = f"optimum S* = {optimum.step_length:.3g} m, z_c* = {optimum.com_height:.3g} m"
        handles.append(Line2D([], [], color="r", marker="*", ls="", ms=10, label=star))
    if handles:
        ax.legend(handles=handles, loc="upper right", fontsize=7)
    ax.set_xlabel("step length S [m]")
    ax.set_ylabel("COM height z_c [m]")
    ax.set_title(f"V = {grid.speed:.2f} m/s")
    if slices:
        for ax2, key, label in (
            (axes[0, 1], "S", "step length S [m] (z_c = z_c*)"),
            (axes[0, 2], "z_c", "COM height z_c [m] (S = S*)"),
        ):
            x, y = (np.asarray(v, dtype=float) for v in slices[key])
            few = np.isfinite(y).sum() < 10
            ax2.plot(x, y, "o-" if few else "-", ms=6)
            if np.isfinite(y).sum() < 2:  # e.g. the optimum sits in a corner of the region
                ax2.text(
                    0.5,
                    0.92,
                    f"{np.isfinite(y).sum()} feasible point(s) on this slice",
                    transform=ax2.transAxes,
                    ha="center",
                )
            ax2.set_xlabel(label)
            ax2.set_ylabel("MSR J [-]")
            ax2.grid(alpha=0.3)
    fig.suptitle(title or "Feasible region and MSR (cf. paper Fig. 5)")
    # Fixed margins, as in sweep_figure (the colourbar takes its room from the map's axes).
    fig.subplots_adjust(left=0.1 if ncols == 1 else 0.06, right=0.98, bottom=0.11, top=0.88,
                        wspace=0.3)  # fmt: skip
    return fig
