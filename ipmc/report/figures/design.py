"""Figures of the design search section: the strip model's fronts with the species, and the
UVLM-verified front beside the strip screening."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ipmc.report.figures.common import axis_label, new_figure, species_colour, species_label

__all__ = ["design_fronts", "verified_front"]


def design_fronts(
    fronts: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    species: Mapping[str, tuple[float, float]],
    *,
    xlabel: tuple[str, str],
    ylabel: tuple[str, str],
    colour: tuple[str, str],
) -> Figure:
    """One panel per front: ``fronts[title] = (x, y, c)`` drawn as points coloured by ``c`` (one
    colour scale for all panels), the species' points ``species[name] = (x, y)`` as stars in
    their colours on every panel (their magnitudes differ from one front to the other, so the
    panels do not share axes)."""
    fig, axes = new_figure(ncols=len(fronts), width=3.4 * len(fronts), height=3.4)
    cs = [c for _, _, c in fronts.values() if len(c)]
    lo, hi = (float(np.nanmin(np.r_[*cs])), float(np.nanmax(np.r_[*cs]))) if cs else (0, 1)
    points = None
    for ax, (title, (x, y, c)) in zip(axes.flat, fronts.items(), strict=True):
        if len(x):
            order = np.argsort(x)
            ax.plot(x[order], y[order], color="#999999", lw=0.8, zorder=1)
            points = ax.scatter(x, y, c=c, s=14, cmap="viridis", vmin=lo, vmax=hi, zorder=2)
        for name, (sx, sy) in species.items():
            if np.isfinite(sx) and np.isfinite(sy):
                ax.plot(
                    sx,
                    sy,
                    marker="*",
                    ms=11,
                    ls="none",
                    color=species_colour(name),
                    mec="black",
                    mew=0.5,
                    label=species_label(name),
                    zorder=3,
                )
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(axis_label(*xlabel), fontsize=10)
        ax.set_ylabel(axis_label(*ylabel), fontsize=10)
    axes[0, 0].legend(fontsize=7, frameon=False)
    if points is not None:
        fig.colorbar(points, ax=list(axes.flat)).set_label(axis_label(*colour), fontsize=9)
    return fig


def verified_front(
    screening: tuple[np.ndarray, np.ndarray],
    verified: Mapping[str, np.ndarray],
    closest: tuple[float, float] | None,
    *,
    xlabel: tuple[str, str],
    ylabel: tuple[str, str],
) -> Figure:
    """The strip model's self-propelled front ``screening = (x, y)`` (open grey circles, a
    screening) against the UVLM-verified front: ``verified`` holds ``x``, ``y`` (the direct UVLM
    runs) and ``x_lower``, ``x_upper``, ``y_lower``, ``y_upper`` (the surrogate's 90 % interval
    without the run), drawn as points with both error bars. With no verified design,
    ``closest = (x, y)``, the closest design's direct run, is drawn as a cross instead."""
    fig, axes = new_figure(width=5.0, height=3.6)
    ax = axes[0, 0]
    sx, sy = (np.asarray(a, dtype=float) for a in screening)
    if sx.size:
        order = np.argsort(sx)
        ax.plot(sx[order], sy[order], color="#bbbbbb", lw=0.8, zorder=1)
        ax.plot(sx, sy, "o", mfc="none", mec="#888888", ms=4, ls="none", zorder=2,
                label="strip model's front (screening)")  # fmt: skip
    vx = np.asarray(verified["x"], dtype=float)
    if vx.size:
        vy = np.asarray(verified["y"], dtype=float)
        xerr = np.abs(np.vstack([vx - verified["x_lower"], verified["x_upper"] - vx]))
        yerr = np.abs(np.vstack([vy - verified["y_lower"], verified["y_upper"] - vy]))
        ax.errorbar(vx, vy, xerr=xerr, yerr=yerr, fmt="s", ms=5, color="#1f5fa8", ecolor="#7fa7d6",
                    elinewidth=0.8, capsize=2, zorder=3,
                    label="UVLM-verified front (90 % interval of the surrogate)")  # fmt: skip
    elif closest is not None and all(np.isfinite(closest)):
        ax.plot(*closest, "x", color="#c0392b", ms=9, mew=2, ls="none", zorder=3,
                label="closest design, direct UVLM run (nothing verified flies)")  # fmt: skip
    ax.axhline(0.0, color="black", lw=0.5, zorder=0)
    ax.set_xlabel(axis_label(*xlabel), fontsize=10)
    ax.set_ylabel(axis_label(*ylabel), fontsize=10)
    ax.legend(fontsize=7, frameon=False, loc="best")
    return fig
