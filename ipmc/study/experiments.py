"""The design of experiments of a parametric study: grids, unit-hypercube samples, input
distributions, chunks.

An *experiment* (:func:`build_experiment`) is an :class:`xarray.Dataset` whose dimensions are
the study's axes (``species``, ``aero_method``, ``voltage``, ``pitch``, ``speed``,
``frequency``, ``case``, ``sample``, ...), with one coordinate per axis and one data variable
per non-nominal model input (a Monte-Carlo draw, a swept material property), each with
``units`` and ``long_name``; in the words of the design of experiments it is the study's
*design*, and its cube (:mod:`ipmc.study.cube`) is the design plus the outputs. (The design
*search* for better wings is another thing: :mod:`ipmc.analysis.design_search`.)

The points of an experiment are its grid points in C order (last dimension fastest); a *chunk*
is a contiguous range of those flat indices. Everything here is a pure function of the study
specification (:func:`ipmc.study.config.study_spec`), so every chunk job rebuilds the same
points and a point's inputs do not depend on how the experiment is chunked.

Units: the study specification and the experiment use the units of the config file (SI, except
angles in degrees); :mod:`ipmc.study.cube` converts to the physics' radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from decimal import Decimal
from typing import NamedTuple

import numpy as np
import xarray as xr

from ipmc.physics.checks import check_choice
from ipmc.seed import SPECIES
from ipmc.study.domains import DOMAINS, Domain

__all__ = [
    "CONDITION_UNITS",
    "PARAMETERS",
    "Transform",
    "UncertainInputs",
    "axis_values",
    "build_experiment",
    "chunk_bounds",
    "chunk_points",
    "design_dims",
    "experiment_shape",
    "marginal",
    "marginal_transform",
    "n_chunks",
    "n_points",
    "sample_inputs",
    "study_inputs",
    "uncertain_inputs",
    "unit_design",
]


PARAMETERS: Mapping[str, Domain] = {
    name: DOMAINS[name]
    for name in (
        "density",
        "youngs_modulus",
        "loss_factor",
        "strain_scale",
        "permittivity",
        "length",
        "width",
        "thickness",
        "clamp_length",
        "suction_efficiency",
        "crossflow_drag",
        "air_density",
        "kinematic_viscosity",
    )
}
"""Inputs a sweep or a Monte-Carlo study may vary, name -> its
:class:`~ipmc.study.domains.Domain` (``group`` says which object of the physics it belongs to;
a point outside the domain is masked, not evaluated)."""

CONDITIONS: Mapping[str, tuple[str, str]] = {
    "species": ("1", "wing species (geometry of ipmc.seed.SPECIES)"),
    # not `method`: that name is a keyword of xarray's Dataset.sel (the fill method)
    "aero_method": ("1", "aerodynamic span-integration method (section75 or strip)"),
    **{
        n: (DOMAINS[n].units, DOMAINS[n].long_name)
        for n in ("voltage", "pitch", "speed", "frequency")
    },
    "sample": ("1", "Monte-Carlo sample index"),
    "case": ("1", "sweep case index"),
}
"""Operating-condition axes: name -> (UDUNITS units, long_name)."""


# --------------------------------------------------------------------------------------------
# Axes
# --------------------------------------------------------------------------------------------


def axis_values(axis: Mapping) -> np.ndarray:
    """Coordinate values of an axis specification (config units).

    Forms (validated by :mod:`ipmc.study.config`): ``{values: [...]}``; ``{min, max, step}``
    (linear,
    both ends included, ``max - min`` a whole number of steps: values are ``min + k step``
    computed in decimal so that ``5.1`` in the grid is the float ``5.1``); ``{min, max, num}``
    with ``scale: linear`` (default) or ``log`` (geometric; computed as powers of two so that
    a factor axis symmetric about 1 contains exactly 1.0).
    """
    if "values" in axis:
        return np.asarray(axis["values"], dtype=float)
    lo, hi = float(axis["min"]), float(axis["max"])
    if "step" in axis:
        d_lo, d_step = Decimal(repr(lo)), Decimal(repr(float(axis["step"])))
        count = int((Decimal(repr(hi)) - d_lo) / d_step) + 1
        return np.array([float(d_lo + k * d_step) for k in range(count)])
    num = int(axis["num"])
    if num == 1:
        return np.array([lo])
    if axis.get("scale", "linear") == "log":
        return np.exp2(np.linspace(np.log2(lo), np.log2(hi), num))
    return np.linspace(lo, hi, num)


# --------------------------------------------------------------------------------------------
# Unit-hypercube designs and marginal distributions
# --------------------------------------------------------------------------------------------


def unit_design(kind: str, n: int, d: int, seed: int) -> np.ndarray:
    """``n`` points in the unit hypercube ``[0, 1)^d``, shape ``(n, d)``.

    Parameters
    ----------
    kind : {"random", "lhs", "sobol"}
        ``random``: ``numpy.random.Generator(PCG64(seed)).random``; ``lhs``: Latin hypercube
        (``scipy.stats.qmc.LatinHypercube``); ``sobol``: scrambled Sobol sequence
        (``scipy.stats.qmc.Sobol``), which keeps its balance properties only for ``n`` a power
        of two (anything else is refused).
    n, d : int
        Number of points (>= 1) and of dimensions (>= 1).
    seed : int
        Seed of the generator [-], >= 0: the same seed gives the same design.
    """
    from scipy.stats import qmc  # imported here: scipy.stats costs ~0.4 s per job otherwise

    rng = np.random.default_rng(seed)
    if kind == "random":
        return rng.random((n, d))
    if kind == "lhs":
        return qmc.LatinHypercube(d, rng=rng).random(n)
    if kind == "sobol":
        m = int(n).bit_length() - 1
        if n < 1 or 2**m != n:
            raise ValueError(
                f"a Sobol design needs a power of two number of samples, got n={n}; "
                f"use {2**m} or {2 ** (m + 1)}, or design 'lhs' or 'random'"
            )
        return qmc.Sobol(d, scramble=True, rng=rng).random_base2(m)
    raise ValueError(f"design kind must be one of ['lhs', 'random', 'sobol'], got {kind!r}")


def marginal(spec: Mapping):
    """The frozen ``scipy.stats`` distribution of one uncertain input.

    ``spec`` keys (config units): ``distribution`` and
    - ``normal``: ``mean``, ``cov`` (coefficient of variation: std = cov |mean|);
    - ``lognormal``: ``mean`` > 0, ``cov`` of the variable itself (not of its logarithm):
      ``sigma_ln = sqrt(ln(1 + cov^2))``, ``mu_ln = ln(mean) - sigma_ln^2 / 2``;
    - ``uniform``: ``lower`` < ``upper``;
    - ``truncnorm``: the parent normal's ``mean`` and ``cov``, truncated to ``[lower, upper]``.
    """
    from scipy import stats

    kind = spec["distribution"]
    families = ["lognormal", "normal", "truncnorm", "uniform"]
    if kind not in families:
        raise ValueError(f"distribution must be one of {families}, got {kind!r}")
    if kind == "uniform":
        return stats.uniform(loc=spec["lower"], scale=spec["upper"] - spec["lower"])
    mean, cov = float(spec["mean"]), float(spec["cov"])
    std = cov * abs(mean)
    if kind == "normal":
        return stats.norm(loc=mean, scale=std)
    if kind == "lognormal":
        sigma = math.sqrt(math.log1p(cov * cov))
        return stats.lognorm(s=sigma, scale=mean * math.exp(-0.5 * sigma * sigma))
    a, b = (spec["lower"] - mean) / std, (spec["upper"] - mean) / std
    return stats.truncnorm(a, b, loc=mean, scale=std)


# Keep the inverse CDFs finite: a design point exactly on a face of the unit cube (possible for
# `random`, 2**-53 probability) would map to +-inf for unbounded marginals.
_U_EPS = 2.0**-53

Transform = Callable[[np.ndarray], dict[str, np.ndarray]]
"""Unit-cube to input map: ``u`` of shape ``(n, D)`` -> ``{name: (n,) array}``."""


def marginal_transform(
    parameters: Mapping[str, Mapping], scale: Mapping[str, float] | None = None
) -> Transform:
    """The unit-cube to input map of independent inputs ``parameters`` (name -> distribution).

    Column ``j`` of ``u`` belongs to the ``j``-th name of ``parameters`` (their order); it is
    clipped to ``[2^-53, 1 - 2^-53]`` (finite inverse CDFs), goes through the marginal's
    inverse CDF (:func:`marginal`) and is multiplied by ``scale[name]`` (default 1: the draw
    itself, a multiplier when the spec is relative).
    """
    names = list(parameters)
    marginals = [marginal(parameters[n]) for n in names]
    factor = {n: 1.0 for n in names} | dict(scale or {})

    def transform(u: np.ndarray) -> dict[str, np.ndarray]:
        u = np.clip(np.asarray(u, dtype=float), _U_EPS, 1.0 - _U_EPS)
        return {n: factor[n] * marginals[j].ppf(u[:, j]) for j, n in enumerate(names)}

    return transform


def sample_inputs(
    parameters: Mapping[str, Mapping], n: int, design: str, seed: int
) -> dict[str, np.ndarray]:
    """Draw ``n`` samples of every input of ``parameters`` (name -> distribution spec).

    The unit design has one column per parameter, in sorted name order (so the samples depend
    on the configuration's content, which ``config_sha256`` hashes, not on the order of its
    keys); each column goes through its marginal's inverse CDF (independent inputs,
    :func:`marginal_transform`). Returns name -> ``(n,)`` array in the spec's units
    (multipliers when the spec is relative).
    """
    names = sorted(parameters)
    u = unit_design(design, n, len(names), seed)
    return marginal_transform({name: parameters[name] for name in names})(u)


class UncertainInputs(NamedTuple):
    """A ``monte_carlo`` study's uncertain inputs for one species (:func:`uncertain_inputs`)."""

    names: tuple[str, ...]
    """Input names, in the order of the study's ``parameters`` (the columns of ``u``)."""
    transform: Transform
    """``u`` (n, D) -> input values [config units]: inverse CDF, times the nominal if relative."""
    descriptions: tuple[str, ...]
    """Per input: its distribution spec ``key=value, ...`` and ``; nominal <value>``."""


