"""Figures of the surrogate section: parity grid, PIT histograms, refinement history."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ipmc.report.figures.common import (
    axis_label,
    hide_empty,
    new_figure,
    parity_panel,
    species_by_target,
    species_colour,
)

__all__ = ["parity_grid", "pit_histograms", "refinement"]


def parity_grid(
    entries: Mapping[tuple[str, str], tuple[np.ndarray, np.ndarray, np.ndarray | None, str]],
) -> Figure:
    """Parity plots, one row per species and one column per target, with 90 % predictive
    intervals (1.645 sigma); ``entries[(species, target)] = (y_true, y_pred, y_std, unit)``."""
    species, targets, fig, axes = species_by_target(entries)
    for (name, target), (yt, yp, ys, unit) in entries.items():
        ax = axes[species.index(name), targets.index(target)]
        c = species_colour(name)
        err = None if ys is None else 1.645 * np.asarray(ys)
        ax.errorbar(yt, yp, yerr=err, fmt="o", ms=2.5, color=c, ecolor=c, elinewidth=0.6, alpha=0.8)
        parity_panel(ax, name, target, (yt, yp), ("solver", "surrogate"), unit)
    hide_empty(axes)
    return fig


def pit_histograms(pit: Mapping[str, np.ndarray], *, bins: int = 10) -> Figure:
    """Probability-integral-transform histograms: flat at 1 means calibrated intervals."""
    fig, axes = new_figure(height=3.2)
    ax = axes[0, 0]
    edges = np.linspace(0.0, 1.0, bins + 1)
    for label, values in pit.items():
        name = label.split(":")[0]
        vals = np.asarray(values, dtype=float)
        vals = vals[np.isfinite(vals)]
        if vals.size == 0:
            continue
        dens, _ = np.histogram(vals, bins=edges, density=True)
        ax.stairs(dens, edges, color=species_colour(name), lw=1.4, label=label.replace("_", " "))
    ax.axhline(1.0, color="0.2", lw=0.9, ls="--", label="calibrated")
    ax.set_xlabel(axis_label("PIT value (predictive CDF at the solver value)", "1"), fontsize=10)
    ax.set_ylabel(axis_label("density", "1"), fontsize=10)
    ax.legend(fontsize=7, frameon=False, ncol=2)
    return fig


def refinement(
    history: Mapping[str, tuple[np.ndarray, np.ndarray]], *, ylabel: tuple[str, str]
) -> Figure:
    """Active-refinement history: error metric vs training-set size, one line per surrogate."""
    fig, axes = new_figure(height=3.2)
    ax = axes[0, 0]
    styles = ("-", "--", ":", "-.")
    for i, (label, (n, err)) in enumerate(history.items()):
        name = label.split(":")[0]
        ax.plot(
            n,
            err,
            marker="o",
            ms=3,
            color=species_colour(name),
            ls=styles[i % 4],
            label=label.replace("_", " "),
        )
    ax.set_yscale("log")
    ax.set_xlabel(axis_label("training points", "1"), fontsize=10)
    ax.set_ylabel(axis_label(*ylabel), fontsize=10)
    ax.legend(fontsize=7, frameon=False, ncol=2)
    return fig
