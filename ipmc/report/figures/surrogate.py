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
    species_label,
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


PIT_COLUMNS = 4
"""Panels per row of :func:`pit_histograms` (one panel per target)."""


def pit_histograms(pit: Mapping[str, np.ndarray], *, bins: int = 10) -> Figure:
    """Probability-integral-transform histograms: flat at 1 means calibrated intervals.

    ``pit["species:target"]`` are the PIT values of one surrogate. One panel per target, one
    step histogram per species in its colour (at most one line per species and panel, so a
    colour names one surrogate), the calibrated density 1 dashed; the legend sits below the
    panels, never over the data."""
    by_target: dict[str, dict[str, np.ndarray]] = {}
    for label, values in pit.items():
        name, _, target = label.partition(":")
        vals = np.asarray(values, dtype=float)
        vals = vals[np.isfinite(vals)]
        if vals.size:
            by_target.setdefault(target or label, {})[name] = vals
    n = max(len(by_target), 1)
    ncols = min(n, PIT_COLUMNS)
    nrows = -(-n // ncols)
    fig, axes = new_figure(
        ncols=ncols, nrows=nrows, width=2.4 * ncols + 0.4, height=2.0 * nrows + 0.8, sharey=True
    )
    edges = np.linspace(0.0, 1.0, bins + 1)
    legend = {}
    for ax, (target, series) in zip(axes.flat, by_target.items(), strict=False):
        for name, vals in series.items():
            dens, _ = np.histogram(vals, bins=edges, density=True)
            (line,) = (ax.stairs(dens, edges, color=species_colour(name), lw=1.4),)
            legend.setdefault(species_label(name), line)
        legend.setdefault("calibrated", ax.axhline(1.0, color="0.2", lw=0.9, ls="--"))
        ax.set_title(target.replace("_", " "), fontsize=9)
        ax.set_xlim(0.0, 1.0)
        ax.set_xticks([0.0, 0.5, 1.0], ["0", "0.5", "1"])
        ax.tick_params(labelsize=8)
    for ax in axes[-1]:
        ax.set_xlabel(axis_label("PIT value", "1"), fontsize=9)
    for ax in axes[:, 0]:
        ax.set_ylabel(axis_label("density", "1"), fontsize=9)
    hide_empty(axes)
    if legend:
        fig.legend(
            list(legend.values()),
            list(legend),
            loc="outside lower center",
            ncol=min(len(legend), 4),
            fontsize=8,
            frameon=False,
        )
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
