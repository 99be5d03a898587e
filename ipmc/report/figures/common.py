"""What every figure of the report shares (matplotlib, Agg backend): the species' colours and
labels, the axis labels with units, the figure frame, the PNG encoding, and the line and
parity-panel helpers that several sections draw with.

House rules: one colour per species, by its place in :data:`ipmc.seed.SPECIES`
(:data:`SPECIES_COLOURS`); every axis carries its unit (:func:`axis_label`); figures are drawn
at :data:`DPI` so that they are legible at 100 % zoom without being large files. Every figure
function takes plain arrays (already in display units) and returns a
:class:`matplotlib.figure.Figure`; :func:`encode` turns it into a :class:`FigureImage`.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Mapping
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ipmc.report.units import FORBIDDEN_UNITS, canonical_unit, display_unit
from ipmc.seed import SPECIES, SPECIES_LABELS

__all__ = [
    "DPI",
    "PALETTE",
    "SPECIES_COLOURS",
    "FigureImage",
    "axis_label",
    "encode",
    "few_ticks",
    "grouped_lines",
    "hide_empty",
    "new_figure",
    "parity_panel",
    "placeholder",
    "species_by_target",
    "species_colour",
    "species_label",
    "species_lines",
]

DPI = 110
"""Resolution of the inline PNGs [dots per inch]: 6.4 in wide -> 704 px, sharp at 100 %."""

MAX_WIDTH_IN = 9.8
"""Widest figure [in]: 9.8 in at :data:`DPI` is 1078 px, inside the report's 1082 px text
column (``main`` 1120 px less its padding), so the browser shows every figure at its natural
size, never scaled down (tests/unit/test_report_figures.py)."""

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


def new_figure(ncols: int = 1, nrows: int = 1, width: float = 6.4, height: float = 3.6, **kw):
    """A figure of ``nrows`` x ``ncols`` panels (``axes`` a 2-D array), ``width`` x ``height``
    [in] (the width at most :data:`MAX_WIDTH_IN`), constrained layout, light grid, small tick
    labels."""
    width = min(width, MAX_WIDTH_IN)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(width, height), squeeze=False, layout="constrained", **kw
    )
    for ax in axes.flat:
        ax.grid(True, alpha=0.3, linewidth=0.6)
        ax.tick_params(labelsize=9)
    return fig, axes


def axis_label(text: str, unit: str | None) -> str:
    """``"text [unit]"`` with the unit in its display form, ``"text [-]"`` without one.

    A unit the report does not show numbers in (N, W, rad:
    :data:`~ipmc.report.units.FORBIDDEN_UNITS`) is a ValueError: the caller converts to mN,
    mW, deg first (:func:`~ipmc.report.units.display_unit`)."""
    unit = canonical_unit(unit)
    if unit in FORBIDDEN_UNITS:
        raise ValueError(
            f"axis {text!r} in {unit!r}: the report shows forces in mN, power in mW and angles "
            f"in deg; convert the values to {display_unit(unit)!r} first"
        )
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
    fig, axes = new_figure(ncols=n, width=6.4 if n == 1 else 3.3 * n, height=3.4)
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
        ax.set_xlabel(axis_label(*xlabel), fontsize=10)
        ax.set_ylabel(axis_label(*ylabel), fontsize=10)
        if logy:
            ax.set_yscale("log")
        ax.legend(fontsize=8, frameon=False)
    if title and not separate:
        axes[0, 0].set_title(title, fontsize=10)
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
    fig, axes = new_figure(ncols=len(names), width=3.3 * len(names), height=3.3)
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
        ax.set_xlabel(axis_label(*xlabel), fontsize=10)
        ax.legend(fontsize=7.5, frameon=False)
    axes[0, 0].set_ylabel(axis_label(*ylabel), fontsize=10)
    return fig


def species_by_target(entries: Mapping[tuple[str, str], object]):
    """One row per species and one column per target of ``entries[(species, target)]``:
    ``(species, targets, fig, axes)``."""
    species = list(dict.fromkeys(k[0] for k in entries))
    targets = list(dict.fromkeys(k[1] for k in entries))
    fig, axes = new_figure(
        ncols=len(targets),
        nrows=len(species),
        width=2.9 * len(targets) + 0.4,
        height=2.6 * len(species) + 0.3,
    )
    return species, targets, fig, axes


def parity_panel(ax, name: str, target: str, values, labels: tuple[str, str], unit: str) -> None:
    """The diagonal over the range of ``values``, the title and the axis labels of one panel."""
    both = np.concatenate([np.ravel(np.asarray(v, dtype=float)) for v in values])
    both = both[np.isfinite(both)]
    if both.size:
        ax.plot([both.min(), both.max()], [both.min(), both.max()], color="0.3", lw=0.8)
    ax.set_title(f"{species_label(name)}: {target.replace('_', ' ')}", fontsize=8.5, style="italic")
    ax.set_xlabel(axis_label(labels[0], unit), fontsize=8.5)
    ax.set_ylabel(axis_label(labels[1], unit), fontsize=8.5)
    ax.tick_params(labelsize=7.5)
    few_ticks(ax)


def few_ticks(ax, n: int = 3) -> None:
    """At most ``n`` + 1 ticks per axis with short labels (scientific offset for tiny or huge
    numbers), so that the tick labels of a small panel never run together."""
    from matplotlib.ticker import MaxNLocator

    for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
        if axis.get_scale() != "linear":
            continue
        axis.set_major_locator(MaxNLocator(nbins=n, min_n_ticks=2))
        ax.ticklabel_format(axis=name, style="sci", scilimits=(-2, 3), useOffset=False)


def hide_empty(axes) -> None:
    """Hide the panels that hold no data."""
    for ax in axes.flat:
        if not ax.has_data():
            ax.set_visible(False)


def placeholder(message: str) -> Figure:
    """A small figure that only says ``message`` (keeps a declared figure file)."""
    fig, axes = new_figure(width=4.0, height=1.2)
    axes[0, 0].axis("off")
    axes[0, 0].text(0.5, 0.5, message, ha="center", va="center")
    return fig
