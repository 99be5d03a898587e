"""Figures of the design search section: the fronts with the species."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ipmc.report.figures.common import axis_label, new_figure, species_colour, species_label

__all__ = ["design_fronts"]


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
