"""Stage `design`, the UVLM recheck of the main front's picks (config ``design.uvlm``).

One job per pick (:func:`run_design_uvlm`, ``threads: 1``): the picked design of the
self-propelled front in ``front.nc`` through :func:`ipmc.physics.uvlm.uvlm_performance` at its
full operating point (``rigid`` kinematics for the ``section75`` method, ``elastic`` for
``strip``), beside the strip model's values of the file and their ratios; then
:func:`run_design_uvlm_merge` gathers them in ``results/design/uvlm.nc`` (dim ``pick``).

Where the strip flow is not attached over the whole cycle (``attached_fraction < 1``), the pick
is flagged ``strip_separated``: the UVLM is an attached-flow method, so its value there is an
attached-flow bound, not a correction of the strip model (:data:`SEPARATED_NOTE`).
Ratios are of the lift per wing and of the input power: the net lift and the thrust of a front
design sit near zero (the constraints' edges), where a ratio means nothing; both are given as
values.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from ipmc.physics.geometry import Wing
from ipmc.physics.uvlm import uvlm_performance
from ipmc.stages.design_search import _attrs, _check_sha
from ipmc.study.adapters import nominal_model
from ipmc.study.config.design_search import design_part
from ipmc.study.formats.design_search import FRONTS, PICKS, UVLM_COMPARED, UVLM_RATIOS
from ipmc.study.io import load_netcdf, write_netcdf

__all__ = [
    "SEPARATED_NOTE",
    "kinematics_of",
    "run_design_uvlm",
    "run_design_uvlm_merge",
]

log = logging.getLogger(__name__)

SEPARATED_NOTE = (
    "separated in the strip model: the UVLM value is an attached-flow bound, not a correction"
)
"""What the report says next to a pick whose strip flow is not attached over the cycle."""


def kinematics_of(method: str) -> str:
    """The UVLM kinematics of a strip-model span integration (``section75``: rigid)."""
    return "rigid" if method == "section75" else "elastic"


def _pick_row(front: xr.Dataset, pick: str) -> int:
    """Index along ``design`` of ``pick`` on the main front (-1: none qualifies)."""
    fronts = [v.decode() for v in front["front_name"].values.tolist()]
    picks = [v.decode() for v in front["pick_name"].values.tolist()]
    return int(front["pick_design"].values[fronts.index(FRONTS[0]), picks.index(pick)])


def _large_amplitude_motion(front: xr.Dataset, row: int) -> dict:
    """``{"motion": (frequency, tip deflection)}`` of a pick the design stage re-evaluated with
    the fast large-amplitude model (front.nc's ``structure`` 1), so that the UVLM flaps the
    wing as the strip screen did; ``{}`` for a linear pick (the UVLM's own coupled motion)."""
    if "structure" not in front or int(front["structure"].values[row]) != 1:
        return {}
    return {
        "motion": (
            float(front["frequency"].values[row]),
            float(front["tip_deflection"].values[row]),
        )
    }


def run_design_uvlm(
    front_path: str | os.PathLike,
    pick: str,
    spec: Mapping,
    output: str | os.PathLike,
    *,
    command: str | None = None,
    threads: int = 1,
) -> Path:
    """Rule ``design_uvlm``: pick ``pick`` of the main front by the UVLM (spec part ``uvlm``)."""
    if pick not in PICKS:
        raise ValueError(f"pick must be one of {list(PICKS)}, got {pick!r}")
    front = load_netcdf(front_path)
    _check_sha(front_path, front.attrs, design_part(spec, "front"))
    row = _pick_row(front, pick)
    values = {f"{p}_{n}": math.nan for p in ("uvlm", "strip") for n in UVLM_COMPARED}
    values |= {"strip_attached_fraction": math.nan}
    if row >= 0:
        r = {k: float(front[k].values[row]) for k in (*UVLM_COMPARED, "attached_fraction")}
        geometry = ("length", "width", "thickness", "clamp_length")
        wing = Wing(**{k: float(front[k].values[row]) for k in geometry})
        material, aero = nominal_model(spec["model"])
        u = spec["uvlm"]
        result = uvlm_performance(
            wing,
            material,
            pitch=math.radians(float(front["pitch"].values[row])),
            speed=float(front["speed"].values[row]),
            voltage=float(front["voltage"].values[row]),
            kinematics=kinematics_of(spec["method"]),
            aero=aero,
            n_chordwise=u["n_chordwise"],
            n_spanwise=u["n_spanwise"],
            steps_per_cycle=u["steps_per_cycle"],
            n_cycles=u["n_cycles"],
            n_modes=spec["model"]["n_modes"],
            coupling=spec["model"].get("coupling", "aeroelastic"),
            threads=threads,
            **_large_amplitude_motion(front, row),
        )
        uvlm = {
            "lift": result.lift,
            "thrust": result.thrust,
            "net_lift_pair": result.net_lift_pair,
            "power_pair": 2.0 * result.power,
        }
        values = {f"uvlm_{n}": uvlm[n] for n in UVLM_COMPARED}
        values |= {f"strip_{n}": r[n] for n in UVLM_COMPARED}
        values["strip_attached_fraction"] = r["attached_fraction"]
        # the run time goes to the log only: the file is the same for the same config
        log.info("pick %s (design %d): UVLM in %.1f s", pick, row, result.run_time)
    ds = _dataset([pick], [{**values, "design_index": row}])
    ds.attrs = _attrs(spec, command, **_uvlm_attrs(spec))
    return write_netcdf(ds, output)


def _uvlm_attrs(spec: Mapping) -> dict:
    return {
        "uvlm_kinematics": kinematics_of(spec["method"]),
        **{f"uvlm_{k}": v for k, v in spec["uvlm"].items() if k != "enabled"},
        "separated_note": SEPARATED_NOTE,
        "comment": "self-propelled front's picks; a pick with design_index -1 has no design",
    }


def _dataset(picks: Sequence[str], rows: Sequence[Mapping]) -> xr.Dataset:
    data = {}
    for prefix, what in (("uvlm", "UVLM"), ("strip", "strip model")):
        for name, (units, long_name) in UVLM_COMPARED.items():
            values = np.array([r[f"{prefix}_{name}"] for r in rows], dtype=float)
            data[f"{prefix}_{name}"] = (
                "pick",
                values,
                {"units": units, "long_name": long_name + f" ({what})"},
            )
    for name in UVLM_RATIOS:
        ratio = data[f"uvlm_{name}"][1] / data[f"strip_{name}"][1]
        data[f"ratio_{name}"] = ("pick", ratio, {"units": "1", "long_name": f"UVLM / strip {name}"})
    attached = np.array([r["strip_attached_fraction"] for r in rows], dtype=float)
    data["strip_attached_fraction"] = (
        "pick",
        attached,
        {"units": "1", "long_name": "fraction of the cycle with attached flow (strip model)"},
    )
    data["strip_separated"] = (
        "pick",
        (attached < 1).astype(np.int8),
        {
            "units": "1",
            "long_name": "strip flow separated in part of the cycle (see separated_note)",
        },
    )
    data["design_index"] = (
        "pick",
        np.array([r["design_index"] for r in rows], dtype=np.int32),
        {"units": "1", "long_name": "index along front.nc's design (-1: none qualifies)"},
    )
    labels = np.array([str(p) for p in picks], dtype="S")
    return xr.Dataset(data, coords={"pick_name": ("pick", labels, {"long_name": "picked design"})})


def run_design_uvlm_merge(
    paths: Sequence[str | os.PathLike],
    spec: Mapping,
    output: str | os.PathLike,
    *,
    command: str | None = None,
) -> Path:
    """Rule ``design_uvlm_merge``: the per-pick files in ``uvlm.nc`` (in :data:`PICKS` order)."""
    parts = []
    for path in paths:
        ds = load_netcdf(path)
        _check_sha(path, ds.attrs, spec)
        ds.attrs = {}  # the globals are the merge's own; the variables keep theirs
        parts.append(ds)
    ds = xr.concat(parts, dim="pick") if parts else _dataset([], [])
    names = [v.decode() for v in ds["pick_name"].values.tolist()]
    ds = ds.isel(pick=[names.index(p) for p in PICKS if p in names])
    ds.attrs = _attrs(spec, command, **_uvlm_attrs(spec))
    return write_netcdf(ds, output)
