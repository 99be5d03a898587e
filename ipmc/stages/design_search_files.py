"""The files of stage `design` as CF-1.8 Datasets (:mod:`ipmc.stages.design_search` runs the jobs).

Conventions of every file: SI units in UDUNITS strings, angles in ``degree``, a ``long_name``
on every variable; integers are int8/int32 (CF-1.8 has no 64-bit integers), labels are
character arrays (bytes: ``.astype(str)`` decodes them) held by auxiliary coordinates
``<dim>_name`` (dimensions ``variable``, ``front``, ``pick``, ``statistic``, ``species`` have
no coordinate variable: CF knows no string coordinate variable), flags carry
``flag_values``/``flag_masks`` and ``flag_meanings``.

- :func:`sample_part`: one chunk's evaluated sample, float32 [choice: 7 significant digits
  are ample to slice and plot; the fronts are computed in float64 from the chunks'
  candidates, never from this cube], dims ``(geometry, condition)``; ``power`` (= power_pair
  / 2) is left out, ``wing_mass`` and ``aspect_ratio`` (geometric) are on ``geometry``.
- :func:`front_part` / :func:`library_front`: one front on disk and back (the library form of
  :func:`ipmc.analysis.design_search.search.front_dataset`).
- :func:`front_cube`: ``results/design/front.nc``, the two fronts along ``design``, their
  robustness, the picks along ``(front, pick)`` and the species along ``species``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from ipmc.analysis.design_search.front import Constraints
from ipmc.analysis.design_search.picks import bound_flags
from ipmc.analysis.design_search.space import DesignSpace, edge_values
from ipmc.study.formats.design_search import (
    COUNTS,
    DESIGN_FIELDS,
    FEASIBILITY_MASKS,
    FLAG_NAMES,
    FRONTS,
    OUTPUTS,
    PICKS,
    ROBUST_FIELDS,
    SAMPLE_OUTPUTS,
    SPECIES_PREFIX,
    STATS,
    VARIABLES,
)

__all__ = [
    "candidates_part",
    "front_cube",
    "front_part",
    "library_candidates",
    "library_front",
    "lowest_voltage_part",
    "sample_part",
]

_GEOMETRIC = ("wing_mass", "aspect_ratio")


def _labels(values) -> np.ndarray:
    """Labels as a fixed-width bytes array: netCDF character arrays (CF-1.8)."""
    return np.array([str(v) for v in values], dtype="S")


def _coord(dim: str, n: int, long_name: str, start: int = 0) -> tuple:
    """An int32 index coordinate ``start .. start + n - 1``."""
    return (
        dim,
        np.arange(start, start + n, dtype=np.int32),
        {"long_name": long_name, "units": "1"},
    )


def _label(dim: str, values, long_name: str) -> tuple:
    return (dim, _labels(values), {"long_name": long_name})


# --------------------------------------------------------------------------------------------
# Chunk shards and the sample cube
# --------------------------------------------------------------------------------------------


def sample_part(
    space: DesignSpace,
    values: Mapping[str, np.ndarray],
    outputs: Mapping[str, np.ndarray],
    constraints: Constraints,
    *,
    first_geometry: int,
) -> xr.Dataset:
    """One chunk's evaluated sample (module docstring), geometries numbered from
    ``first_geometry``; ``values``/``outputs`` of
    :func:`ipmc.analysis.design_search.space.evaluate_sample`."""
    n_g, n_c = np.shape(outputs["net_lift_pair"])
    var_units = {n: (v.units, v.long_name) for n, v in VARIABLES.items()}
    data = {}
    for name, info in VARIABLES.items():
        v, units, long_name = edge_values(name, values[name], var_units)
        if info.group == "geometry":
            data[name] = ("geometry", np.broadcast_to(v, (n_g, 1))[:, 0].copy())
        else:
            data[name] = (("geometry", "condition"), np.broadcast_to(v, (n_g, n_c)).astype("f4"))
        data[name] += ({"units": units, "long_name": long_name},)
    for name in SAMPLE_OUTPUTS:
        v, units, long_name = edge_values(name, outputs[name], OUTPUTS)
        data[name] = (
            ("geometry", "condition"),
            v.astype("f4"),
            {"units": units, "long_name": long_name},
        )
    for name in _GEOMETRIC:
        v, units, long_name = edge_values(name, outputs[name], OUTPUTS)
        data[name] = ("geometry", v[:, 0].copy(), {"units": units, "long_name": long_name})
    flags = constraints.check(outputs)
    bits = sum(bit * flags[name].astype(np.int8) for bit, name in FEASIBILITY_MASKS.items())
    data["feasibility"] = (
        ("geometry", "condition"),
        bits.astype(np.int8),
        {
            "long_name": "constraints met (bit field)",
            "flag_masks": np.array(list(FEASIBILITY_MASKS), dtype=np.int8),
            "flag_meanings": " ".join(FEASIBILITY_MASKS.values()),
            "comment": "7: feasible on the self-propelled front, 6: on the towed front",
        },
    )
    coords = {
        "geometry": _coord("geometry", n_g, "geometry index of the nested sample", first_geometry),
        "condition": _coord("condition", n_c, "operating-point index within a geometry"),
    }
    return xr.Dataset(data, coords=coords)


def candidates_part(u: np.ndarray, names) -> xr.Dataset:
    """Front candidates ``u`` (candidate, variable) [unit box] on disk (CF form)."""
    return xr.Dataset(
        {"u": (("candidate", "variable"), np.asarray(u, dtype=float), _U_ATTRS)},
        coords={"variable_name": _label("variable", names, "free design variable (box column)")},
    )


_U_ATTRS = {"units": "1", "long_name": "unit-box coordinates (free variables, box order)"}


def library_candidates(ds: xr.Dataset, counts: Mapping[str, int]) -> xr.Dataset:
    """The on-disk candidates back in the form of
    :func:`ipmc.analysis.design_search.search.merge_candidates` (``variable`` coordinate, the
    :data:`~ipmc.study.formats.design_search.COUNTS` of ``counts`` as attrs)."""
    names = ds["variable_name"].values.astype(str)
    out = xr.Dataset(
        {"u": (("candidate", "variable"), np.asarray(ds["u"].values, dtype=float))},
        coords={"variable": ("variable", names)},
    )
    out.attrs.update({k: int(counts[k]) for k in COUNTS})
    return out


# --------------------------------------------------------------------------------------------
# One front on disk and back
# --------------------------------------------------------------------------------------------


def front_part(front: xr.Dataset) -> xr.Dataset:
    """A front Dataset of :func:`~ipmc.analysis.design_search.search.front_dataset` in CF form."""
    names = front["variable"].values
    ds = front.drop_vars(["design", "variable"])
    ds = ds.assign_coords(
        design=_coord("design", front.sizes["design"], "front design index (by power)"),
        variable_name=_label("variable", names, "free design variable (box column)"),
    )
    ds["u"].attrs.update(_U_ATTRS)
    return ds


def library_front(ds: xr.Dataset) -> xr.Dataset:
    """A front on disk (:func:`front_part`) back in the library's form (``variable`` coord)."""
    names = ds["variable_name"].values.astype(str)
    out = ds.drop_vars("variable_name").assign_coords(
        variable=("variable", names, {"long_name": "free design variable (box column)"})
    )
    return out.load()


