"""Figures of the calibration section: residual bars."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ipmc.report.figures.common import new_figure, species_colour, species_label

__all__ = ["residual_bars"]


def residual_bars(residuals: Mapping[str, Mapping[str, float]], *, xlabel: str) -> Figure:
    """Relative residual per target (``residuals[species][target]``), one colour per species."""
    targets = sorted({t for r in residuals.values() for t in r})
    names = list(residuals)
    fig, axes = new_figure(height=0.45 * max(len(targets), 1) * max(len(names), 1) ** 0.5 + 1.6)
    ax = axes[0, 0]
    y = np.arange(len(targets))
    h = 0.8 / max(len(names), 1)
    for i, name in enumerate(names):
        vals = [residuals[name].get(t, np.nan) for t in targets]
        ax.barh(
            y - 0.4 + h * (i + 0.5), vals, h, color=species_colour(name), label=species_label(name)
        )
    ax.axvline(0, color="0.2", lw=0.8)
    ax.set_yticks(y, [t.replace("_", " ") for t in targets], fontsize=9)
    ax.invert_yaxis()
    ax.set_xlabel(xlabel, fontsize=10)
    ax.legend(fontsize=8, frameon=False)
    return fig
