"""Stage `reproduction`: the seed's three-species comparison with the config's nominal model."""

from __future__ import annotations

from collections.abc import Mapping

from ipmc.analysis.reproduction import reproduce
from ipmc.study.adapters import nominal_model
from ipmc.study.io import provenance, write_json


def reproduce_study(model_config: Mapping, *, method: str = "section75") -> dict:
    """The seed comparison for the pipeline's ``model`` config section, JSON-ready.

    Returns ``{"rows": reproduce(...), "material": ..., "method": ...}`` with the nominal
    material and aerodynamic parameters of ``model_config`` (see
    :func:`ipmc.study.adapters.nominal_model`).
    """
    material, aero = nominal_model(model_config)
    rows = reproduce(material, aero=aero, method=method, n_phase=int(model_config["n_phase"]))
    return {"rows": rows, "method": method, "model": dict(model_config)}


def run_reproduction(model_config: Mapping, output, *, command: str | None = None) -> dict:
    """Rule ``reproduction``: :func:`reproduce_study` written as JSON with provenance."""
    result = reproduce_study(model_config)
    result["provenance"] = provenance(command)
    write_json(result, output)
    return result