# --------------------------------------------------------------------------------------------
# front.nc
# --------------------------------------------------------------------------------------------


def _robust_vars(robust: xr.Dataset, n_main: int, n_towed: int) -> dict:
    """Robustness along ``design``: the main front's statistics, NaN on the towed front."""
    n = n_main + n_towed
    data = {}
    for name in ROBUST_FIELDS:
        v = np.full(n, np.nan)
        v[:n_main] = robust[name].values
        attrs = dict(robust[name].attrs)
        attrs["comment"] = "self-propelled front only (NaN on the towed front)"
        data[name] = ("design", v, attrs)
    valid = np.zeros(n, dtype=np.int32)
    valid[:n_main] = robust["n_valid"].values
    data["n_draws_valid"] = (
        "design",
        valid,
        {"units": "1", "long_name": "draws inside the inputs' domains (0 on the towed front)"},
    )
    for name in STATS:
        v = np.full((n, robust.sizes["statistic"]), np.nan)
        v[:n_main] = robust[name].transpose("design", "statistic").values
        data[name] = (("design", "statistic"), v, dict(robust[name].attrs))
    return data


VALIDITY_TOL = 1e-3
"""Relative distance below the flapping-angle limit within which a design is flagged
``at_validity_limit`` [choice: 0.02 deg of 20 deg, above the polishing's resolution]."""


def _design_vars(space: DesignSpace, fronts: Mapping[str, xr.Dataset], limit_deg: float) -> dict:
    parts = [fronts[name] for name in FRONTS]
    data = {}
    for name in DESIGN_FIELDS:
        var = parts[0][name]
        data[name] = ("design", np.concatenate([p[name].values for p in parts]), dict(var.attrs))
    u = np.concatenate([p["u"].values for p in parts])
    data["u"] = (("design", "variable"), u, dict(_U_ATTRS))
    which = np.concatenate(
        [np.full(p.sizes["design"], i, dtype=np.int8) for i, p in enumerate(parts)]
    )
    data["design_front"] = (
        "design",
        which,
        {
            "long_name": "the front the design belongs to",
            "flag_values": np.arange(len(FRONTS), dtype=np.int8),
            "flag_meanings": " ".join(FRONTS),
        },
    )
    at, physical = bound_flags(space, u) if len(u) else (np.zeros(u.shape, np.int8),) * 2
    data["at_bound"] = (
        ("design", "variable"),
        at,
        {
            "long_name": "variable at a bound of the box (the optimum may lie beyond it)",
            "flag_values": np.array([-1, 0, 1], dtype=np.int8),
            "flag_meanings": "lower_bound inside upper_bound",
        },
    )
    data["physical_limit"] = (
        ("design", "variable"),
        physical,
        {"units": "1", "long_name": "that bound is the variable's physical limit (1)"},
    )
    data["negative_power"] = (
        "design",
        (data["power_pair"][1] < 0).astype(np.int8),
        {"units": "1", "long_name": "power_pair < 0 (see the attr negative_power_note)"},
    )
    data["at_validity_limit"] = (
        "design",
        (data["flapping_angle"][1] >= (1.0 - VALIDITY_TOL) * limit_deg).astype(np.int8),
        {
            "units": "1",
            "long_name": "flapping angle at the validity limit (the optimum may lie beyond it)",
            "comment": f"within {VALIDITY_TOL:g} of the limit, relative",
        },
    )
    data["outside_validity"] = (
        "design",
        (data["valid"][1] == 0).astype(np.int8),
        {"units": "1", "long_name": "flapping angle above the validity limit (never on a front)"},
    )
    return data