def uncertain_inputs(spec: Mapping, species: str) -> UncertainInputs:
    """The unit-cube to input map of a ``monte_carlo`` study's uncertain inputs for ``species``.

    This is the one definition of the mapping, used by the Monte-Carlo design, the Sobol
    analysis and the surrogates' designs: column ``j`` of ``u`` is the ``j``-th input of the
    study's ``parameters`` (in their order); it goes through the marginal's inverse CDF
    (:func:`marginal_transform`) and, for a ``relative`` draw (the default), is multiplied by
    the species' nominal value (geometry from :data:`ipmc.seed.SPECIES`, material and aero from
    the study's ``model`` section; a non-relative draw is the value itself, scale 1).
    """
    if not isinstance(spec, Mapping):
        raise TypeError(f"spec must be a study specification mapping, got {type(spec).__name__}")
    params = spec.get("parameters")
    if spec.get("kind") != "monte_carlo" or not params:
        raise ValueError(
            f"spec must be a monte_carlo study with parameters, got kind {spec.get('kind')!r}"
        )
    check_choice("species", species, set(SPECIES))
    names = tuple(params)
    scale = {
        n: _nominal(species, n, spec) if params[n].get("relative", True) else 1.0 for n in names
    }
    descriptions = tuple(f"{_describe(params[n])}; nominal {scale[n]:g}" for n in names)
    return UncertainInputs(names, marginal_transform(params, scale), descriptions)


