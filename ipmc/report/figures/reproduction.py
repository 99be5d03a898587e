"""Figures of the reproduction of the seed (its Fig. 7: mode shapes)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ipmc.report.figures.common import axis_label, new_figure, species_colour, species_label

__all__ = ["mode_shapes"]


def mode_shapes(
    span: np.ndarray,
    shapes: Mapping[str, np.ndarray],
    frequencies: Mapping[str, np.ndarray],
) -> Figure:
    """First mode shapes per species (one panel each) with their natural frequencies [Hz]."""
    names = list(shapes)
    fig, axes = new_figure(ncols=len(names), width=3.3 * len(names), height=3.2, sharey=True)
    styles = ("-", "--", ":", "-.")
    for ax, name in zip(axes[0], names, strict=True):
        for m, (shape, fn) in enumerate(zip(shapes[name], frequencies[name], strict=False)):
            ax.plot(
                span,
                shape,
                color=species_colour(name),
                ls=styles[m % 4],
                lw=1.8,
                label=f"mode {m + 1}: {fn:.3g} Hz",
            )
        ax.axhline(0, color="0.5", lw=0.6)
        ax.set_title(species_label(name), fontsize=10, style="italic")
        ax.set_xlabel(axis_label("position along span x/L", "1"), fontsize=10)
        ax.legend(fontsize=8, frameon=False)
    axes[0, 0].set_ylabel(axis_label("normalised deflection", "1"), fontsize=10)
    return fig
