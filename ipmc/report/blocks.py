"""The blocks a section is made of, number formatting, and table cells with provenance.

A :class:`Section` is a title, an ordered list of blocks (:class:`Paragraph`, :class:`Table`,
:class:`Figure`, :class:`Note`, :class:`Preformatted`) and, when its inputs are disabled or
missing, a ``note`` that replaces the body ("left out: ..."). The template renders the blocks;
nothing writes HTML by hand.

One source of truth: a number in a table is read from a study file, never recomputed beyond
picking an index, a unit conversion or a quantile along ``sample``. Such a cell
(:func:`value_cell`, :func:`json_cell`) carries its provenance as ``data-source`` (JSON: the
file relative to the report, the variable and integer ``isel`` index or the JSON key path, the
file's unit ``units``, the display unit ``to`` and an optional ``reduce``) and its
full-precision value in the file's unit as ``data-value``; the tests re-read cells from the
files independently of this package.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ipmc.report.figures import FigureImage
from ipmc.report.reader import Study
from ipmc.report.units import canonical_unit, convert, display_unit

__all__ = [
    "Cell",
    "Figure",
    "Note",
    "Paragraph",
    "Preformatted",
    "Section",
    "Table",
    "fmt",
    "json_cell",
    "number_cell",
    "text",
    "value_cell",
]


@dataclass
class Cell:
    """One table cell: display text, optional provenance (JSON) and full-precision value.

    ``muted``: the number is shown greyed (class ``muted``) because it is not a result (e.g. a
    surrogate's index that failed its checks); the row says why.
    """

    text: str
    source: str | None = None
    value: float | None = None
    numeric: bool = False
    muted: bool = False


@dataclass
class Table:
    id: str
    caption: str
    header: list[str]
    rows: list[list[Cell]]
    kind: str = "table"


@dataclass
class Figure:
    id: str
    caption: str
    image: FigureImage
    kind: str = "figure"

    @property
    def uri(self) -> str:
        return self.image.uri


@dataclass
class Paragraph:
    text: str
    kind: str = "paragraph"


@dataclass
class Note:
    """An inline "left out: ..." message (part of a section is missing)."""

    text: str
    kind: str = "note"


@dataclass
class Preformatted:
    text: str
    kind: str = "pre"


@dataclass
class Section:
    id: str
    title: str
    blocks: list = field(default_factory=list)
    note: str | None = None

    @property
    def figures(self) -> list[Figure]:
        return [b for b in self.blocks if isinstance(b, Figure)]

    @property
    def paragraphs(self) -> list[str]:
        """The text of every paragraph, in order (what the tests read)."""
        return [b.text for b in self.blocks if isinstance(b, Paragraph)]


def fmt(value, sig: int = 3) -> str:
    """``value`` with ``sig`` significant digits, plain notation for 1e-3 <= |x| < 1e5."""
    if value is None:
        return "–"
    try:
        x = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(x):
        return "n/a" if math.isnan(x) else ("∞" if x > 0 else "−∞")
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e5:
        digits = max(sig - 1 - math.floor(math.log10(abs(x))), 0)
        if digits > 0:  # rounding may carry into the next decade: 0.99996 -> 1.00, not 1.000
            digits = max(sig - 1 - math.floor(math.log10(abs(round(x, digits)))), 0)
        return f"{x:.{digits}f}"
    return f"{x:.{sig - 1}e}"


def text(value) -> Cell:
    """A text cell ("–" for None)."""
    return Cell("–" if value is None else str(value))


def number_cell(value, sig: int = 3) -> Cell:
    """A numeric cell without a file behind it (a coordinate value, a timing)."""
    return Cell(fmt(value, sig), None, None if value is None else float(value), True)


def value_cell(
    study: Study,
    key: str,
    var: str,
    isel: Mapping[str, int] | None = None,
    *,
    to: str | None = None,
    quantile: tuple[float, str] | None = None,
    sig: int = 3,
) -> Cell:
    """A cell holding ``study.datasets[key][var].isel(isel)``, converted to unit ``to`` (by
    default the report's unit of the file's, :func:`~ipmc.report.units.display_unit`: N is
    shown in mN, W in mW, rad in deg).

    ``quantile = (q, dim)`` reduces the selection to its ``q`` quantile along ``dim`` (the
    Monte-Carlo cube's ``sample``), non-finite values excluded.
    """
    ds = study.datasets[key]
    isel = {k: int(v) for k, v in (isel or {}).items()}
    da = ds[var].isel(isel)
    if quantile is not None:
        vals = np.asarray(da.values, dtype=float).ravel()
        vals = vals[np.isfinite(vals)]
        raw = float(np.quantile(vals, quantile[0])) if vals.size else math.nan
    else:
        raw = float(da.values)
    unit = canonical_unit(ds[var].attrs.get("units", ""))
    to = to or display_unit(unit)
    shown = float(convert(raw, unit, to))
    source = {"file": study.rel(key), "var": var, "isel": isel, "units": unit, "to": to or unit}
    if quantile is not None:
        source["reduce"] = {"quantile": quantile[0], "dim": quantile[1]}
    return Cell(fmt(shown, sig), json.dumps(source, sort_keys=True), raw, True)


def json_cell(
    study: Study,
    key: str,
    path: Sequence,
    *,
    to: str | None = None,
    unit: str | None = None,
    sig: int = 3,
) -> Cell:
    """A cell holding ``study.documents[key][path[0]][path[1]]...`` (in ``unit``), converted to
    ``to`` (by default the report's unit of ``unit``, as :func:`value_cell`); a value that is
    not a number becomes a text cell."""
    obj = study.documents[key]
    for p in path:
        obj = obj[p]
    if isinstance(obj, bool) or not isinstance(obj, int | float):
        return Cell(str(obj) if obj is not None else "–")
    raw = float(obj)
    to = to or (display_unit(unit) if unit else None)
    shown = float(convert(raw, unit, to)) if to else raw
    source = {
        "file": study.rel(key),
        "json": list(path),
        "units": unit or "",
        "to": to or unit or "",
    }
    return Cell(fmt(shown, sig), json.dumps(source, sort_keys=True), raw, True)