def _describe(distribution: Mapping) -> str:
    """``key=value, ...`` of a distribution spec (the cube's and the Sobol output's wording)."""
    return ", ".join(f"{k}={v}" for k, v in distribution.items())


# --------------------------------------------------------------------------------------------
# Study designs
# --------------------------------------------------------------------------------------------


def _condition_coord(name: str, values) -> xr.DataArray:
    units, long_name = CONDITIONS[name]
    values = np.asarray(values)
    attrs = {"long_name": long_name}
    if values.dtype.kind in "fiu":
        attrs["units"] = units
    return xr.DataArray(values, dims=(name,), attrs=attrs)


def _dims(spec: Mapping) -> dict[str, np.ndarray]:
    """Axis name -> coordinate values of a study, in dimension order (cheap: no sampling)."""
    kind = spec["kind"]
    species = np.array(spec["species"], dtype=str)
    if kind == "frequency_response":
        return {"species": species, "frequency": axis_values(spec["frequency"])}
    methods = np.array(spec["method"], dtype=str)
    if kind == "operating_grid":
        return {
            "species": species,
            "aero_method": methods,
            "voltage": axis_values(spec["voltage"]),
            "pitch": axis_values(spec["pitch"]),
            "speed": axis_values(spec["speed"]),
        }
    if kind == "material_sweeps":
        return {"species": species, "aero_method": methods, "case": np.arange(len(_cases(spec)))}
    if kind == "monte_carlo":
        return {
            "species": species,
            "aero_method": methods,
            "sample": np.arange(int(spec["n_samples"])),
            "voltage": axis_values(spec["voltage"]),
            "pitch": axis_values(spec["pitch"]),
            "speed": axis_values(spec["speed"]),
        }
    raise ValueError(f"unknown study kind {kind!r}")