def _pick_vars(picks: Mapping[str, xr.Dataset], offsets: Mapping[str, int]) -> dict:
    index = np.full((len(FRONTS), len(PICKS)), -1, dtype=np.int32)
    summary = np.full((len(FRONTS), len(PICKS)), "none (no design qualifies)", dtype=object)
    for i, name in enumerate(FRONTS):
        chosen = picks[name]
        for pick, design, text in zip(
            chosen["pick"].values,
            chosen["design"].values,
            chosen["bound_summary"].values,
            strict=True,
        ):
            j = PICKS.index(str(pick))
            index[i, j] = int(design) + offsets[name]
            summary[i, j] = str(text)
    return {
        "pick_design": (
            ("front", "pick"),
            index,
            {
                "units": "1",
                "long_name": "index along design of the picked design (-1: none qualifies)",
            },
        ),
        "pick_bounds": (
            ("front", "pick"),
            _labels(summary.ravel()).reshape(summary.shape),
            {"long_name": "variables of the picked design at a bound of the box"},
        ),
    }


def _species_vars(species: Mapping[str, xr.Dataset]) -> dict:
    """``species_<name>`` variables along ``species`` and the gaps to each front."""
    first = species[FRONTS[0]]
    data = {}
    for name in (*VARIABLES, *OUTPUTS, *FLAG_NAMES, "in_box"):
        var = first[name]
        attrs = {"long_name": FLAG_NAMES.get(name, ""), **var.attrs}
        data[f"{SPECIES_PREFIX}{name}"] = ("species", var.values, attrs)
    for name in ("front_net_lift_at_power", "front_power_at_net_lift"):
        values = np.stack([species[f][name].values for f in FRONTS], axis=-1)
        attrs = dict(first[name].attrs)
        data[f"{SPECIES_PREFIX}{name}"] = (("species", "front"), values, attrs)
    return data


def front_cube(
    space: DesignSpace,
    fronts: Mapping[str, xr.Dataset],
    robust: xr.Dataset,
    picks: Mapping[str, xr.Dataset],
    species: Mapping[str, xr.Dataset],
    *,
    limit_deg: float,
) -> xr.Dataset:
    """``results/design/front.nc`` without its global attrs (module docstring).

    ``fronts``, ``picks`` and ``species`` map each front of
    :data:`~ipmc.study.formats.design_search.FRONTS` to its library Dataset (front,
    :func:`~ipmc.analysis.design_search.picks.pick_designs`,
    :func:`~ipmc.analysis.design_search.picks.compare_points`); ``robust`` holds the main
    front's :func:`~ipmc.analysis.design_search.robust.robustness`; ``limit_deg`` is the
    validity limit on the flapping angle [degree].
    """
    sizes = {name: fronts[name].sizes["design"] for name in FRONTS}
    offsets = {FRONTS[0]: 0, FRONTS[1]: sizes[FRONTS[0]]}
    data = _design_vars(space, fronts, limit_deg)
    data.update(_robust_vars(robust, *sizes.values()))
    data.update(_pick_vars(picks, offsets))
    data.update(_species_vars(species))
    labels = species[FRONTS[0]]["point"].values
    coords = {
        "design": _coord("design", sum(sizes.values()), "front design (main front first)"),
        "variable_name": _label("variable", space.names, "free design variable (box column)"),
        "front_name": _label("front", FRONTS, "front: with thrust >= 0 (main) or towed"),
        "pick_name": _label("pick", PICKS, "picked design"),
        "species_name": _label("species", labels, "wing of ipmc.seed.SPECIES"),
    }
    coords["statistic_name"] = _label(
        "statistic", robust["statistic"].values, "statistic under uncertainty"
    )
    return xr.Dataset(data, coords=coords)


def lowest_voltage_part(ds: xr.Dataset, labels) -> xr.Dataset:
    """:func:`~ipmc.analysis.design_search.voltage.lowest_voltage` in CF form: an int32
    ``geometry`` index, ``geometry_label`` ("grid" or the species' name), long names."""
    out = ds.drop_vars("geometry").assign_coords(
        geometry=_coord(
            "geometry", ds.sizes["geometry"], "geometry index (the grid, then the species)"
        ),
        geometry_label=_label("geometry", labels, "grid geometry or wing of ipmc.seed.SPECIES"),
    )
    for name in ("at_lower_bound", "valid", "found"):
        out[name].attrs.setdefault("units", "1")
    return out
