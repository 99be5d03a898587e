"""Figures of the reproduction of the seed (its Fig. 7: mode shapes; the energy budget in air)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ipmc.report.figures.common import axis_label, new_figure, species_colour, species_label

__all__ = ["energy_budget", "mode_shapes"]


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


def energy_budget(
    speed: np.ndarray, budgets: Mapping[str, Mapping[str, np.ndarray]], unit: str
) -> Figure:
    """Where the actuator's power goes, one panel per species: the actuator's power against
    the flight speed, split into the material's dissipation and the air's input power
    (docs/model.md sec. 3.8.5)."""
    names = list(budgets)
    fig, axes = new_figure(ncols=len(names), width=3.3 * len(names), height=3.2)
    for ax, name in zip(axes[0], names, strict=True):
        b = budgets[name]
        ax.fill_between(speed, 0, b["material"], color="0.75", label="material")
        ax.fill_between(
            speed, b["material"], b["material"] + b["air"], color=species_colour(name),
            alpha=0.45, label="air",
        )  # fmt: skip
        ax.plot(speed, b["actuator"], color="k", lw=1.4, label="actuator")
        ax.set_title(species_label(name), fontsize=10, style="italic")
        ax.set_xlabel(axis_label("flight speed", "m/s"), fontsize=10)
        ax.set_ylabel(axis_label("mean power per wing", unit), fontsize=10)
        ax.legend(fontsize=8, frameon=False)
    return fig
