"""Figures of the study report (matplotlib, Agg backend), returned as inline PNG data URIs.

House rules: one colour per species, by its place in :data:`ipmc.seed.SPECIES`
(:data:`SPECIES_COLOURS`); every axis carries its unit; figures are drawn at :data:`DPI` so
that they are legible at 100 % zoom without being large files. Every figure function takes
plain arrays (already in display units) and returns a :class:`matplotlib.figure.Figure`;
:func:`encode` turns it into a :class:`FigureImage`.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ipmc.report.units import canonical_unit
from ipmc.seed import SPECIES, SPECIES_LABELS

DPI = 110
"""Resolution of the inline PNGs [dots per inch]: 6.4 in wide -> 704 px, sharp at 100 %."""

PALETTE = ("#1b9e77", "#d95f02", "#7570b3", "#444444")
"""Colours of the species of :data:`ipmc.seed.SPECIES`, in its order (ColorBrewer Dark2,
colour-blind safe; the validation beam last, in grey)."""

SPECIES_COLOURS: Mapping[str, str] = dict(zip(SPECIES, PALETTE, strict=False))
"""The one colour of each species, by the order of :data:`ipmc.seed.SPECIES`."""

_FALLBACK = ("#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#1f78b4")


def species_colour(name: str) -> str:
    """The colour of a species; other names get a stable colour from a fallback list."""
    if name in SPECIES_COLOURS:
        return SPECIES_COLOURS[name]
    return _FALLBACK[sum(map(ord, str(name))) % len(_FALLBACK)]


def species_label(name: str) -> str:
    """Display name of a species (:data:`ipmc.seed.SPECIES_LABELS`), else the name itself."""
    return SPECIES_LABELS.get(name, str(name).replace("_", " "))


@dataclass(frozen=True)
class FigureImage:
    """One encoded figure: PNG bytes, its data URI and pixel size."""

    png: bytes
    width: int
    height: int

    @property
    def uri(self) -> str:
        """``data:image/png;base64,...`` for an inline ``<img src>``."""
        return "data:image/png;base64," + base64.b64encode(self.png).decode("ascii")


def encode(fig: Figure) -> FigureImage:
    """Render ``fig`` to PNG at :data:`DPI`, close it, return the encoded image."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    png = buf.getvalue()
    # the IHDR chunk: width and height as big-endian uint32 at bytes 16-24
    return FigureImage(png, int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big"))


def _new(ncols: int = 1, nrows: int = 1, width: float = 6.4, height: float = 3.6, **kw):
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(width, height), squeeze=False, layout="constrained", **kw
    )
    for ax in axes.flat:
        ax.grid(True, alpha=0.3, linewidth=0.6)
        ax.tick_params(labelsize=9)
    return fig, axes


def _label(text: str, unit: str | None) -> str:
    unit = canonical_unit(unit)
    return f"{text} [{unit}]" if unit and unit != "1" else f"{text} [-]"


def species_lines(
    x: Mapping[str, np.ndarray] | np.ndarray,
    curves: Mapping[str, np.ndarray],
    *,
    xlabel: tuple[str, str],
    ylabel: tuple[str, str],
    marks: Mapping[str, tuple[float, float]] | None = None,
    title: str | None = None,
    logy: bool = False,
    separate: bool = False,
) -> Figure:
    """One curve per species in its colour; optional seed values as open markers.

    ``x`` is one shared abscissa or one per species; ``marks`` maps a species to a seed point
    (drawn as a hollow diamond and labelled "seed" in the legend). ``separate`` gives each
    species its own panel (for curves of very different magnitudes, as in the seed's Fig. 8).
    """
    names = list(curves)
    n = len(names) if separate else 1
    fig, axes = _new(ncols=n, width=6.4 if n == 1 else 3.3 * n, height=3.4)
    seed_drawn = False
    for i, name in enumerate(names):
        ax = axes[0, i if separate else 0]
        xs = x[name] if isinstance(x, Mapping) else x
        ax.plot(xs, curves[name], color=species_colour(name), lw=1.8, label=species_label(name))
        if marks and name in marks and np.all(np.isfinite(marks[name])):
            ax.plot(
                *marks[name],
                marker="D",
                ms=7,
                mfc="none",
                mec=species_colour(name),
                mew=1.6,
                ls="none",
                label="seed" if not seed_drawn or separate else None,
            )
            seed_drawn = True
        if separate:
            ax.set_title(species_label(name), fontsize=10, style="italic")
    for ax in axes.flat:
        ax.set_xlabel(_label(*xlabel), fontsize=10)
        ax.set_ylabel(_label(*ylabel), fontsize=10)
        if logy:
            ax.set_yscale("log")
        ax.legend(fontsize=8, frameon=False)
    if title and not separate:
        axes[0, 0].set_title(title, fontsize=10)
    return fig


