"""The seven sections of the study report, one function each.

Every section function takes the loaded :class:`Study` and returns a :class:`Section`: a title,
an ordered list of blocks (:class:`Paragraph`, :class:`Table`, :class:`Figure`,
:class:`Preformatted`) and, when its inputs are disabled or missing, a ``note`` that replaces
the body ("left out: ..."). Templates render the blocks; nothing here writes HTML by hand.

One source of truth: a number shown in a table is read from a study file, never recomputed
beyond picking an index, a unit conversion or a quantile along ``sample``. Each such cell carries
its provenance as ``data-source`` (JSON: file relative to the report, variable, integer
``isel`` index or JSON key path, the display unit ``to`` and an optional ``reduce``) and its
full-precision value in the file's units as ``data-value``; ``tests/unit`` re-reads a sample
of cells from the files. The names of the files' variables and dimensions are mapped in one
place, :data:`NAMES`, so that a renamed variable is a one-line change.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from ipmc.report import figures as F

# --------------------------------------------------------------------------------------------
# the variable-name mapping (the one place to adapt when a study file changes its names)
# --------------------------------------------------------------------------------------------

NAMES: dict[str, tuple[str, ...]] = {
    # dimensions / coordinates
    "species": ("species",),
    "frequency": ("frequency", "f"),
    "voltage": ("voltage", "voltage_amplitude"),
    "pitch": ("pitch", "pitch_angle", "theta_a"),
    "speed": ("speed", "flight_speed", "U"),
    "method": ("method", "integration", "aero_method"),
    "sample": ("sample",),
    "mode": ("mode",),
    "span": ("span_fraction", "x_over_L", "position", "x"),
    "input": ("input", "parameter"),
    "target": ("target", "output"),
    "index": ("index",),
    "statistic": ("statistic",),
    # frequency response
    "tip_deflection": ("tip_deflection_amplitude", "tip_deflection", "W_tip"),
    "flapping_angle": ("flapping_angle", "flapping_angle_amplitude"),
    "natural_frequency": ("natural_frequency", "natural_frequencies"),
    "mode_shape": ("mode_shape", "mode_shapes"),
    "operating_frequency": ("operating_frequency", "flapping_frequency", "frequency"),
    "validation_tip_deflection": ("validation_tip_deflection", "validation_beam_tip_deflection"),
    # forces
    "lift": ("lift", "lift_mean", "mean_lift"),
    "thrust": ("thrust", "thrust_mean", "mean_thrust"),
    "net_lift": ("net_lift_pair", "net_lift"),
    "wing_mass": ("wing_mass", "mass"),
    "valid": ("valid",),
    # sensitivity
    "S1": ("S1",),
    "S1_conf": ("S1_conf",),
    "ST": ("ST",),
    "ST_conf": ("ST_conf",),
    "sobol_direct": ("direct",),
    "sobol_direct_conf": ("direct_conf",),
    "sobol_surrogate": ("surrogate",),
    "sobol_surrogate_conf": ("surrogate_conf",),
    "mu_star": ("mu_star", "morris_mu_star"),
    "sigma": ("sigma", "morris_sigma"),
    # surrogate test sets
    "y_true": ("y_true", "y_test", "solver"),
    "y_pred": ("y_pred", "mean", "prediction"),
    "y_std": ("y_std", "std", "prediction_std"),
}
"""Logical name -> candidate names in the files, first match wins."""

# Which config key switches each study (``config[key]["enabled"]`` or ``config["studies"][key]``).
STUDY_KEYS: dict[str, str] = {
    "frequency_response": "frequency_response",
    "operating_grid": "operating_grid",
    "monte_carlo": "monte_carlo",
    "uncertainty": "monte_carlo",
    "sensitivity": "sensitivity",
    "surrogates": "surrogates",
    "calibration": "calibration",
    "reproduction": "reproduction",
}

SEED_VALUES = {
    # model.md section 5, used only to mark the seed's points on the figures (the reproduction
    # table's numbers come from the reproduction file).
    "peak_frequency_hz": {
        "aeshna_multicolor": 21.0,
        "anax_parthenope_julius": 10.8,
        "sympetrum_frequens": 8.4,
    },
    "peak_tip_deflection_mm": {
        "aeshna_multicolor": 1.12,
        "anax_parthenope_julius": 5.98,
        "sympetrum_frequens": 12.54,
    },
    "flapping_angle_deg": {
        "aeshna_multicolor": 2.0,
        "anax_parthenope_julius": 8.0,
        "sympetrum_frequens": 12.0,
    },
    "best_pitch_deg": {
        "aeshna_multicolor": 7.5,
        "anax_parthenope_julius": 7.6,
        "sympetrum_frequens": 7.7,
    },
    "max_lift": {
        "aeshna_multicolor": (7.1, 0.06),
        "anax_parthenope_julius": (5.1, 0.99),
        "sympetrum_frequens": (4.0, 1.16),
    },
    "thrust_n": {
        "aeshna_multicolor": 0.008,
        "anax_parthenope_julius": 0.01,
        "sympetrum_frequens": 0.007,
    },
    "validation_resonance_hz": 16.0,
}

SECTION_TITLES = {
    "summary": "1. Summary",
    "reproduction": "2. Reproduction of the seed",
    "comparison": "3. The three-species comparison extended",
    "sensitivity": "4. Sensitivity",
    "surrogate": "5. Surrogate audit",
    "calibration": "6. Calibration",
    "provenance": "7. Provenance",
}


DIM_KEYS = frozenset(
    {
        "species",
        "frequency",
        "voltage",
        "pitch",
        "speed",
        "method",
        "sample",
        "mode",
        "span",
        "input",
        "target",
        "index",
        "statistic",
    }
)


def pick(ds: xr.Dataset | None, key: str) -> str | None:
    """The name under which logical ``key`` appears in ``ds``.

    Dimension keys (:data:`DIM_KEYS`) match dimensions and coordinates, the others data
    variables only (the operating grid's ``frequency`` variable is not the frequency axis).
    """
    if ds is None:
        return None
    for name in NAMES.get(key, (key,)):
        if key in DIM_KEYS:
            if name in ds.dims or name in ds.coords:
                return name
        elif name in ds.data_vars:
            return name
    return None


# --------------------------------------------------------------------------------------------
# blocks
# --------------------------------------------------------------------------------------------


@dataclass
class Cell:
    """One table cell: display text, optional provenance (JSON) and full-precision value."""

    text: str
    source: str | None = None
    value: float | None = None
    numeric: bool = False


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
    image: F.FigureImage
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


# --------------------------------------------------------------------------------------------
# the loaded study
# --------------------------------------------------------------------------------------------


@dataclass
class Study:
    """Everything the report reads, loaded in memory, with the path of each file.

    ``datasets`` maps a file key (``"operating_grid"``, ``"uncertainty/anax..."``) to an
    :class:`xarray.Dataset`, ``documents`` to a parsed JSON document; ``paths`` maps the same
    keys to the file paths, ``missing`` lists requested inputs whose file did not exist.
    """

    config: Mapping
    report_dir: Path
    datasets: dict[str, xr.Dataset] = field(default_factory=dict)
    documents: dict[str, object] = field(default_factory=dict)
    paths: dict[str, Path] = field(default_factory=dict)
    benchmarks: dict[str, dict] = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)
    missing: list[str] = field(default_factory=list)

    def ds(self, key: str) -> xr.Dataset | None:
        return self.datasets.get(key)

    def keyed(self, prefix: str) -> dict[str, str]:
        """``{name: key}`` for the per-species files ``prefix/name``."""
        return {
            k.split("/", 1)[1]: k
            for k in {**self.datasets, **self.documents}
            if k.startswith(prefix + "/")
        }

    def rel(self, key: str) -> str:
        """Path of file ``key`` relative to the report folder (for ``data-source``)."""
        return Path(os.path.relpath(self.paths[key], self.report_dir)).as_posix()

    def shown_path(self, key: str) -> str:
        """Path of file ``key`` as shown to the reader (relative to the working directory)."""
        path = Path(self.paths[key])
        try:
            return path.resolve().relative_to(Path.cwd().resolve()).as_posix()
        except ValueError:
            return path.as_posix()

    def enabled(self, study: str) -> bool:
        """Whether the config enables ``study`` (a section's inputs); unknown studies: True."""
        key = STUDY_KEYS.get(study, study)
        block = self.config.get(key)
        if isinstance(block, Mapping) and "enabled" in block:
            return bool(block["enabled"])
        studies = self.config.get("studies")
        if isinstance(studies, Mapping) and key in studies:
            val = studies[key]
            return bool(val.get("enabled", True) if isinstance(val, Mapping) else val)
        return True


def left_out(study: Study, section_id: str, needs: Sequence[str]) -> str | None:
    """The note of a section whose required inputs are disabled or missing, else None."""
    disabled = [n for n in needs if not study.enabled(n)]
    if disabled:
        names = ", ".join(STUDY_KEYS.get(n, n) for n in disabled)
        return f"left out: study {names} is disabled in the config"
    absent = [
        n
        for n in needs
        if n not in study.datasets and n not in study.documents and not study.keyed(n)
    ]
    if absent:
        return f"left out: input {', '.join(absent)} was not produced by this run"
    return None


# --------------------------------------------------------------------------------------------
# numbers
# --------------------------------------------------------------------------------------------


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
        return f"{x:.{digits}f}"
    return f"{x:.{sig - 1}e}"


def _unit(ds: xr.Dataset, var: str) -> str:
    return F.canonical_unit(ds[var].attrs.get("units", ""))


def value_cell(
    study: Study,
    key: str,
    var: str,
    isel: Mapping[str, int] | None = None,
    *,
    to: str | None = None,
    reduce: Mapping | None = None,
    sig: int = 3,
) -> Cell:
    """A cell holding ``study.datasets[key][var].isel(isel)`` (optionally reduced), converted.

    ``reduce`` is ``{"quantile": q, "dim": d}`` or ``{"p_positive": d}``; invalid points
    (``valid`` False, non-finite values) are excluded from a reduction.
    """
    ds = study.datasets[key]
    isel = {k: int(v) for k, v in (isel or {}).items()}
    da = ds[var].isel(isel)
    if reduce:
        vals = np.asarray(da.values, dtype=float).ravel()
        vals = vals[np.isfinite(vals)]
        if "quantile" in reduce:
            raw = float(np.quantile(vals, reduce["quantile"])) if vals.size else math.nan
        else:
            raw = float(np.mean(vals > 0)) if vals.size else math.nan
    else:
        raw = float(da.values)
    unit = _unit(ds, var)
    scaled = to is not None and not (reduce and "p_positive" in reduce)
    shown = float(F.convert(raw, unit, to)) if scaled else raw
    source = {"file": study.rel(key), "var": var, "isel": isel, "units": unit, "to": to or unit}
    if reduce:
        source["reduce"] = dict(reduce)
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
    """A cell holding ``study.documents[key][path[0]][path[1]]...``, converted to ``to``."""
    obj = study.documents[key]
    for p in path:
        obj = obj[p]
    if isinstance(obj, bool) or not isinstance(obj, int | float):
        return Cell(str(obj) if obj is not None else "–")
    raw = float(obj)
    shown = float(F.convert(raw, unit, to)) if to else raw
    source = {
        "file": study.rel(key),
        "json": list(path),
        "units": unit or "",
        "to": to or unit or "",
    }
    return Cell(fmt(shown, sig), json.dumps(source, sort_keys=True), raw, True)


def text(value) -> Cell:
    return Cell("–" if value is None else str(value))


def _index(ds: xr.Dataset, dim_key: str, value, unit: str | None = None) -> int | None:
    """Index of the coordinate value of logical dim ``dim_key`` nearest to ``value``.

    ``unit`` is the unit of ``value``; the coordinate's ``units`` attribute is honoured
    (a pitch of 6.5 deg finds 0.1134 rad). Strings match exactly (after species_key).
    """
    name = pick(ds, dim_key)
    if name is None or name not in ds.dims:
        return None
    coord = ds[name]
    if coord.dtype.kind in "USO":
        labels = [F.species_key(v) for v in coord.values.tolist()]
        key = F.species_key(value)
        return labels.index(key) if key in labels else None
    target = float(F.convert(value, unit, coord.attrs.get("units", unit))) if unit else value
    return int(np.nanargmin(np.abs(coord.values.astype(float) - target)))


def _coord(ds: xr.Dataset, dim_key: str, to: str | None = None) -> np.ndarray:
    name = pick(ds, dim_key)
    c = ds[name]
    return F.convert(c.values, c.attrs.get("units", ""), to) if to else c.values.astype(float)


def _species(ds: xr.Dataset) -> list[str]:
    name = pick(ds, "species")
    if name is None or name not in ds.dims:
        return []
    return [str(s) for s in ds[name].values.tolist()]


def _line(
    ds: xr.Dataset, var: str, fixed: Mapping[str, int], to: str | None, free: str | None = None
) -> np.ndarray:
    """``ds[var]`` along dim ``free`` at integer indices ``fixed`` (any other dim at index 0),
    in unit ``to``, with invalid points (``valid`` False) masked as NaN."""
    da = ds[var]
    sel = {k: int(v) for k, v in fixed.items() if k in da.dims}
    sel.update({d: 0 for d in da.dims if d not in sel and d != free})
    valid = pick(ds, "valid")
    da = da.isel(sel)
    if valid is not None and valid != var:
        m = ds[valid].isel({k: v for k, v in sel.items() if k in ds[valid].dims})
        da = da.where(m.astype(bool))
    return F.convert(da.values, ds[var].attrs.get("units", ""), to)


def _fill(ds: xr.Dataset, var: str, isel: Mapping[str, int]) -> dict[str, int]:
    """``isel`` completed with index 0 for every other dimension of ``ds[var]``."""
    out = {k: int(v) for k, v in isel.items() if k in ds[var].dims}
    out.update({d: 0 for d in ds[var].dims if d not in out})
    return out


# --------------------------------------------------------------------------------------------
# shared selections
# --------------------------------------------------------------------------------------------


def _report_setting(study: Study, key: str, default):
    block = study.config.get("report")
    if isinstance(block, Mapping) and key in block:
        return block[key]
    return default


def operating_selection(study: Study, ds: xr.Dataset, **override) -> dict[str, int]:
    """Indices of "the seed's conditions" in ``ds``: method section75, 1 V, pitch 6.5 deg,
    3 m/s (nearest grid values; ``config['report']`` may change them); ``override`` maps a
    logical dim to a value in the default unit or to None (leave the dim free)."""
    wants = {
        "method": (_report_setting(study, "method", "section75"), None),
        "voltage": (_report_setting(study, "voltage", 1.0), "V"),
        "pitch": (_report_setting(study, "pitch", 6.5), "deg"),
        "speed": (_report_setting(study, "speed", 3.0), "m/s"),
    }
    for k, v in override.items():
        wants[k] = (v, wants[k][1])
    out = {}
    for dim, (value, unit) in wants.items():
        name = pick(ds, dim)
        if value is None or name is None or name not in ds.dims:
            continue
        idx = _index(ds, dim, value, unit)
        out[name] = 0 if idx is None else idx
    return out


def best_speed_index(study: Study, ds: xr.Dataset, species_index: int) -> dict[str, int]:
    """Indices of the maximum lift over speed at the operating selection (seed's Fig. 13)."""
    lift = pick(ds, "lift")
    sdim, udim = pick(ds, "species"), pick(ds, "speed")
    fixed = {sdim: species_index, **operating_selection(study, ds, speed=None)}
    line = _line(ds, lift, fixed, None, free=udim)
    if udim in ds[lift].dims and np.isfinite(line).any():
        fixed[udim] = int(np.nanargmax(line))
    return _fill(ds, lift, fixed)


def _selected(ds: xr.Dataset, isel: Mapping[str, int], key: str, unit: str | None = None):
    name = pick(ds, key)
    if name is None or name not in isel:
        return None
    v = ds[name].values[isel[name]]
    return float(F.convert(v, ds[name].attrs.get("units", ""), unit)) if unit else v


# --------------------------------------------------------------------------------------------
# 1. summary
# --------------------------------------------------------------------------------------------


def section_summary(study: Study) -> Section:
    """Per species: operating frequency, flapping angle, best lift, thrust there, net lift."""
    sec = Section("summary", SECTION_TITLES["summary"])
    sec.note = left_out(study, "summary", ["operating_grid"])
    if sec.note:
        return sec
    og = study.ds("operating_grid")
    unc = study.keyed("uncertainty")
    header = [
        "species",
        "operating frequency [Hz]",
        "flapping angle [deg]",
        "best lift per wing [gf]",
        "at speed [m/s]",
        "thrust there [N]",
        "net lift of a pair, median [gf]",
        "5 % [gf]",
        "95 % [gf]",
        "P(net lift > 0)",
    ]
    rows, facts, best = [], {}, {}
    lift, thrust, net = pick(og, "lift"), pick(og, "thrust"), pick(og, "net_lift")
    fvar, avar = pick(og, "operating_frequency"), pick(og, "flapping_angle")
    for i, name in enumerate(_species(og)):
        best = best_speed_index(study, og, i)
        row = [text(F.species_label(name))]
        row.append(
            value_cell(study, "operating_grid", fvar, _fill(og, fvar, best)) if fvar else text(None)
        )
        row.append(
            value_cell(study, "operating_grid", avar, _fill(og, avar, best), to="deg")
            if avar
            else text(None)
        )
        row.append(value_cell(study, "operating_grid", lift, best, to="gf"))
        speed = _selected(og, best, "speed", "m/s")
        row.append(Cell(fmt(speed), None, speed, True))
        row.append(
            value_cell(study, "operating_grid", thrust, _fill(og, thrust, best))
            if thrust
            else text(None)
        )
        key = unc.get(F.species_key(name)) or unc.get(name)
        net_cells, p_cell = _net_lift_uncertainty(study, key, og, best)
        if net_cells is None:
            net_cells, p_cell = _net_lift_from_cube(study, name, og, best)
        if net_cells is None:  # no Monte-Carlo study: the deterministic value, no band
            c = value_cell(study, "operating_grid", net, _fill(og, net, best), to="gf")
            net_cells, p_cell = [c, text("no Monte-Carlo study"), text(None)], text(None)
        row += [*net_cells, p_cell]
        rows.append(row)
        facts[name] = {
            "speed": speed,
            "lift": row[3].value,
            "median": net_cells[0].value,
            "p": p_cell.value,
        }
    sel = {
        k: _selected(og, best, k, u)
        for k, u in (("method", None), ("pitch", "deg"), ("voltage", "V"))
    }
    sec.blocks.append(
        Table(
            "summary-table",
            f"Operating point of each species ({sel['method']} method, pitch "
            f"{fmt(sel['pitch'])} deg, {fmt(sel['voltage'])} V): the first-mode resonance, "
            "the flapping angle there, and the best lift = the maximum over flight speed, as "
            "in the seed's Fig. 13. Net lift of a pair 2 (L - m g) from the Monte-Carlo study "
            "at the nearest sampled speed: median, 5 % and 95 % quantiles and the probability "
            "of a positive net lift.",
            header,
            rows,
        )
    )
    sec.blocks.insert(0, Paragraph(_conclusion(facts, sel["voltage"])))
    return sec


def _net_lift_uncertainty(study: Study, key: str | None, og: xr.Dataset, best: Mapping):
    """Cells (median, 5 %, 95 %) and P(>0) of the pair's net lift from an uncertainty file,
    at the operating-grid point ``best`` (nearest values of its method, voltage, pitch, speed)."""
    if key is None:
        return None, None
    ds = study.datasets[key]
    var, sdim = pick(ds, "net_lift"), pick(ds, "statistic")
    if var is None or sdim is None:
        return None, None
    isel = {}
    for dim, unit in (("method", None), ("voltage", "V"), ("pitch", "deg"), ("speed", "m/s")):
        value = _selected(og, best, dim, unit)
        name = pick(ds, dim)
        if value is not None and name in ds[var].dims:
            isel[name] = _index(ds, dim, value, unit) or 0
    labels = [str(s) for s in ds[sdim].values.tolist()]

    def stat(label):
        if label not in labels:
            return text(None)
        return value_cell(
            study, key, var, _fill(ds, var, {**isel, sdim: labels.index(label)}), to="gf"
        )

    pvar = f"{var}_p_positive"
    p = value_cell(study, key, pvar, _fill(ds, pvar, isel), sig=2) if pvar in ds else text(None)
    return [stat("q50"), stat("q05"), stat("q95")], p


def _net_lift_from_cube(study: Study, name: str, og: xr.Dataset, best: Mapping):
    """As :func:`_net_lift_uncertainty`, straight from the Monte-Carlo cube: quantiles and
    the fraction of positive values over ``sample`` (non-finite samples excluded)."""
    mc = study.ds("monte_carlo")
    var, smp = pick(mc, "net_lift"), pick(mc, "sample")
    i = _index(mc, "species", name) if mc is not None else None
    if var is None or smp is None or i is None:
        return None, None
    isel = {pick(mc, "species"): i}
    for dim, unit in (("method", None), ("voltage", "V"), ("pitch", "deg"), ("speed", "m/s")):
        value = _selected(og, best, dim, unit)
        dname = pick(mc, dim)
        if value is not None and dname in mc[var].dims:
            isel[dname] = _index(mc, dim, value, unit) or 0
    isel.update({d: 0 for d in mc[var].dims if d not in isel and d != smp})
    cells = [
        value_cell(study, "monte_carlo", var, isel, to="gf", reduce={"quantile": qq, "dim": smp})
        for qq in (0.5, 0.05, 0.95)
    ]
    p = value_cell(study, "monte_carlo", var, isel, reduce={"p_positive": smp}, sig=2)
    return cells, p


def _conclusion(facts: Mapping[str, Mapping], voltage) -> str:
    """The answer to "which wing suits which flight", from the table's numbers."""
    if not facts:
        return "No species in the operating grid."

    def finite(x):
        return x is not None and math.isfinite(x)

    fast = max(facts, key=lambda s: facts[s]["speed"] if finite(facts[s]["speed"]) else -1)
    slow = min(facts, key=lambda s: facts[s]["speed"] if finite(facts[s]["speed"]) else 1e9)
    carry = max(facts, key=lambda s: facts[s]["median"] if finite(facts[s]["median"]) else -1e9)
    parts = []
    for s, f in facts.items():
        p = f["p"]
        ptxt = f"P(net lift > 0) = {fmt(p, 2)}" if p is not None else "no uncertainty study"
        parts.append(
            f"{F.species_label(s)} lifts most at {fmt(f['speed'])} m/s ({fmt(_gf(f['lift']))} gf "
            f"per wing; net lift of a pair, median {fmt(_gf(f['median']))} gf, {ptxt})"
        )
    lifting = [
        F.species_label(s) for s, f in facts.items() if finite(f["median"]) and f["median"] > 0
    ]
    if not lifting:
        verdict = "No wing pair lifts its own weight"
    elif len(lifting) == 1:
        verdict = f"Only the {lifting[0]} pair lifts more than its own weight"
    else:
        verdict = f"The {' and '.join(lifting)} pairs lift more than their own weight"
    return (
        f"At {fmt(voltage)} V: " + "; ".join(parts) + f". {verdict} at this voltage. "
        f"{F.species_label(carry)} carries the largest payload, {F.species_label(fast)} suits "
        f"the fastest cruise and {F.species_label(slow)} the slowest flight. The seed concluded "
        "that the Anax parthenope julius and Sympetrum frequens wings are the attractive "
        "designs and that Aeshna multicolor needs about 5 V to lift itself (its Fig. 15); the "
        "table gives the project's numbers for the same comparison, with their uncertainty."
    )


def _gf(newton):
    return None if newton is None else float(F.convert(newton, "N", "gf"))


# --------------------------------------------------------------------------------------------
# 2. reproduction
# --------------------------------------------------------------------------------------------


def section_reproduction(study: Study) -> Section:
    """model.md section 5 seed vs project table, and the seed's Figs 4, 7, 8, 10-15 redrawn."""
    sec = Section("reproduction", SECTION_TITLES["reproduction"])
    if "reproduction" in study.documents:
        rows = study.documents["reproduction"]
        rows = rows.get("rows", rows) if isinstance(rows, Mapping) else rows
        table = []
        for i, r in enumerate(rows):
            table.append(
                [
                    text(r.get("quantity")),
                    text(F.species_label(r["species"]) if r.get("species") else "–"),
                    text(r.get("unit", "")),
                    json_cell(study, "reproduction", _rpath(study, i, "seed")),
                    json_cell(study, "reproduction", _rpath(study, i, "project")),
                    json_cell(study, "reproduction", _rpath(study, i, "ratio")),
                    text(r.get("note") or ""),
                ]
            )
        sec.blocks.append(
            Table(
                "reproduction-table",
                "Every number of the seed (model.md section 5) beside the project's; "
                "ratio = project / seed.",
                ["quantity", "species", "unit", "seed", "project", "ratio", "note"],
                table,
            )
        )
    else:
        sec.blocks.append(Note(left_out(study, "reproduction", ["reproduction"]) or ""))
    fr, og = study.ds("frequency_response"), study.ds("operating_grid")
    if fr is None:
        sec.blocks.append(Note(left_out(study, "r", ["frequency_response"]) or ""))
    else:
        sec.blocks += _frequency_figures(study, fr)
    if og is None:
        sec.blocks.append(Note(left_out(study, "r", ["operating_grid"]) or ""))
    else:
        sec.blocks += _operating_figures(study, og)
    return sec


def _rpath(study: Study, i: int, key: str) -> list:
    doc = study.documents["reproduction"]
    return ["rows", i, key] if isinstance(doc, Mapping) else [i, key]


VALIDATION = "validation_beam"


def _model_modes(study: Study, species: Sequence[str], n: int = 3):
    """Mode shapes and natural frequencies from the model (no cube stores them).

    ``ipmc.physics.structure`` with the config's material (``model.material``) and the seed's
    geometries (``ipmc.physics.geometry.SPECIES``); returns (x/L, {species: (n, x)}, {species:
    (n,)}).
    """
    from ipmc.physics.material import IPMC
    from ipmc.physics.structure import cantilever_modes, natural_frequencies
    from ipmc.seed import SPECIES

    material = (study.config.get("model") or {}).get("material") or {}
    mat = IPMC(**{k: float(v) for k, v in material.items()})
    modes = cantilever_modes(n)
    xi = np.linspace(0.0, 1.0, 81)
    shape = modes.shape(xi).T  # (mode, x)
    shape = shape / np.abs(shape[:, -1:])
    shapes, freqs = {}, {}
    for s in species:
        key = F.species_key(s)
        if key in SPECIES:
            shapes[s] = shape
            freqs[s] = np.asarray(natural_frequencies(SPECIES[key], mat, n))
    return xi, shapes, freqs


def _frequency_figures(study: Study, fr: xr.Dataset) -> list:
    out = []
    fdim, sdim = pick(fr, "frequency"), pick(fr, "species")
    f = _coord(fr, "frequency", "Hz")
    allsp = _species(fr)
    species = [s for s in allsp if F.species_key(s) != VALIDATION]
    w = pick(fr, "tip_deflection")
    vv = pick(fr, "validation_tip_deflection")
    beam = None
    if w and VALIDATION in [F.species_key(s) for s in allsp]:
        beam = _line(
            fr, w, {sdim: [F.species_key(s) for s in allsp].index(VALIDATION)}, "mm", free=fdim
        )
    elif vv:
        beam = _line(fr, vv, {}, "mm", free=fdim)
    if beam is not None:
        fig = F.species_lines(
            f,
            {VALIDATION: beam},
            xlabel=("frequency", "Hz"),
            ylabel=("tip deflection at 1 V", "mm"),
            logy=True,
        )
        ax = fig.axes[0]
        ax.axvline(SEED_VALUES["validation_resonance_hz"], color="0.4", ls=":", lw=1)
        ax.text(
            SEED_VALUES["validation_resonance_hz"],
            ax.get_ylim()[1],
            " seed: 16 Hz",
            va="top",
            fontsize=8,
        )
        out.append(
            Figure(
                "fig-04",
                "Seed Fig. 4: free tip deflection of the 38 x 3 x 0.3 mm "
                "validation beam at 1 V; dotted: the seed's 16 Hz resonance.",
                F.encode(fig),
            )
        )
    ms, fn = pick(fr, "mode_shape"), pick(fr, "natural_frequency")
    caption = "Seed Fig. 7: first three mode shapes and natural frequencies"
    try:
        if ms and fn:
            span = _coord(fr, "span")
            idx = {s: allsp.index(s) for s in species}
            shapes = {
                s: fr[ms].isel({sdim: i}).transpose(pick(fr, "mode"), ...).values[:3]
                for s, i in idx.items()
            }
            freqs = {s: fr[fn].isel({sdim: i}).values[:3] for s, i in idx.items()}
        else:
            span, shapes, freqs = _model_modes(study, species)
            caption += (
                " (clamped-free modes and f_n of ipmc.physics.structure with the config's "
                "material: the cubes hold no mode shapes)"
            )
        if shapes:
            out.append(
                Figure("fig-07", caption + ".", F.encode(F.mode_shapes(span, shapes, freqs)))
            )
    except (ImportError, TypeError, ValueError) as exc:
        out.append(Note(f"left out: Fig. 7 ({type(exc).__name__}: {exc})"))
    if w and species and fdim in fr[w].dims:
        curves = {s: _line(fr, w, {sdim: allsp.index(s)}, "mm", free=fdim) for s in species}
        marks = {
            s: (
                SEED_VALUES["peak_frequency_hz"].get(F.species_key(s), np.nan),
                SEED_VALUES["peak_tip_deflection_mm"].get(F.species_key(s), np.nan),
            )
            for s in species
        }
        fig = F.species_lines(
            f,
            curves,
            xlabel=("frequency", "Hz"),
            ylabel=("tip deflection at 1 V", "mm"),
            marks=marks,
            separate=True,
        )
        out.append(
            Figure(
                "fig-08",
                "Seed Fig. 8: tip deflection amplitude at 1 V; diamonds: the seed's peaks.",
                F.encode(fig),
            )
        )
        a = pick(fr, "flapping_angle")
        if a and fdim in fr[a].dims:
            angles = {s: _line(fr, a, {sdim: allsp.index(s)}, "deg", free=fdim) for s in species}
            how = ""
        else:
            from ipmc.seed import SPECIES

            angles = {
                s: np.rad2deg(np.arctan(curves[s] * 1e-3 / SPECIES[F.species_key(s)].length))
                for s in species
                if F.species_key(s) in SPECIES
            }
            how = " (atan(|W| / L_f) of the tip deflection above, L_f of ipmc.physics.geometry)"
        marks = {
            s: (
                SEED_VALUES["peak_frequency_hz"].get(F.species_key(s), np.nan),
                SEED_VALUES["flapping_angle_deg"].get(F.species_key(s), np.nan),
            )
            for s in angles
        }
        fig = F.species_lines(
            f,
            angles,
            xlabel=("frequency", "Hz"),
            ylabel=("flapping angle at 1 V", "deg"),
            marks=marks,
        )
        out.append(
            Figure(
                "fig-10",
                f"Seed Fig. 10: flapping angle at 1 V{how}; diamonds: the seed's values.",
                F.encode(fig),
            )
        )
    return out


def _operating_figures(study: Study, og: xr.Dataset) -> list:
    out = []
    species = _species(og)
    sdim = pick(og, "species")
    pdim, udim, vdim = pick(og, "pitch"), pick(og, "speed"), pick(og, "voltage")
    lift, thrust, net = pick(og, "lift"), pick(og, "thrust"), pick(og, "net_lift")
    v_txt = fmt(_selected(og, operating_selection(study, og), "voltage", "V"))
    if pdim in og.dims:
        at3 = operating_selection(study, og, pitch=None)
        u_txt = fmt(_selected(og, at3, "speed", "m/s"))
        pitch = _coord(og, "pitch", "deg")
        for fid, var, unit, label, seedfig in (
            ("fig-11", lift, "gf", "mean lift per wing", "11"),
            ("fig-12", thrust, "mN", "mean thrust per wing", "12"),
        ):
            if var is None:
                continue
            curves = {
                s: _line(og, var, {**at3, sdim: i}, unit, free=pdim) for i, s in enumerate(species)
            }
            marks = None
            if var == lift:
                marks = {
                    s: (
                        SEED_VALUES["best_pitch_deg"].get(F.species_key(s), np.nan),
                        float(np.nanmax(curves[s])) if np.isfinite(curves[s]).any() else np.nan,
                    )
                    for s in species
                }
            fig = F.species_lines(
                pitch, curves, xlabel=("pitch angle", "deg"), ylabel=(label, unit), marks=marks
            )
            fig.axes[0].axhline(0, color="0.3", lw=0.7)
            out.append(
                Figure(
                    fid,
                    f"Seed Fig. {seedfig}: {label} vs pitch at {u_txt} m/s, "
                    f"{v_txt} V"
                    + (
                        "; diamonds: the seed's pitch of maximum lift (at the project's maximum)."
                        if marks
                        else "."
                    ),
                    F.encode(fig),
                )
            )
    if udim in og.dims:
        sel = operating_selection(study, og, speed=None)
        p_txt = fmt(_selected(og, sel, "pitch", "deg"))
        speed = _coord(og, "speed", "m/s")
        for fid, var, unit, label, seedfig in (
            ("fig-13", lift, "gf", "mean lift per wing", "13"),
            ("fig-14", thrust, "N", "mean thrust per wing", "14"),
        ):
            if var is None:
                continue
            curves = {
                s: _line(og, var, {**sel, sdim: i}, unit, free=udim) for i, s in enumerate(species)
            }
            if var == lift:
                marks = {
                    s: SEED_VALUES["max_lift"].get(F.species_key(s), (np.nan, np.nan))
                    for s in species
                }
            else:
                marks = {
                    s: (
                        SEED_VALUES["max_lift"].get(F.species_key(s), (np.nan,))[0],
                        SEED_VALUES["thrust_n"].get(F.species_key(s), np.nan),
                    )
                    for s in species
                }
            fig = F.species_lines(
                speed, curves, xlabel=("flight speed", "m/s"), ylabel=(label, unit), marks=marks
            )
            fig.axes[0].axhline(0, color="0.3", lw=0.7)
            out.append(
                Figure(
                    fid,
                    f"Seed Fig. {seedfig}: {label} vs flight speed at pitch "
                    f"{p_txt} deg, {v_txt} V; diamonds: the seed's values.",
                    F.encode(fig),
                )
            )
        if net and vdim in og[net].dims:
            base = {k: v for k, v in sel.items() if k != vdim}
            volts = og[vdim].values
            wanted = _report_setting(study, "voltages", (1.0, 3.0, 5.0, 7.0))
            chosen = sorted({_index(og, "voltage", v, "V") for v in wanted} - {None})
            curves = {
                s: {
                    f"{fmt(volts[j])} V": _line(
                        og, net, {**base, sdim: i, vdim: j}, "gf", free=udim
                    )
                    for j in chosen
                }
                for i, s in enumerate(species)
            }
            fig = F.grouped_lines(
                speed,
                curves,
                xlabel=("flight speed", "m/s"),
                ylabel=("net lift of a pair", "gf"),
                group_label="",
                zero_line=True,
            )
            out.append(
                Figure(
                    "fig-15",
                    "Seed Fig. 15: net lift of a pair 2 (L - m g) vs flight "
                    f"speed at pitch {p_txt} deg, one line per voltage.",
                    F.encode(fig),
                )
            )
    return out


# --------------------------------------------------------------------------------------------
# 3. comparison extended
# --------------------------------------------------------------------------------------------


def section_comparison(study: Study) -> Section:
    """Monte-Carlo 5-95 % bands vs speed and vs voltage; section75 vs strip."""
    sec = Section("comparison", SECTION_TITLES["comparison"])
    unc = study.keyed("uncertainty")
    mc = study.ds("monte_carlo")
    names = list(unc) or (_species(mc) if mc is not None else [])
    note = None if names else left_out(study, "comparison", ["monte_carlo"])
    if note:
        sec.blocks.append(Note(note))
    for var_key, unit, label in (
        ("lift", "gf", "mean lift per wing"),
        ("thrust", "mN", "mean thrust per wing"),
        ("net_lift", "gf", "net lift of a pair"),
    ):
        for axis, xunit in (("speed", "m/s"), ("voltage", "V")):
            q, x, where = {}, None, ""
            for name in names:
                other = {axis: None}
                if axis == "voltage":  # at the species' best-lift speed
                    other["speed"] = _best_speed_of(study, name)
                got = _band_lines(study, name, var_key, axis, other, unit)
                if got is None:
                    continue
                q[name], x, where = got
                x = F.convert(x[0], x[1], xunit)
            if not q:
                continue
            fig = F.bands(
                x,
                q,
                xlabel=("flight speed" if axis == "speed" else "voltage", xunit),
                ylabel=(label, unit),
                zero_line=var_key != "lift",
            )
            extra = "" if axis == "speed" else ", at each species' best-lift speed"
            sec.blocks.append(
                Figure(
                    f"fig-mc-{var_key}-{axis}",
                    f"{label.capitalize()} vs {axis} ({where}{extra}): "
                    "median and 5-95 % band of the Monte-Carlo study.",
                    F.encode(fig),
                )
            )
    og = study.ds("operating_grid")
    mdim = pick(og, "method")
    if og is not None and mdim in og.dims and og.sizes[mdim] > 1:
        sel = operating_selection(study, og, speed=None, method=None)
        udim = pick(og, "speed")
        speed = _coord(og, "speed", "m/s")
        lift = pick(og, "lift")
        curves = {
            s: {
                str(m): _line(og, lift, {**sel, pick(og, "species"): i, mdim: j}, "gf", free=udim)
                for j, m in enumerate(og[mdim].values.tolist())
            }
            for i, s in enumerate(_species(og))
        }
        fig = F.grouped_lines(
            speed,
            curves,
            xlabel=("flight speed", "m/s"),
            ylabel=("mean lift per wing", "gf"),
            group_label="",
        )
        sec.blocks.append(
            Figure(
                "fig-methods",
                "Section75 (rigid flapping, strip at 75 % span, "
                "the seed's) vs strip (elastic shape, N strips) method: lift vs "
                "flight speed.",
                F.encode(fig),
            )
        )
        sec.blocks.append(_method_table(study, og))
    elif og is not None:
        sec.blocks.append(
            Paragraph(
                "The operating grid has a single aerodynamic method; the "
                "section75 vs strip comparison is left out."
            )
        )
    return sec


def _band_lines(study: Study, name: str, var_key: str, axis: str, other: Mapping, unit: str):
    """(q05, q50, q95) of ``var_key`` along ``axis`` for species ``name``, the axis values
    with their unit, and a description of the fixed conditions; from the species'
    uncertainty file, else straight from the Monte-Carlo cube (quantiles over ``sample``);
    None when neither has the variable along ``axis`` with 2+ values."""
    key = study.keyed("uncertainty").get(name)
    ds = study.datasets.get(key) if key else study.ds("monte_carlo")
    if ds is None:
        return None
    var, adim = pick(ds, var_key), pick(ds, axis)
    if var is None or adim not in ds[var].dims or ds.sizes[adim] < 2:
        return None
    fix = operating_selection(study, ds, **other)
    if key:
        sdim = pick(ds, "statistic")
        labels = [str(v) for v in ds[sdim].values.tolist()] if sdim else []
        if not {"q05", "q50", "q95"} <= set(labels):
            return None
        lines = tuple(
            _line(ds, var, {**fix, sdim: labels.index(lab)}, unit, free=adim)
            for lab in ("q05", "q50", "q95")
        )
    else:
        i = _index(ds, "species", name)
        smp = pick(ds, "sample")
        if i is None or smp is None:
            return None
        fix[pick(ds, "species")] = i
        da = ds[var].isel({k: v for k, v in fix.items() if k in ds[var].dims})
        da = da.isel({d: 0 for d in da.dims if d not in (adim, smp)}).transpose(smp, adim)
        vals = F.convert(da.values, ds[var].attrs.get("units", ""), unit)
        with np.errstate(all="ignore"):
            lines = tuple(np.nanquantile(vals, qq, axis=0) for qq in (0.05, 0.5, 0.95))
    rest = {k: v for k, v in fix.items() if k != adim}
    where = ", ".join(
        f"{k} {fmt(_selected(ds, rest, k, u))} {u}" if u else f"{k} {_selected(ds, rest, k)}"
        for k, u in (("method", None), ("pitch", "deg"), ("voltage", "V"))
        if pick(ds, k) in rest
    )
    return lines, (ds[adim].values, ds[adim].attrs.get("units", "")), where


def _best_speed_of(study: Study, name: str) -> float:
    og = study.ds("operating_grid")
    if og is None:
        return _report_setting(study, "speed", 3.0)
    i = _index(og, "species", name)
    best = best_speed_index(study, og, i if i is not None else 0)
    return _selected(og, best, "speed", "m/s")


def _method_table(study: Study, og: xr.Dataset) -> Table:
    mdim, lift, thrust = pick(og, "method"), pick(og, "lift"), pick(og, "thrust")
    methods = og[mdim].values.tolist()
    rows = []
    for i, name in enumerate(_species(og)):
        best = best_speed_index(study, og, i)
        row = [
            text(F.species_label(name)),
            Cell(fmt(_selected(og, best, "speed", "m/s")), None, None, True),
        ]
        for var, unit in ((lift, "gf"), (thrust, "mN")):
            for j, _m in enumerate(methods):
                row.append(value_cell(study, "operating_grid", var, {**best, mdim: j}, to=unit))
        rows.append(row)
    header = (
        ["species", "speed [m/s]"]
        + [f"lift {m} [gf]" for m in methods]
        + [f"thrust {m} [mN]" for m in methods]
    )
    return Table(
        "methods-table",
        "Both methods at each species' best-lift speed of the section75 method.",
        header,
        rows,
    )


# --------------------------------------------------------------------------------------------
# 4. sensitivity
# --------------------------------------------------------------------------------------------


def section_sensitivity(study: Study) -> Section:
    """Sobol S1/ST with intervals (solver and surrogate), Morris, maps as heat maps."""
    sec = Section("sensitivity", SECTION_TITLES["sensitivity"])
    sec.note = left_out(study, "sensitivity", ["sensitivity"])
    if sec.note:
        return sec
    files = study.keyed("sensitivity")
    per_species = {n: k for n, k in files.items() if not n.endswith("_maps")}
    maps = {n[: -len("_maps")]: k for n, k in files.items() if n.endswith("_maps")}
    rows = []
    mu, sg, mu_unit, inputs_m, mtarget = {}, {}, "", [], None
    for name, key in per_species.items():
        ds = study.datasets[key]
        tdim, idim = pick(ds, "target"), pick(ds, "input")
        inputs = [str(v) for v in ds[idim].values.tolist()]
        targets = [str(v) for v in ds[tdim].values.tolist()] if tdim else [""]
        primary = _primary_target(targets)
        ti = targets.index(primary)
        sides = _sobol_sides(ds, tdim, ti)
        if sides:
            fig = F.sobol_bars(inputs, sides, title=f"{F.species_label(name)}: {primary}")
            sec.blocks.append(
                Figure(
                    f"fig-sobol-{F.species_key(name)}",
                    f"Sobol first-order (S1) and total (ST) indices of "
                    f"{primary} for {F.species_label(name)}, with their "
                    "bootstrap confidence intervals; solver and surrogate side "
                    "by side.",
                    F.encode(fig),
                )
            )
        s1, st = pick(ds, "S1"), pick(ds, "ST")
        for t, target in enumerate(targets):
            for j, inp in enumerate(inputs):
                isel = {idim: j, **({tdim: t} if tdim else {})}
                row = [text(F.species_label(name)), text(target), text(inp)]
                for var in (s1, pick(ds, "S1_conf"), st, pick(ds, "ST_conf")):
                    row.append(value_cell(study, key, var, isel, sig=2) if var else text(None))
                sur = pick(ds, "sobol_surrogate")
                if sur:
                    xdim = pick(ds, "index")
                    idx = [str(v) for v in ds[xdim].values.tolist()]
                    for lab in ("S1", "ST"):
                        row.append(
                            value_cell(study, key, sur, {**isel, xdim: idx.index(lab)}, sig=2)
                            if lab in idx
                            else text(None)
                        )
                else:
                    row += [text(None), text(None)]
                rows.append(row)
        m, s = pick(ds, "mu_star"), pick(ds, "sigma")
        if m and s:
            mtarget = primary
            mu[name] = ds[m].isel({tdim: ti}).values if tdim else ds[m].values
            sg[name] = ds[s].isel({tdim: ti}).values if tdim else ds[s].values
            mu_unit = ds[m].attrs.get("units", "")
            inputs_m = inputs
    sec.blocks.append(
        Table(
            "sobol-table",
            "Sobol indices with bootstrap confidence half-widths "
            "(solver), and the surrogate's indices.",
            [
                "species",
                "output",
                "input",
                "S1",
                "± S1",
                "ST",
                "± ST",
                "S1 (surrogate)",
                "ST (surrogate)",
            ],
            rows,
        )
    )
    if mu:
        fig = F.morris(
            mu, sg, inputs_m, unit=mu_unit or "output units", title=f"Morris screening of {mtarget}"
        )
        sec.blocks.append(
            Figure(
                "fig-morris",
                f"Morris screening of {mtarget}: mean absolute "
                "elementary effect mu* vs its spread sigma (unit-cube steps).",
                F.encode(fig),
            )
        )
    for name, key in maps.items():
        ds = study.datasets[key]
        var = pick(ds, "ST")
        idim, vdim, udim = pick(ds, "input"), pick(ds, "voltage"), pick(ds, "speed")
        if not (var and idim and vdim and udim):
            continue
        da = ds[var].transpose(idim, vdim, udim, ...)
        extra = [d for d in da.dims if d not in (idim, vdim, udim)]
        da = da.isel({d: 0 for d in extra})
        grids = {str(inp): da.isel({idim: j}).values for j, inp in enumerate(ds[idim].values)}
        target = ds.attrs.get("target", "the output")
        fig = F.heatmaps(
            grids,
            _coord(ds, "speed", "m/s"),
            _coord(ds, "voltage", "V"),
            xlabel=("flight speed", "m/s"),
            ylabel=("voltage", "V"),
            title=f"{F.species_label(name)}: total Sobol index of {target}",
            cbar_label="ST [-]",
        )
        sec.blocks.append(
            Figure(
                f"fig-map-{F.species_key(name)}",
                f"Sensitivity map of {F.species_label(name)}: total Sobol index "
                f"of {target} per input over voltage and flight speed.",
                F.encode(fig),
            )
        )
    return sec


def _primary_target(targets: Sequence[str]) -> str:
    for want in NAMES["net_lift"] + NAMES["lift"]:
        if want in targets:
            return want
    return targets[0]


def _sobol_sides(ds: xr.Dataset, tdim: str | None, ti: int) -> dict:
    sel = {tdim: ti} if tdim else {}
    out = {}
    d, dc = pick(ds, "sobol_direct"), pick(ds, "sobol_direct_conf")
    s, sc = pick(ds, "sobol_surrogate"), pick(ds, "sobol_surrogate_conf")
    xdim = pick(ds, "index")
    if d and s and xdim:
        idx = [str(v) for v in ds[xdim].values.tolist()]
        for label, v, c in (("solver", d, dc), ("surrogate", s, sc)):
            out[label] = {
                k: (
                    ds[v].isel({**sel, xdim: idx.index(k)}).values,
                    ds[c].isel({**sel, xdim: idx.index(k)}).values if c else 0.0,
                )
                for k in ("S1", "ST")
            }
        return out
    s1, st = pick(ds, "S1"), pick(ds, "ST")
    if s1 and st:
        c1, ct = pick(ds, "S1_conf"), pick(ds, "ST_conf")
        out["solver"] = {
            "S1": (ds[s1].isel(sel).values, ds[c1].isel(sel).values if c1 else 0.0),
            "ST": (ds[st].isel(sel).values, ds[ct].isel(sel).values if ct else 0.0),
        }
    return out


# --------------------------------------------------------------------------------------------
# 5. surrogate audit
# --------------------------------------------------------------------------------------------


def section_surrogate(study: Study) -> Section:
    """Parity plots with predictive intervals, coverage, PIT, refinement history, flags."""
    sec = Section("surrogate", SECTION_TITLES["surrogate"])
    sec.note = left_out(study, "surrogate", ["surrogates"])
    if sec.note:
        return sec
    audits = {k.split("/", 1)[1]: k for k in study.documents if k.startswith("surrogates/")}
    rows, pit, hist, parity = [], {}, {}, {}
    for label, key in sorted(audits.items()):
        doc = study.documents[key]
        name, target = label.split("/", 1) if "/" in label else (label, "")
        target = str(doc.get("target", target))
        name = str((doc.get("meta") or {}).get("species", name))
        # ipmc.analysis.surrogate.save: the audit is nested under "audit"; a bare audit dict also
        # works
        nested = isinstance(doc.get("audit"), Mapping)
        audit = doc["audit"] if nested else doc
        base = ["audit"] if nested else []
        unit = doc.get("target_units") or audit.get("target_units") or doc.get("units")
        cov = audit.get("coverage") or {}
        row = [text(F.species_label(name)), text(target), text(audit.get("n_test"))]
        for k in ("r2", "rmse"):
            ok = audit.get(k) is not None
            row.append(json_cell(study, key, [*base, k], unit=unit) if ok else text(None))
        for level in ("0.5", "0.9", "0.95"):
            ck = next((c for c in cov if _same_level(c, level)), None)
            row.append(json_cell(study, key, [*base, "coverage", ck], sig=2) if ck else text(None))
        row.append(text(_flag_text(audit.get("flags"), audit.get("trusted"))))
        rows.append(row)
        if audit.get("pit") is not None:
            pit[f"{name}:{target}"] = np.asarray(audit["pit"], dtype=float)
        ref = doc.get("history") or audit.get("refinement") or doc.get("refinement") or []
        pts = [(r.get("n_train"), r.get("rmse")) for r in ref if isinstance(r, Mapping)]
        pts = [(n, e) for n, e in pts if n is not None and e is not None]
        if pts:
            hist[f"{name}:{target}"] = tuple(np.asarray(v, float) for v in zip(*pts, strict=True))
        test = audit.get("test") or {}
        y, mean = test.get("y", test.get("y_true")), test.get("mean", test.get("y_pred"))
        if y is not None and mean is not None:
            std = test.get("std", test.get("y_std"))
            parity[(name, target)] = (
                np.asarray(y, float),
                np.asarray(mean, float),
                None if std is None else np.asarray(std, float),
                unit or "",
            )
    sec.blocks.append(
        Table(
            "coverage-table",
            "Held-out validation of each surrogate: R², RMSE, "
            "empirical coverage of the 50/90/95 % predictive intervals, flags.",
            [
                "species",
                "target",
                "test points",
                "R²",
                "RMSE",
                "coverage 50 %",
                "coverage 90 %",
                "coverage 95 %",
                "flags",
            ],
            rows,
        )
    )
    if parity:
        sec.blocks.append(
            Figure(
                "fig-parity",
                "Parity of each surrogate on held-out solver points (one row per species, one "
                "column per target); bars: 90 % predictive intervals.",
                F.encode(F.parity_grid(parity)),
            )
        )
    if pit:
        sec.blocks.append(
            Figure(
                "fig-pit",
                "Calibration (PIT) of the predictive distributions: "
                "a flat histogram at density 1 means calibrated intervals.",
                F.encode(F.pit_histograms(pit)),
            )
        )
    if hist:
        sec.blocks.append(
            Figure(
                "fig-refinement",
                "Active-refinement history: held-out RMSE vs training-set size.",
                F.encode(F.refinement(hist, ylabel=("RMSE", "output units"))),
            )
        )
    return sec


def _flag_text(flags, trusted) -> str:
    """The raised flags of an audit (dict of bool / count / list, or a list of names)."""
    if isinstance(flags, Mapping):
        raised = []
        for k, v in flags.items():
            if isinstance(v, bool):
                if v:
                    raised.append(k)
            elif isinstance(v, int | float):
                if v:
                    raised.append(f"{k} = {fmt(v)}")
            elif v:
                raised.append(f"{k}: {', '.join(map(str, v))}")
    else:
        raised = [str(f) for f in flags or []]
    out = ", ".join(raised) if raised else "none"
    if trusted is not None:
        out += " (trusted)" if trusted else " (NOT trusted)"
    return out


def _same_level(key: str, level: str) -> bool:
    try:
        k = float(str(key).rstrip("%").replace("coverage_", ""))
    except ValueError:
        return False
    k = k / 100 if k > 1 else k
    return abs(k - float(level)) < 1e-9


# --------------------------------------------------------------------------------------------
# 6. calibration
# --------------------------------------------------------------------------------------------


def section_calibration(study: Study) -> Section:
    """Best-fit parameters with errors, residual per target, the consistency verdict.

    Reads ``ipmc.analysis.calibration.calibrate_seed``'s output: ``per_species.json`` =
    ``{species: result}`` and ``joint.json`` = the joint result (with ``by_group`` and
    ``verdict``); a result has ``parameters[name] = {value, se, se_status, at_bound, ...}``
    and ``targets[name] = {reported, model, ratio, residual, ...}``.
    """
    sec = Section("calibration", SECTION_TITLES["calibration"])
    keys = [k for k in ("calibration_per_species", "calibration_joint") if k in study.documents]
    if not keys:
        sec.note = left_out(study, "calibration", ["calibration"])
        return sec
    prow, rrow, resid = [], [], {}
    fits = []  # (key, label, path prefix, result)
    if "calibration_per_species" in study.documents:
        doc = study.documents["calibration_per_species"]
        pre = ["per_species"] if isinstance(doc.get("per_species"), Mapping) else []
        per = doc["per_species"] if pre else doc
        for name, res in per.items():
            if isinstance(res, Mapping) and "parameters" in res:
                fits.append(("calibration_per_species", name, [*pre, name], res))
    joint = None
    if "calibration_joint" in study.documents:
        doc = study.documents["calibration_joint"]
        pre = ["joint"] if isinstance(doc.get("joint"), Mapping) else []
        joint = doc["joint"] if pre else doc
        fits.append(("calibration_joint", "joint", pre, joint))
    for key, label, pre, res in fits:
        shown = "joint (all species)" if label == "joint" else F.species_label(label)
        for pname, p in (res.get("parameters") or {}).items():
            if not isinstance(p, Mapping):
                continue
            unit = _parameter_unit(pname)
            base = [*pre, "parameters", pname]
            se = p.get("se")
            prow.append(
                [
                    text(shown),
                    text(pname),
                    json_cell(study, key, [*base, "value"], unit=unit),
                    json_cell(study, key, [*base, "se"], unit=unit)
                    if isinstance(se, int | float)
                    else text(p.get("se_status", "–")),
                    text(unit),
                    text("yes" if p.get("at_bound") else "no"),
                ]
            )
        groups = res.get("by_group")
        if isinstance(groups, Mapping):
            items = [(g, [*pre, "by_group", g], t) for g, t in groups.items()]
        else:
            items = [(label, [*pre, "targets"], res.get("targets") or {})]
        for group, tpath, targets in items:
            for tname, t in targets.items():
                if not isinstance(t, Mapping):
                    continue
                row = [text(shown), text(F.species_label(group)), text(tname)]
                for item in ("reported", "model", "ratio", "residual"):
                    ok = isinstance(t.get(item), int | float)
                    row.append(json_cell(study, key, [*tpath, tname, item]) if ok else text(None))
                rrow.append(row)
                if label == "joint" and isinstance(t.get("residual"), int | float):
                    resid.setdefault(group, {})[tname] = float(t["residual"])
    if joint is not None:
        verdict = joint.get("verdict") or {}
        if isinstance(verdict, Mapping):
            cons = verdict.get("consistent_within_10pct")
            head = {True: "Consistent", False: "Not consistent"}.get(cons, "Verdict")
            extra = ""
            if isinstance(verdict.get("max_factor_off"), int | float):
                extra = (
                    f" One set of parameters misses the worst species "
                    f"({F.species_label(str(verdict.get('worst_group')))}) by a factor "
                    f"{fmt(verdict['max_factor_off'])}."
                )
            summary = verdict.get("summary") or verdict.get("text") or ""
            sec.blocks.append(
                Paragraph(
                    f"{head} (the seed's numbers under one set of parameters, within "
                    f"10 %): {summary}{extra}"
                )
            )
        else:
            sec.blocks.append(Paragraph(f"Verdict: {verdict}"))
    sec.blocks.append(
        Table(
            "calibration-parameters",
            "Best-fit parameters and their standard errors (delta method for log-scaled "
            "parameters; 'underdetermined' when there are no more targets than parameters).",
            ["fit", "parameter", "value", "standard error", "unit", "at a bound"],
            prow,
        )
    )
    sec.blocks.append(
        Table(
            "calibration-residuals",
            "Residual per target: the seed's reported value, the calibrated model's, their "
            "ratio and the weighted residual (log or relative, see ipmc.analysis.calibration).",
            ["fit", "species", "target", "reported", "model", "ratio", "residual"],
            rrow,
        )
    )
    if resid:
        sec.blocks.append(
            Figure(
                "fig-residuals",
                "Weighted residuals of the joint calibration per target and species.",
                F.encode(F.residual_bars(resid, xlabel="weighted residual [-]")),
            )
        )
    return sec


def _parameter_unit(name: str) -> str:
    try:
        from ipmc.study.design import PARAMETERS
    except ImportError:
        return ""
    p = PARAMETERS.get(name)
    return F.canonical_unit(getattr(p, "units", "")) if p is not None else ""


# --------------------------------------------------------------------------------------------
# 7. provenance
# --------------------------------------------------------------------------------------------


def section_provenance(study: Study) -> Section:
    """Config (rendered) and sha256, commit, versions, seeds, timings, the command."""
    sec = Section("provenance", SECTION_TITLES["provenance"])
    prov = study.provenance
    sec.blocks.append(Paragraph("Reproduce this study with:"))
    sec.blocks.append(Preformatted(prov.get("command", "")))
    if prov.get("command_ran"):
        sec.blocks.append(Paragraph("The command that ran: " + prov["command_ran"]))
    sec.blocks.append(
        Table(
            "provenance-table",
            "Run identity.",
            ["item", "value"],
            [
                [text("config file(s)"), text(prov.get("config_path", "–"))],
                [text("config sha256"), text(prov.get("config_sha256", "–"))],
                [text("git commit"), text(prov.get("git_commit", "–"))],
                [text("generated"), text(prov.get("generated", "–"))],
            ],
        )
    )
    sec.blocks.append(Preformatted(prov.get("config_yaml", "")))
    rows = []
    for key, ds in sorted(study.datasets.items()):
        a = ds.attrs
        if not any(k in a for k in ("seed", "config_sha256", "source")):
            continue
        rows.append(
            [
                text(study.shown_path(key)),
                text(a.get("seed", "–")),
                text(str(a.get("config_sha256", "–"))[:16]),
                text(a.get("source", "–")),
            ]
        )
    sec.blocks.append(
        Table(
            "seeds-table",
            "Seeds and provenance attributes of every study file "
            "(config sha256 shortened to 16 hex digits).",
            ["file", "seed", "config sha256", "source"],
            rows,
        )
    )
    if study.benchmarks:
        brows = []
        for rule, b in sorted(study.benchmarks.items()):
            brows.append(
                [
                    text(rule),
                    Cell(fmt(b.get("s"), 3), None, b.get("s"), True),
                    Cell(fmt(b.get("max_rss"), 3), None, b.get("max_rss"), True),
                    Cell(fmt(b.get("cpu_time"), 3), None, b.get("cpu_time"), True),
                    text(b.get("jobs", 1)),
                ]
            )
        total = sum(float(b.get("s") or 0) for b in study.benchmarks.values())
        sec.blocks.append(
            Table(
                "timings-table",
                f"Wall time per rule from Snakemake's benchmark "
                f"files (sum over jobs; total {fmt(total)} s of job time).",
                ["rule", "wall time [s]", "max RSS [MB]", "CPU time [s]", "jobs"],
                brows,
            )
        )
    else:
        sec.blocks.append(
            Paragraph(
                "No benchmark files were given: timings per rule are not available for this run."
            )
        )
    sec.blocks.append(
        Table(
            "versions-table",
            "Package versions.",
            ["package", "version"],
            [[text(k), text(v)] for k, v in prov.get("versions", {}).items()],
        )
    )
    return sec


SECTIONS: tuple[Callable[[Study], Section], ...] = (
    section_summary,
    section_reproduction,
    section_comparison,
    section_sensitivity,
    section_surrogate,
    section_calibration,
    section_provenance,
)
"""The report's sections in order."""


def all_sections(study: Study, *, strict: bool = False) -> list[Section]:
    """Every section; unless ``strict``, a failing section becomes a note naming the error.

    A section whose blocks are all :class:`Note` becomes a section-level note.
    """
    out = []
    for func in SECTIONS:
        sid = func.__name__.removeprefix("section_")
        try:
            sec = func(study)
            if sec.blocks and all(isinstance(b, Note) for b in sec.blocks) and not sec.note:
                sec.note = " ".join(dict.fromkeys(b.text for b in sec.blocks))
                sec.blocks = []
            out.append(sec)
        except Exception as exc:
            if strict:
                raise
            out.append(
                Section(
                    sid,
                    SECTION_TITLES[sid],
                    note=f"left out: this section failed ({type(exc).__name__}: {exc})",
                )
            )
    return out
