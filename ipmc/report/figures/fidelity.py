"""Figures of the fidelity section: strip theory against the UVLM (parity, discrepancy)."""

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

__all__ = ["attached_markers", "fidelity_discrepancy", "fidelity_parity"]


def attached_markers(ax, x, y, attached, colour: str, label: str = "") -> None:
    """Filled markers where the strip model is attached, open ones where it separates."""
    att = np.asarray(attached, dtype=bool)
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    prefix = f"{label}, " if label else ""
    ax.plot(x[att], y[att], "o", ms=3, color=colour, label=f"{prefix}attached")
    if (~att).any():
        ax.plot(x[~att], y[~att], "o", ms=3.5, mfc="none", color=colour, label=f"{prefix}separated")


def fidelity_parity(
    entries: Mapping[tuple[str, str], tuple[np.ndarray, np.ndarray, np.ndarray, str]],
) -> Figure:
    """Strip theory against the UVLM, one row per species and one column per target;
    ``entries[(species, target)] = (uvlm, strip, attached, unit)``: filled markers where the
    strip model is attached, open ones where it separates (the UVLM there is an attached-flow
    bound)."""
    species, targets, fig, axes = species_by_target(entries)
    for (name, target), (high, low, attached, unit) in entries.items():
        ax = axes[species.index(name), targets.index(target)]
        attached_markers(ax, high, low, attached, species_colour(name))
        parity_panel(ax, name, target, (high, low), ("UVLM", "strip theory"), unit)
        if not np.all(attached):
            ax.legend(fontsize=7, frameon=False)
    hide_empty(axes)
    return fig


def fidelity_discrepancy(
    entries: Mapping[tuple[str, str], Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]]],
    units: Mapping[str, str],
    axes_labels: Mapping[str, tuple[str, str]],
) -> Figure:
    """UVLM minus strip theory against each operating condition: one row per target, one
    column per condition; ``entries[(target, condition)][species] = (x, discrepancy,
    attached)`` in the display units ``units[target]`` and ``axes_labels[condition] = (label,
    unit)``; filled markers attached flow, open ones separated, a line at zero."""
    targets = list(dict.fromkeys(k[0] for k in entries))
    conditions = list(dict.fromkeys(k[1] for k in entries))
    fig, axes = new_figure(
        ncols=len(conditions),
        nrows=len(targets),
        width=3.3 * len(conditions) + 0.4,
        height=2.5 * len(targets) + 0.5,
    )
    for (target, condition), by_species in entries.items():
        ax = axes[targets.index(target), conditions.index(condition)]
        for name, (x, d, attached) in by_species.items():
            attached_markers(ax, x, d, attached, species_colour(name), species_label(name))
        ax.axhline(0.0, color="0.3", lw=0.8)
        ax.set_xlabel(axis_label(*axes_labels[condition]), fontsize=8.5)
        ax.set_ylabel(
            axis_label(f"{target.replace('_', ' ')}: UVLM - strip", units[target]), fontsize=8.5
        )
        ax.tick_params(labelsize=7.5)
    legend = {}
    for ax in axes.flat:  # every species and flow kind once, from whichever panel has it
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            legend.setdefault(label, handle)
    if legend:
        fig.legend(
            list(legend.values()),
            list(legend),
            loc="outside lower center",
            ncol=min(len(legend), 3),
            fontsize=7.5,
            frameon=False,
        )
    hide_empty(axes)
    return fig
