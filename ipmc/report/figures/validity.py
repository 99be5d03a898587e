"""Figures of the section "Where each model holds": the linear beam's error against the rod."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from ipmc.report.figures.common import axis_label, new_figure, species_colour, species_label

__all__ = ["beam_error_curves"]


def beam_error_curves(
    angle_deg: Mapping[str, np.ndarray],
    errors: Mapping[str, Mapping[str, np.ndarray]],
    *,
    tolerance: Mapping[str, float],
    limit_deg: float,
) -> Figure:
    """The relative error of each model against the rod [%] against the linear flapping angle
    [deg], one curve per wing (``errors[model][wing]``, ``angle_deg[wing]``), one panel per
    model, each with its tolerance (``tolerance[model]``, [%]) as a dashed line and the
    measured linear limit ``limit_deg`` as a dotted vertical line."""
    models = list(errors)
    fig, axes = new_figure(ncols=len(models), width=3.4 * len(models), height=3.4)
    for ax, model in zip(axes[0], models, strict=True):
        for name, err in errors[model].items():
            ax.plot(
                angle_deg[name],
                err,
                marker="o",
                ms=3,
                lw=1.4,
                color=species_colour(name),
                label=species_label(name),
            )
        tol = tolerance[model]
        ax.axhline(tol, color="0.3", ls="--", lw=0.9, label=f"tolerance {tol:g} %")
        ax.axhline(-tol, color="0.3", ls="--", lw=0.9)
        ax.axvline(limit_deg, color="0.3", ls=":", lw=1.0, label="linear limit")
        ax.set_xlabel(axis_label("linear flapping angle", "deg"), fontsize=10)
        ax.set_ylabel(axis_label(f"{model} vs rod", "%"), fontsize=10)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=4, fontsize=8, frameon=False)
    return fig