def mode_shapes(
    span: np.ndarray,
    shapes: Mapping[str, np.ndarray],
    frequencies: Mapping[str, np.ndarray],
) -> Figure:
    """First mode shapes per species (one panel each) with their natural frequencies [Hz]."""
    names = list(shapes)
    fig, axes = _new(ncols=len(names), width=3.3 * len(names), height=3.2, sharey=True)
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
        ax.set_xlabel(_label("position along span x/L", "1"), fontsize=10)
        ax.legend(fontsize=8, frameon=False)
    axes[0, 0].set_ylabel(_label("normalised deflection", "1"), fontsize=10)
    return fig


def grouped_lines(
    x: np.ndarray,
    curves: Mapping[str, Mapping[str, np.ndarray]],
    *,
    xlabel: tuple[str, str],
    ylabel: tuple[str, str],
    group_label: str,
    zero_line: bool = False,
) -> Figure:
    """One panel per species, one line style per group (voltage, method...)."""
    names = list(curves)
    fig, axes = _new(ncols=len(names), width=3.3 * len(names), height=3.3)
    styles = ("-", "--", ":", "-.", (0, (5, 1, 1, 1)), (0, (1, 3)))
    for ax, name in zip(axes[0], names, strict=True):
        for g, (group, y) in enumerate(curves[name].items()):
            ax.plot(
                x,
                y,
                color=species_colour(name),
                ls=styles[g % len(styles)],
                lw=1.6,
                alpha=max(1.0 - 0.12 * g, 0.4),
                label=f"{group_label} {group}",
            )
        if zero_line:
            ax.axhline(0, color="0.3", lw=0.8)
        ax.set_title(species_label(name), fontsize=10, style="italic")
        ax.set_xlabel(_label(*xlabel), fontsize=10)
        ax.legend(fontsize=7.5, frameon=False)
    axes[0, 0].set_ylabel(_label(*ylabel), fontsize=10)
    return fig


def bands(
    x: np.ndarray,
    quantiles: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    *,
    xlabel: tuple[str, str],
    ylabel: tuple[str, str],
    zero_line: bool = False,
) -> Figure:
    """Median line and 5-95 % band per species (``quantiles[species] = (q05, q50, q95)``)."""
    fig, axes = _new()
    ax = axes[0, 0]
    for name, (lo, mid, hi) in quantiles.items():
        c = species_colour(name)
        ax.fill_between(x, lo, hi, color=c, alpha=0.2, lw=0)
        ax.plot(x, mid, color=c, lw=1.8, label=f"{species_label(name)} (median, 5-95 %)")
    if zero_line:
        ax.axhline(0, color="0.3", lw=0.8)
    ax.set_xlabel(_label(*xlabel), fontsize=10)
    ax.set_ylabel(_label(*ylabel), fontsize=10)
    ax.legend(fontsize=8, frameon=False)
    return fig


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
    fig, axes = _new(width=6.4, height=0.5 * len(inputs) + 1.6)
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
    ax.set_xlabel(_label("Sobol index", "1"), fontsize=10)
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
    fig, axes = _new(height=3.8)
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
    ax.set_xlabel(_label("mu* (mean |elementary effect|)", unit), fontsize=10)
    ax.set_ylabel(_label("sigma (std of elementary effects)", unit), fontsize=10)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, frameon=False)
    return fig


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
    """One heat map per input on a shared colour scale [0, 1] (indices vs two grid dims)."""
    names = list(maps)
    ncols = min(len(names), 3)
    nrows = int(np.ceil(len(names) / ncols))
    fig, axes = _new(ncols=ncols, nrows=nrows, width=3.0 * ncols + 0.8, height=2.5 * nrows + 0.5)
    mesh = None
    for ax, name in zip(axes.flat, names, strict=False):
        ax.grid(False)
        mesh = ax.pcolormesh(x, y, maps[name], vmin=0.0, vmax=1.0, cmap="viridis", shading="auto")
        ax.set_title(name.replace("_", " "), fontsize=9)
        ax.set_xlabel(_label(*xlabel), fontsize=9)
        ax.set_ylabel(_label(*ylabel), fontsize=9)
    for ax in list(axes.flat)[len(names) :]:
        ax.set_visible(False)
    if mesh is not None:
        fig.colorbar(mesh, ax=axes, label=cbar_label, shrink=0.9)
    fig.suptitle(title, fontsize=10)
    return fig


def _species_by_target(entries: Mapping[tuple[str, str], object]):
    """One row per species and one column per target of ``entries[(species, target)]``:
    ``(species, targets, fig, axes)``."""
    species = list(dict.fromkeys(k[0] for k in entries))
    targets = list(dict.fromkeys(k[1] for k in entries))
    fig, axes = _new(
        ncols=len(targets),
        nrows=len(species),
        width=2.9 * len(targets) + 0.4,
        height=2.6 * len(species) + 0.3,
    )
    return species, targets, fig, axes


