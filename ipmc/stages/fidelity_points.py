"""Stage `fidelity`, the species' own operating points: the UVLM beside the strip theory at the
nominal wing of each species (config ``fidelity.operating_points``).

The design points of :mod:`ipmc.stages.fidelity` vary the uncertain inputs over their boxes, so
none of them is the wing the three-species comparison talks about. This job runs the nominal
wing of one species (its geometry, the study's nominal material and aerodynamics) at the grid
``voltage x speed`` of ``fidelity.operating_points`` (default 1 V at 3 and 5 m/s, the seed's
pitch 6.5 deg), through the UVLM with the stage's kinematics and discretisation
(:func:`ipmc.stages.fidelity.uvlm_point`) and through the strip theory it stands beside, total
and inviscid (:func:`ipmc.stages.fidelity.strip_vars`). The file has the layout of the stage's
cube (:func:`ipmc.stages.fidelity.fidelity_cube`: ``strip_<output>``, ``strip_inviscid_<output>``,
``uvlm_<output>``, the attached fraction, the invalid reasons), one ``point`` per operating
point, so that the report reads both with the same code.

Where the strip model separates there (attached fraction below ``fidelity.attached_min``), the
UVLM value is an attached-flow bound, not a correction: the report says so beside the number.
"""

from __future__ import annotations

import itertools
import json
import logging
from collections.abc import Mapping
from typing import Any

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from ipmc.stages.fidelity import (
    fidelity_cube,
    input_attrs,
    strip_vars,
    uvlm_point,
)
from ipmc.study.config import canonical_json, sha256_of
from ipmc.study.domains import DOMAINS
from ipmc.study.experiments import axis_values
from ipmc.study.formats.fidelity import POINTS_FORMAT, STRIP_METHOD, TARGETS
from ipmc.study.io import write_netcdf
from ipmc.study.provenance import provenance

__all__ = [
    "operating_points",
    "run_fidelity_points",
    "species_operating_points",
]

log = logging.getLogger(__name__)

CONDITIONS = ("voltage", "speed", "pitch")
"""The operating conditions of a point, in cube units: voltage [V], speed [m/s], pitch [deg]."""


def study_pitch(spec: Mapping) -> float:
    """The study's pitch [deg] when it has one value; ValueError (naming the config line)
    otherwise."""
    values = axis_values(spec["pitch"])
    if values.size != 1:
        raise ValueError(
            f"fidelity.operating_points.pitch: null, but study {spec.get('name')!r} has "
            f"{values.size} pitches; allowed: a pitch [deg] in {DOMAINS['pitch'].allowed}"
        )
    return float(values[0])


def operating_points(settings: Mapping, spec: Mapping) -> dict[str, np.ndarray]:
    """The grid of ``settings["operating_points"]``: every voltage at every speed (voltage
    fastest), at its pitch or the study's (:func:`study_pitch`). Each value must lie in
    :data:`ipmc.study.domains.DOMAINS` (ValueError naming the parameter otherwise)."""
    block = settings["operating_points"]
    pitch = block.get("pitch")
    pitch = study_pitch(spec) if pitch is None else float(pitch)
    grid = list(itertools.product([pitch], block["speed"], block["voltage"]))
    out = {
        "voltage": np.array([v for _, _, v in grid], dtype=float),
        "speed": np.array([s for _, s, _ in grid], dtype=float),
        "pitch": np.array([p for p, _, _ in grid], dtype=float),
    }
    for name, values in out.items():
        bad = values[~DOMAINS[name].contains(values)]
        if bad.size:
            raise ValueError(
                f"fidelity.operating_points.{name}: {bad[0]!r} outside {DOMAINS[name].allowed}"
            )
    return out


def species_operating_points(
    spec: Mapping, species: str, settings: Mapping, *, threads: int = 1
) -> xr.Dataset:
    """Both fidelities at the nominal wing of ``species`` at the operating points.

    Parameters
    ----------
    spec : mapping
        The ``monte_carlo`` study specification (its ``pitch`` and nominal ``model``; its
        uncertain ``parameters`` stay at their nominal values).
    species : str
        A wing of :data:`ipmc.seed.SPECIES`.
    settings : mapping
        Of the ``fidelity`` config section: ``kinematics``, ``uvlm`` and ``operating_points``
        {``voltage``, ``speed``, ``pitch``}.
    threads : int
        Threads of the UVLM runs (numba) and of the strip theory (BLAS).

    Returns
    -------
    xarray.Dataset
        On ``point``: ``voltage``, ``speed``, ``pitch`` and the variables of
        :func:`ipmc.stages.fidelity.fidelity_cube` (strip total and inviscid, UVLM, invalid
        reasons), ``discrepancy_<target>`` (UVLM minus strip, for each of
        :data:`ipmc.study.formats.fidelity.TARGETS`) and ``lift_ratio`` (UVLM over strip). Attrs as
        the cube's, plus ``format`` (:data:`POINTS_FORMAT`).
    """
    inputs = operating_points(settings, spec)
    method = STRIP_METHOD[settings["kinematics"]]
    n = inputs["voltage"].size
    data: dict[str, Any] = {
        name: (("point",), inputs[name], input_attrs(name, DOMAINS[name].units))
        for name in CONDITIONS
    }
    data.update(strip_vars(inputs, spec, species, method, {}))
    design = xr.Dataset(
        data,
        coords={
            "point": (
                "point",
                np.arange(n, dtype=np.int32),
                {"long_name": "operating point index", "units": "1"},
            )
        },
    )
    design.attrs = {
        "species": species,
        "kinematics": settings["kinematics"],
        "strip_method": method,
        "fixed_inputs": json.dumps({}),
        "spec": canonical_json(spec),
        "config_sha256": sha256_of(
            {
                "fidelity": {k: settings[k] for k in ("kinematics", "uvlm", "operating_points")},
                "study": spec,
            }
        ),
    }
    # One UVLM run per operating point (seconds each): a loop over runs, not a hot path.
    with threadpool_limits(limits=threads):
        records = [
            uvlm_point(
                {name: float(inputs[name][i]) for name in CONDITIONS},
                species,
                spec["model"],
                settings,
                threads=threads,
            )
            for i in range(n)
        ]
    cube = fidelity_cube(design, records, settings)
    for target in TARGETS:  # what the report shows beside the two values
        units = cube[f"uvlm_{target}"].attrs["units"]
        cube[f"discrepancy_{target}"] = (
            ("point",),
            cube[f"uvlm_{target}"].values - cube[f"strip_{target}"].values,
            {"units": units, "long_name": f"UVLM minus strip theory: {target.replace('_', ' ')}"},
        )
    cube["lift_ratio"] = (
        ("point",),
        cube["uvlm_lift"].values / cube["strip_lift"].values,
        {"units": "1", "long_name": "UVLM lift over strip-theory lift"},
    )
    cube.attrs.update(
        title=f"IPMC flapping wing: UVLM and strip theory at the operating points of {species} "
        "(nominal wing)",
        format=POINTS_FORMAT,
    )
    return cube


def run_fidelity_points(spec, species, settings, output, *, command=None, threads: int = 1):
    """Rule ``fidelity_points``: :func:`species_operating_points` written as netCDF."""
    cube = species_operating_points(spec, species, settings, threads=threads)
    cube.attrs.update(provenance(command))
    write_netcdf(cube, output)
    log.info(
        "wrote %s: %d operating points, UVLM run time %.1f s in all",
        output,
        cube.sizes["point"],
        cube.attrs["uvlm_run_time_total"],
    )
    return cube
