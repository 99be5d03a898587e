"""Stage `calibration`: fit the material to the seed's numbers per species and jointly, and
rerun the seed comparison with the fitted values (config `calibration`,
:mod:`ipmc.analysis.calibration`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

from threadpoolctl import threadpool_limits

from ipmc.analysis.calibration import parameters_from_names, seed_calibration
from ipmc.analysis.reproduction import reproduce
from ipmc.physics.aero import AeroParams
from ipmc.physics.material import IPMC
from ipmc.study.adapters import aero_params, nominal_model
from ipmc.study.config import sha256_of
from ipmc.study.formats.calibration import JOINT_KEY, PER_SPECIES_KEY
from ipmc.study.io import read_json, write_json
from ipmc.study.provenance import provenance

__all__ = [
    "calibrated_reproduction",
    "calibration_study",
    "run_calibrated_reproduction",
    "run_calibration",
]


def calibrated_reproduction(
    result: Mapping, model_config: Mapping | None = None, *, method: str = "section75"
) -> dict:
    """Rerun the seed comparison (:func:`ipmc.analysis.reproduction.reproduce`) with calibrated
    values.

    ``result`` is :func:`seed_calibration`'s output; ``model_config`` the pipeline's ``model``
    section (nominal material, aero and ``n_phase``; default: the package defaults). Returns
    ``{"joint": rows, "per_species": rows, "applied": {...}, "not_applied": {...}}``:
    ``joint`` with the joint fit's material
    for every species, ``per_species`` with each species' own fit (its rows only). Material
    fields (Young's modulus, loss factor, strain scale) and aero fields (suction efficiency,
    zero-lift angle) are applied; the clamp length is not (the reproduction uses the species'
    geometry) and is listed under ``not_applied``.
    """
    options = {"method": method}
    if model_config is None:
        material, aero = IPMC(), AeroParams()
    else:
        material, aero = nominal_model(model_config)
        options["n_phase"] = int(model_config["n_phase"])
    mat_fields = {f.name for f in dataclasses.fields(IPMC)}
    aero_fields = {f.name for f in dataclasses.fields(AeroParams)}

    def split(params):
        m = {k: v["value"] for k, v in params.items() if k in mat_fields}
        a = {k: v["value"] for k, v in params.items() if k in aero_fields}
        rest = {k: v["value"] for k, v in params.items() if k not in mat_fields | aero_fields}
        return m, a, rest

    def run(params):
        m, a, rest = split(params)
        rows = reproduce(
            dataclasses.replace(material, **m), aero=dataclasses.replace(aero, **a), **options
        )
        return rows, {**m, **a}, rest

    joint_rows, applied, skipped = run(result["joint"]["parameters"])
    out = {
        "joint": joint_rows,
        "per_species": [],
        "applied": {"joint": applied},
        "not_applied": {"joint": skipped},
    }
    for species, res in result["per_species"].items():
        rows, applied, skipped = run(res["parameters"])
        out["per_species"] += [r for r in rows if r["species"] == species]
        out["applied"][species] = applied
        out["not_applied"][species] = skipped
    return out


def calibration_study(settings: Mapping, model_config: Mapping) -> dict:
    """:func:`seed_calibration` from the pipeline's ``calibration`` and ``model`` sections.

    ``settings`` keys: ``species``, ``parameters`` (names), ``bounds`` ({name: [lower,
    upper]} in SI, degrees for ``zero_lift_angle``), ``weights``, ``per_species_in_joint``,
    ``n_starts``, ``seed``, ``max_nfev``, ``method``. The nominal material and aero parameters
    are the ``model`` section's (the cubes' mapping, :mod:`ipmc.study.cube`).
    """
    bounds = {k: list(v) for k, v in (settings.get("bounds") or {}).items()}
    if "zero_lift_angle" in bounds:
        bounds["zero_lift_angle"] = [math.radians(v) for v in bounds["zero_lift_angle"]]
    result = seed_calibration(
        list(settings["species"]),
        parameters_from_names(list(settings["parameters"]), bounds),
        weights=settings.get("weights") or None,
        per_group=list(settings.get("per_species_in_joint") or ()),
        n_starts=int(settings["n_starts"]),
        seed=int(settings["seed"]),
        method=settings["method"],
        n_phase=int(model_config["n_phase"]),
        max_nfev=int(settings["max_nfev"]),
        material=IPMC(**{k: float(v) for k, v in model_config["material"].items()}),
        aero=aero_params(model_config["aero"]),
    )
    return result


def run_calibration(
    settings: Mapping,
    model_config: Mapping,
    per_species_path,
    joint_path,
    *,
    command: str | None = None,
    threads: int = 1,
) -> dict:
    """Rule ``calibration``: :func:`calibration_study`, written as ``per_species.json`` and
    ``joint.json`` with provenance and the config hash."""
    with threadpool_limits(limits=threads):
        result = calibration_study(settings, model_config)
    meta = {
        **provenance(command),
        "config_sha256": sha256_of({"calibration": settings, "model": model_config}),
    }
    write_json({"provenance": meta, PER_SPECIES_KEY: result["per_species"]}, per_species_path)
    write_json({"provenance": meta, JOINT_KEY: result["joint"]}, joint_path)
    return result


def run_calibrated_reproduction(
    per_species_path, joint_path, model_config: Mapping, output, *, method: str, command=None
) -> dict:
    """Rule ``calibration_reproduction``: :func:`calibrated_reproduction` of the two fit files."""
    fits = {
        "per_species": read_json(per_species_path)[PER_SPECIES_KEY],
        "joint": read_json(joint_path)[JOINT_KEY],
    }
    rows = calibrated_reproduction(fits, model_config, method=method)
    rows["provenance"] = provenance(command)
    write_json(rows, output)
    return rows
