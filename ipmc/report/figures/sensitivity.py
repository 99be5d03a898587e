"""Figures of the sensitivity section: Sobol bars, Morris screening, index maps."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from ipmc.report.figures.common import axis_label, new_figure, species_colour, species_label

__all__ = ["heatmaps", "morris", "sobol_bars"]


def sobol_bars(
    inputs: Sequence[str],
    indices: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray]]],
    *,
    title: str,
    greyed: Mapping[str, Mapping[str, np.ndarray]] | None = None,
) -> Figure:
    """First-order and total Sobol indices with their intervals, per source side by side.

    ``indices[source][kind] = (value, error)``, ``kind`` in ``{"S1", "ST"}``, ``source``
    e.g. ``"solver"``/``"surrogate"``; ``error`` is a half-width per input or, for an
    asymmetric interval, ``(below, above)`` of shape ``(2, n_inputs)``. ``greyed[source][kind]``
    (bool per input) marks the bars that are not results: drawn grey and hatched.
    """
    sources = list(indices)
    kinds = ("S1", "ST")
    fig, axes = new_figure(width=6.4, height=0.5 * len(inputs) + 1.6)
    ax = axes[0, 0]
    y = np.arange(len(inputs))
    n = len(sources) * len(kinds)
    h = 0.8 / n
    colours = {"S1": ("#4c72b0", "#9ab3d9"), "ST": ("#c44e52", "#e4a3a5")}
    k, grey_label = 0, "not a result (greyed)"
    for kind in kinds:
        for s, source in enumerate(sources):
            val, err = indices[source][kind]
            val = np.broadcast_to(np.asarray(val, dtype=float), y.shape)
            err = np.asarray(err, dtype=float)
            err = np.broadcast_to(err, (2, y.size) if err.ndim == 2 else y.shape)
            off = np.asarray((greyed or {}).get(source, {}).get(kind, np.zeros(y.size, bool)))
            for mask, grey in ((~off, False), (off, True)):
                if not mask.any():
                    continue
                style = {"color": colours[kind][s % 2], "label": f"{kind} ({source})"}
                if grey:
                    style = {"color": "#d9d9d9", "edgecolor": "#8a8f96", "hatch": "///"}
                    style["label"], grey_label = grey_label, "_nolegend_"
                ax.barh(
                    y[mask] - 0.4 + h * (k + 0.5),
                    val[mask],
                    h,
                    xerr=err[..., mask],
                    error_kw={"lw": 0.8, "capsize": 2},
                    **style,
                )
            k += 1
    ax.set_yticks(y, [i.replace("_", " ") for i in inputs], fontsize=9)
    ax.invert_yaxis()
    ax.set_xlabel(axis_label("Sobol index", "1"), fontsize=10)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, frameon=False, loc="lower right")
    return fig


def morris(
    mu_star: Mapping[str, np.ndarray],
    sigma: Mapping[str, np.ndarray],
    inputs: Sequence[str],
    *,
    unit: str,
    title: str,
) -> Figure:
    """Morris screening: mu* against sigma, one marker colour per species."""
    fig, axes = new_figure(height=3.8)
    ax = axes[0, 0]
    for name in mu_star:
        c = species_colour(name)
        ax.scatter(mu_star[name], sigma[name], color=c, s=28, label=species_label(name))
        for m, s, lab in zip(mu_star[name], sigma[name], inputs, strict=True):
            ax.annotate(
                lab.replace("_", " "),
                (m, s),
                fontsize=7,
                color=c,
                xytext=(3, 2),
                textcoords="offset points",
            )
    ax.set_xlabel(axis_label("mu* (mean |elementary effect|)", unit), fontsize=10)
    ax.set_ylabel(axis_label("sigma (std of elementary effects)", unit), fontsize=10)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, frameon=False)
    return fig


def _category_ticks(axis, values: np.ndarray, most: int = 6) -> None:
    """Ticks at the cells' centres labelled with the grid values, at most ``most`` of them."""
    step = max(1, -(-values.size // most))
    at = np.arange(0, values.size, step)
    axis.set_ticks(at, [f"{v:g}" for v in values[at]])


def heatmaps(
    maps: Mapping[str, np.ndarray],
    x: np.ndarray,
    y: np.ndarray,
    *,
    xlabel: tuple[str, str],
    ylabel: tuple[str, str],
    title: str,
    cbar_label: str,
) -> Figure:
    """One heat map per input on a shared colour scale [0, 1] (indices vs two grid dims).

    The grid values are categories (``maps[name][j, i]`` at ``y[j]``, ``x[i]``): one cell per
    grid point, centred on its tick and labelled with its value, never a block stretched over
    the gaps between the sampled values (1, 3, 5, 7 V are four cells, not 0-8 V)."""
    names = list(maps)
    ncols = min(len(names), 3)
    nrows = int(np.ceil(len(names) / ncols))
    fig, axes = new_figure(
        ncols=ncols, nrows=nrows, width=3.0 * ncols + 0.8, height=2.5 * nrows + 0.5
    )
    mesh = None
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    ix, iy = np.arange(x.size + 1) - 0.5, np.arange(y.size + 1) - 0.5
    for ax, name in zip(axes.flat, names, strict=False):
        ax.grid(False)
        mesh = ax.pcolormesh(ix, iy, maps[name], vmin=0.0, vmax=1.0, cmap="viridis")
        _category_ticks(ax.xaxis, x)
        _category_ticks(ax.yaxis, y)
        ax.set_title(name.replace("_", " "), fontsize=9)
        ax.set_xlabel(axis_label(*xlabel), fontsize=9)
        ax.set_ylabel(axis_label(*ylabel), fontsize=9)
    for ax in list(axes.flat)[len(names) :]:
        ax.set_visible(False)
    if mesh is not None:
        fig.colorbar(mesh, ax=axes, label=cbar_label, shrink=0.9)
    fig.suptitle(title, fontsize=10)
    return fig
