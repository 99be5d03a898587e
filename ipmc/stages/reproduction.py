"""Stage `reproduction`: the seed's three-species comparison with the config's nominal model,
and the mode shapes and natural frequencies of the seed's Fig. 7."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr

from ipmc.analysis.reproduction import reproduce
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.modes import cantilever_modes
from ipmc.physics.structure import natural_frequencies
from ipmc.seed import DRAGONFLIES, SPECIES
from ipmc.study.adapters import nominal_model
from ipmc.study.config import sha256_of
from ipmc.study.experiments import CONDITIONS
from ipmc.study.formats.reproduction import (
    COMPARISON_ROWS,
    EIGENVALUE,
    MODE,
    MODE_SHAPE,
    NATURAL_FREQUENCY,
    SPAN_FRACTION,
)
from ipmc.study.io import write_json, write_netcdf
from ipmc.study.provenance import provenance

__all__ = [
    "N_MODE_SHAPES",
    "mode_shapes",
    "reproduce_study",
    "run_reproduction",
]

N_MODE_SHAPES = 3
"""Modes drawn in the seed's Fig. 7."""

_SPECIES = "species"  # the cubes' species dimension (ipmc.study.experiments.CONDITIONS)


def reproduce_study(model_config: Mapping, *, method: str = "section75") -> dict:
    """The seed comparison for the pipeline's ``model`` config section, JSON-ready.

    Returns ``{"rows": reproduce(...), "material": ..., "method": ...}`` with the nominal
    material and aerodynamic parameters of ``model_config`` (see
    :func:`ipmc.study.adapters.nominal_model`).
    """
    material, aero = nominal_model(model_config)
    rows = reproduce(material, aero=aero, method=method, n_phase=int(model_config["n_phase"]))
    return {COMPARISON_ROWS: rows, "method": method, "model": dict(model_config)}


def mode_shapes(
    material: IPMC,
    species: Sequence[str] = DRAGONFLIES,
    *,
    n_modes: int = N_MODE_SHAPES,
    n_points: int = 81,
) -> xr.Dataset:
    """The first ``n_modes`` clamped-free mode shapes and natural frequencies of each wing.

    Shapes are :meth:`ipmc.physics.modes.CantileverModes.shape` on ``x / L_f`` in [0, 1]
    (``n_points`` positions) divided by ``|Phi_n(L_f)|``, so the tip deflection is +-1; they
    are the same for every uniform wing and are stored per species for the figure. The
    frequencies are :func:`ipmc.physics.structure.natural_frequencies` of the species'
    geometry (:data:`ipmc.seed.SPECIES`) with ``material`` (the uncoupled cantilever,
    storage modulus; docs/model.md sec. 1).

    Returns
    -------
    xarray.Dataset
        :data:`MODE_SHAPE` ``(species, mode, span_fraction)``, :data:`NATURAL_FREQUENCY`
        ``(species, mode)`` [Hz] and :data:`EIGENVALUE` ``(mode,)``, CF attributes.
    """
    if not isinstance(material, IPMC):
        raise TypeError(f"material must be an ipmc.physics.material.IPMC, got {material!r}")
    unknown = [s for s in species if s not in SPECIES]
    if unknown or not species:
        raise ValueError(
            f"species must be keys of ipmc.seed.SPECIES {list(SPECIES)}, got {species}"
        )
    modes = cantilever_modes(n_modes)
    xi = np.linspace(0.0, 1.0, int(n_points))
    shape = (modes.shape(xi) / np.abs(modes.tip_value)).T  # (mode, x), tip deflection +-1
    wings = [SPECIES[s] for s in species]
    wing = Wing(
        length=np.array([w.length for w in wings]),
        width=np.array([w.width for w in wings]),
        thickness=np.array([w.thickness for w in wings]),
        clamp_length=np.array([w.clamp_length for w in wings]),
    )
    frequency = np.asarray(natural_frequencies(wing, material, n_modes))  # (species, mode)
    species_attrs = {"long_name": CONDITIONS[_SPECIES][1]}
    ds = xr.Dataset(
        {
            MODE_SHAPE: (
                (_SPECIES, MODE, SPAN_FRACTION),
                np.broadcast_to(shape, (len(species), *shape.shape)).copy(),
                {
                    "units": "1",
                    "long_name": "clamped-free mode shape Phi_n(x) / |Phi_n(L_f)| (seed eq. 9)",
                },
            ),
            NATURAL_FREQUENCY: (
                (_SPECIES, MODE),
                frequency,
                {"units": "Hz", "long_name": "natural frequency of the uncoupled cantilever"},
            ),
            EIGENVALUE: (
                (MODE,),
                np.asarray(modes.eigenvalues),
                {"units": "1", "long_name": "lambda_n, root of cos(lambda) cosh(lambda) = -1"},
            ),
        },
        coords={
            _SPECIES: xr.DataArray(
                np.array(species, dtype=str), dims=_SPECIES, attrs=species_attrs
            ),
            MODE: (MODE, np.arange(1, n_modes + 1), {"units": "1", "long_name": "mode number n"}),
            SPAN_FRACTION: (
                SPAN_FRACTION,
                xi,
                {"units": "1", "long_name": "position along the free length x / L_f"},
            ),
        },
    )
    ds.attrs.update(
        {
            "title": "IPMC flapping wing: clamped-free mode shapes (seed Fig. 7)",
            "Conventions": "CF-1.8",
        }
    )
    return ds


def run_reproduction(
    model_config: Mapping,
    output,
    *,
    mode_shapes_output=None,
    command: str | None = None,
) -> dict:
    """Rule ``reproduction``: :func:`reproduce_study` written as JSON with provenance, and
    :func:`mode_shapes` of the nominal material as netCDF (``mode_shapes_output``)."""
    result = reproduce_study(model_config)
    result["provenance"] = provenance(command)
    write_json(result, output)
    if mode_shapes_output is not None:
        material, _ = nominal_model(model_config)
        ds = mode_shapes(material)
        ds.attrs.update(provenance(command))
        ds.attrs["config_sha256"] = sha256_of(dict(model_config))
        write_netcdf(ds, mode_shapes_output)
    return result