def experiment_shape(spec: Mapping) -> dict[str, int]:
    """Dimension name -> length of a study's experiment (cheap; used at DAG-build time)."""
    return {name: len(values) for name, values in _dims(spec).items()}


def n_points(spec: Mapping) -> int:
    """Number of grid points of a study's design."""
    return math.prod(experiment_shape(spec).values())


def n_chunks(spec: Mapping) -> int:
    """Number of chunks (jobs) of a study: ``ceil(n_points / chunk_size)``."""
    return -(-n_points(spec) // int(spec["chunk_size"]))


def chunk_bounds(spec: Mapping, chunk: int) -> tuple[int, int]:
    """Flat point range ``[start, stop)`` of chunk number ``chunk`` (0-based)."""
    total, size = n_points(spec), int(spec["chunk_size"])
    if not 0 <= chunk < n_chunks(spec):
        raise ValueError(f"chunk must be in [0, {n_chunks(spec)}), got {chunk}")
    return chunk * size, min(total, (chunk + 1) * size)


def _nominal(species: str, name: str, spec: Mapping) -> float:
    """Nominal value of a parameter for a species (geometry from SPECIES, rest from model)."""
    group = PARAMETERS[name].group
    if group == "geometry":
        return float(getattr(SPECIES[species], name))
    return float(spec["model"][group][name])


def _parameter_var(name: str, values, dims, note: str) -> xr.DataArray:
    p = PARAMETERS[name]
    attrs = {"units": p.units, "long_name": p.long_name, "comment": note}
    return xr.DataArray(np.asarray(values, dtype=float), dims=dims, attrs=attrs)


def _cases(spec: Mapping) -> list[dict[str, float]]:
    """Material-sweep cases: one dict parameter -> setting per case (one-at-a-time, then the
    two-way grids in config order, the first parameter of a pair varying slowest)."""
    settings = {name: axis_values(next(iter(s.values()))) for name, s in spec["parameters"].items()}
    cases = [{name: v} for name in spec["one_at_a_time"] for v in settings[name]]
    for a, b in spec["two_way"]:
        cases += [{a: va, b: vb} for va in settings[a] for vb in settings[b]]
    return cases


def _sweep_label(case: Mapping) -> str:
    return ":".join(case)


def _frequency_response_design(spec: Mapping) -> xr.Dataset:
    dims = _dims(spec)
    coords = {name: _condition_coord(name, v) for name, v in dims.items()}
    coords["voltage"] = xr.DataArray(float(spec["voltage"]), attrs=_cond_attrs("voltage"))
    return xr.Dataset(coords=coords)


def _cond_attrs(name: str) -> dict:
    units, long_name = CONDITIONS[name]
    return {"units": units, "long_name": long_name}


def _operating_grid_design(spec: Mapping) -> xr.Dataset:
    return xr.Dataset(coords={name: _condition_coord(name, v) for name, v in _dims(spec).items()})


def _material_sweeps_design(spec: Mapping) -> xr.Dataset:
    dims = _dims(spec)
    species = list(dims["species"])
    cases = _cases(spec)
    coords = {name: _condition_coord(name, v) for name, v in dims.items()}
    coords["sweep"] = xr.DataArray(
        np.array([_sweep_label(c) for c in cases], dtype=str),
        dims=("case",),
        attrs={"long_name": "swept parameter(s) of the case, ':'-separated for two-way grids"},
    )
    data_vars = {}
    for name, setting in spec["parameters"].items():
        mode = next(iter(setting))  # "factor" or "value"
        if mode == "factor":
            coords[f"{name}_factor"] = xr.DataArray(
                np.array([c.get(name, 1.0) for c in cases]),
                dims=("case",),
                attrs={"units": "1", "long_name": f"multiplier on the nominal {name}"},
            )
            values = [[_nominal(s, name, spec) * c.get(name, 1.0) for c in cases] for s in species]
        else:
            coords[f"{name}_value"] = xr.DataArray(
                np.array([c.get(name, np.nan) for c in cases]),
                dims=("case",),
                attrs={
                    "units": PARAMETERS[name].units,
                    "long_name": f"{name} set by the case (NaN: nominal)",
                },
            )
            values = [[c.get(name, _nominal(s, name, spec)) for c in cases] for s in species]
        data_vars[name] = _parameter_var(
            name, values, ("species", "case"), f"value used ({mode} sweep about the nominal)"
        )
    for name in ("voltage", "pitch"):
        coords[name] = xr.DataArray(float(spec[name]), attrs=_cond_attrs(name))
    data_vars["speed"] = xr.DataArray(
        np.array([float(spec["speed"][s]) for s in species]),
        dims=("species",),
        attrs={**_cond_attrs("speed"), "comment": "per-species operating speed"},
    )
    return xr.Dataset(data_vars, coords=coords)


def _monte_carlo_design(spec: Mapping) -> xr.Dataset:
    dims = _dims(spec)
    species = list(dims["species"])
    coords = {name: _condition_coord(name, v) for name, v in dims.items()}
    # the unit design's columns are the inputs in sorted name order (see sample_inputs)
    order = sorted(spec["parameters"])
    u = unit_design(spec["design"], int(spec["n_samples"]), len(order), int(spec["seed"]))
    values = {}
    for s in species:
        names, transform, _ = uncertain_inputs(spec, s)
        values[s] = transform(u[:, [order.index(n) for n in names]])
    data_vars = {}
    for name, dist in spec["parameters"].items():
        described = _describe(dist)
        if dist["relative"]:
            described = f"nominal times a draw of ({described})"
        if dist["relative"] and PARAMETERS[name].group == "geometry":
            per_species = [values[s][name] for s in species]
            data_vars[name] = _parameter_var(name, per_species, ("species", "sample"), described)
        else:  # the same values for every species
            data_vars[name] = _parameter_var(name, values[species[0]][name], ("sample",), described)
    return xr.Dataset(data_vars, coords=coords)


_BUILDERS = {
    "frequency_response": _frequency_response_design,
    "operating_grid": _operating_grid_design,
    "material_sweeps": _material_sweeps_design,
    "monte_carlo": _monte_carlo_design,
}


def build_experiment(spec: Mapping) -> xr.Dataset:
    """The experiment (design of experiments) of a study specification, as a Dataset (see the
    module docstring).

    Its ``design_dims`` attr lists the dimensions in point order (``Dataset.sizes`` follows the
    order in which variables mention them, which is not the design's); the cubes keep it.
    """
    design = _BUILDERS[spec["kind"]](spec)
    design.attrs["design_dims"] = " ".join(_dims(spec))
    return design


def design_dims(design: xr.Dataset) -> tuple[str, ...]:
    """Dimensions of an experiment (or cube) in point order (C order, last fastest): its
    ``design_dims`` attr."""
    return tuple(design.attrs["design_dims"].split())


def chunk_points(design: xr.Dataset, start: int, stop: int) -> dict[str, np.ndarray]:
    """Inputs of the design points with flat indices ``start <= i < stop``.

    Returns name -> ``(stop - start,)`` array for every dimension coordinate, every scalar
    coordinate (broadcast) and every data variable of the design (gathered along its dims).
    """
    dims = design_dims(design)
    shape = tuple(design.sizes[d] for d in dims)
    index = dict(zip(dims, np.unravel_index(np.arange(start, stop), shape), strict=True))
    n = stop - start
    points: dict[str, np.ndarray] = {}
    for name in [*design.coords, *design.data_vars]:
        var = design[name]
        if var.ndim == 0:
            points[name] = np.full(n, var.values[()])
        else:
            points[name] = var.values[tuple(index[d] for d in var.dims)]
    points["point"] = np.arange(start, stop)
    return points


CONDITION_UNITS = {"voltage": "V", "speed": "m s-1", "pitch": "degree"}
"""Units of the operating conditions that a surrogate takes as inputs."""


def study_inputs(spec: Mapping, species: str, settings: Mapping):
    """Names, units, bounds, fixed conditions and the unit-cube map of a study surrogate.

    The uncertain inputs are the ``monte_carlo`` study's ``parameters`` in their order, mapped
    exactly as the Monte-Carlo design and the Sobol analysis map them
    (:func:`ipmc.study.experiments.uncertain_inputs`: the marginal's inverse CDF, times the species'
    nominal for relative draws), from ``u`` restricted to ``[q, 1 - q]``: the box of each is its
    ``[q, 1 - q]`` quantiles and the design is space-filling in probability. Voltage [V], speed
    [m/s] and (optionally) pitch [deg] are mapped linearly onto their ranges.
    """
    uncertain, transform, _ = uncertain_inputs(spec, species)
    inp = settings["inputs"]
    q = float(inp["quantile"])
    ranges = {"voltage": inp["voltage"], "speed": inp["speed"]}
    fixed = {}
    pitch = inp.get("pitch")
    if pitch is not None:
        ranges["pitch"] = pitch
    else:
        values = axis_values(spec["pitch"])
        if values.size == 1:
            fixed["pitch"] = float(values[0])
        else:
            ranges["pitch"] = {"min": float(values.min()), "max": float(values.max())}
    names = (*uncertain, *ranges)
    units = (*(PARAMETERS[n].units for n in uncertain), *(CONDITION_UNITS[n] for n in ranges))

    def to_inputs(u: np.ndarray) -> dict[str, np.ndarray]:
        u = np.asarray(u, dtype=float)
        out = dict(transform(q + (1.0 - 2.0 * q) * u[:, : len(uncertain)]))
        for j, (n, r) in enumerate(ranges.items()):
            lo, hi = float(r["min"]), float(r["max"])
            out[n] = lo + (hi - lo) * u[:, len(uncertain) + j]
        return out

    edges = to_inputs(np.array([[0.0] * len(names), [1.0] * len(names)]))
    bounds = {n: (float(edges[n][0]), float(edges[n][1])) for n in names}
    flat = [n for n, (lo, hi) in bounds.items() if not hi > lo]
    if flat:
        raise ValueError(
            f"surrogate inputs {flat!r} have an empty box {[bounds[n] for n in flat]!r} "
            "(a relative draw about a nominal of 0, or min == max); allowed: lower < upper"
        )
    return names, units, bounds, fixed, to_inputs