def _parity_panel(ax, name: str, target: str, values, labels: tuple[str, str], unit: str) -> None:
    """The diagonal over the range of ``values``, the title and the axis labels of one panel."""
    both = np.concatenate([np.ravel(np.asarray(v, dtype=float)) for v in values])
    both = both[np.isfinite(both)]
    if both.size:
        ax.plot([both.min(), both.max()], [both.min(), both.max()], color="0.3", lw=0.8)
    ax.set_title(f"{species_label(name)}: {target.replace('_', ' ')}", fontsize=8.5, style="italic")
    ax.set_xlabel(_label(labels[0], unit), fontsize=8.5)
    ax.set_ylabel(_label(labels[1], unit), fontsize=8.5)
    ax.tick_params(labelsize=7.5)


def _hide_empty(axes) -> None:
    for ax in axes.flat:
        if not ax.has_data():
            ax.set_visible(False)


def parity_grid(
    entries: Mapping[tuple[str, str], tuple[np.ndarray, np.ndarray, np.ndarray | None, str]],
) -> Figure:
    """Parity plots, one row per species and one column per target, with 90 % predictive
    intervals (1.645 sigma); ``entries[(species, target)] = (y_true, y_pred, y_std, unit)``."""
    species, targets, fig, axes = _species_by_target(entries)
    for (name, target), (yt, yp, ys, unit) in entries.items():
        ax = axes[species.index(name), targets.index(target)]
        c = species_colour(name)
        err = None if ys is None else 1.645 * np.asarray(ys)
        ax.errorbar(yt, yp, yerr=err, fmt="o", ms=2.5, color=c, ecolor=c, elinewidth=0.6, alpha=0.8)
        _parity_panel(ax, name, target, (yt, yp), ("solver", "surrogate"), unit)
    _hide_empty(axes)
    return fig


def _attached_markers(ax, x, y, attached, colour: str, label: str = "") -> None:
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
    species, targets, fig, axes = _species_by_target(entries)
    for (name, target), (high, low, attached, unit) in entries.items():
        ax = axes[species.index(name), targets.index(target)]
        _attached_markers(ax, high, low, attached, species_colour(name))
        _parity_panel(ax, name, target, (high, low), ("UVLM", "strip theory"), unit)
        ax.locator_params(nbins=4)
        if not np.all(attached):
            ax.legend(fontsize=7, frameon=False)
    _hide_empty(axes)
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
    fig, axes = _new(
        ncols=len(conditions),
        nrows=len(targets),
        width=3.3 * len(conditions) + 0.4,
        height=2.5 * len(targets) + 0.5,
    )
    for (target, condition), by_species in entries.items():
        ax = axes[targets.index(target), conditions.index(condition)]
        for name, (x, d, attached) in by_species.items():
            _attached_markers(ax, x, d, attached, species_colour(name), species_label(name))
        ax.axhline(0.0, color="0.3", lw=0.8)
        ax.set_xlabel(_label(*axes_labels[condition]), fontsize=8.5)
        ax.set_ylabel(
            _label(f"{target.replace('_', ' ')}: UVLM - strip", units[target]), fontsize=8.5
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
    _hide_empty(axes)
    return fig


def pit_histograms(pit: Mapping[str, np.ndarray], *, bins: int = 10) -> Figure:
    """Probability-integral-transform histograms: flat at 1 means calibrated intervals."""
    fig, axes = _new(height=3.2)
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
    ax.set_xlabel(_label("PIT value (predictive CDF at the solver value)", "1"), fontsize=10)
    ax.set_ylabel(_label("density", "1"), fontsize=10)
    ax.legend(fontsize=7, frameon=False, ncol=2)
    return fig


def refinement(
    history: Mapping[str, tuple[np.ndarray, np.ndarray]], *, ylabel: tuple[str, str]
) -> Figure:
    """Active-refinement history: error metric vs training-set size, one line per surrogate."""
    fig, axes = _new(height=3.2)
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
    ax.set_xlabel(_label("training points", "1"), fontsize=10)
    ax.set_ylabel(_label(*ylabel), fontsize=10)
    ax.legend(fontsize=7, frameon=False, ncol=2)
    return fig


def residual_bars(residuals: Mapping[str, Mapping[str, float]], *, xlabel: str) -> Figure:
    """Relative residual per target (``residuals[species][target]``), one colour per species."""
    targets = sorted({t for r in residuals.values() for t in r})
    names = list(residuals)
    fig, axes = _new(height=0.45 * max(len(targets), 1) * max(len(names), 1) ** 0.5 + 1.6)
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
    fig, axes = _new(ncols=len(fronts), width=3.4 * len(fronts), height=3.4)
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
        ax.set_xlabel(_label(*xlabel), fontsize=10)
        ax.set_ylabel(_label(*ylabel), fontsize=10)
    axes[0, 0].legend(fontsize=7, frameon=False)
    if points is not None:
        fig.colorbar(points, ax=list(axes.flat)).set_label(_label(*colour), fontsize=9)
    return fig


def placeholder(message: str) -> Figure:
    """A small figure that only says ``message`` (keeps a declared figure file)."""
    fig, axes = _new(width=4.0, height=1.2)
    axes[0, 0].axis("off")
    axes[0, 0].text(0.5, 0.5, message, ha="center", va="center")
    return fig
