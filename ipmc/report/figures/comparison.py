"""Figures of the comparison of the species under uncertainty (Monte-Carlo bands)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ipmc.report.figures.common import axis_label, new_figure, species_colour, species_label

__all__ = ["bands"]


def bands(
    x: np.ndarray,
    quantiles: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    *,
    xlabel: tuple[str, str],
    ylabel: tuple[str, str],
    zero_line: bool = False,
) -> Figure:
    """Median line and 5-95 % band per species (``quantiles[species] = (q05, q50, q95)``)."""
    fig, axes = new_figure()
    ax = axes[0, 0]
    for name, (lo, mid, hi) in quantiles.items():
        c = species_colour(name)
        ax.fill_between(x, lo, hi, color=c, alpha=0.2, lw=0)
        ax.plot(x, mid, color=c, lw=1.8, label=f"{species_label(name)} (median, 5-95 %)")
    if zero_line:
        ax.axhline(0, color="0.3", lw=0.8)
    ax.set_xlabel(axis_label(*xlabel), fontsize=10)
    ax.set_ylabel(axis_label(*ylabel), fontsize=10)
    ax.legend(fontsize=8, frameon=False)
    return fig
