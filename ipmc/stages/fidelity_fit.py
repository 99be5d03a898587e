"""Stage `fidelity`, its fit job: the multi-fidelity surrogate ``UVLM = rho f_strip + beta +
delta`` of one target (:mod:`ipmc.analysis.fidelity`) on the stage's cube (config `fidelity`).

:func:`fit_target` fits it on the attached-flow training points of the cube that
:func:`ipmc.stages.fidelity.fidelity_cube` wrote (a point is attached when the strip model's
attached fraction reaches ``attached_min``, to
:data:`ipmc.study.formats.fidelity.ATTACHED_ROUNDING`) and audits it on the attached test
points, beside the strip theory alone and a UVLM-only GP; the separated points are scored apart
(the UVLM there is an attached-flow bound, not a correction).
:func:`run_fidelity_fit` stores it with the attached test points as the check points.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Mapping
from typing import Any

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from ipmc.analysis.fidelity import (
    MIN_TRAIN,
    MultiFidelitySurrogate,
    StripRegressor,
    audit,
    calibrate,
    fit,
    predict,
    save,
    scores,
)
from ipmc.study.adapters import gp_settings
from ipmc.study.cube import REASONS
from ipmc.study.formats.fidelity import ATTACHED_ROUNDING, TARGETS, UVLM_OUTPUTS
from ipmc.study.io import load_netcdf
from ipmc.study.validity import OUTSIDE

__all__ = ["fit_target", "run_fidelity_fit"]

log = logging.getLogger(__name__)

OUTSIDE_CODE = {name: code for code, name in REASONS.items()}[OUTSIDE]
"""``invalid_reason`` of a strip point outside the strip theory's validity domain."""


def _columns(cube: xr.Dataset, keep: np.ndarray) -> dict[str, np.ndarray]:
    return {
        str(n): np.asarray(cube[str(n)].values, dtype=float)[keep] for n in cube["input"].values
    }


def _masks(cube: xr.Dataset, target: str, attached_min: float) -> dict[str, np.ndarray]:
    valid = (cube["uvlm_invalid_reason"].values == 0) & (cube["strip_invalid_reason"].values == 0)
    valid &= np.isfinite(cube[f"uvlm_{target}"].values) & np.isfinite(
        cube[f"strip_{target}"].values
    )
    attached = cube["strip_attached_fraction"].values >= attached_min - ATTACHED_ROUNDING
    split = cube["split"].values
    return {
        "train": valid & attached & (split == 0),
        "test": valid & attached & (split == 1),
        "train_separated": valid & ~attached & (split == 0),
        "test_separated": valid & ~attached & (split == 1),
        "invalid": ~valid,
        # of which the strip input lies outside the strip theory's validity domain (the UVLM
        # is not subject to its bound, the multi-fidelity strip input is)
        "outside_strip_validity": cube["strip_invalid_reason"].values == OUTSIDE_CODE,
    }


def _regressor(cube: xr.Dataset, target: str) -> StripRegressor:
    return StripRegressor(
        spec=json.loads(cube.attrs["spec"]),
        species=str(cube.attrs["species"]),
        method=str(cube.attrs["strip_method"]),
        output=target,
        fixed=json.loads(cube.attrs["fixed_inputs"]),
    )


def _separated(s: MultiFidelitySurrogate, cube, target, keep) -> dict[str, Any]:
    """Scores at the separated points: the UVLM there is an attached-flow bound, not a
    correction (the strip model's stall and the UVLM's attached flow differ in kind)."""
    y = cube[f"uvlm_{target}"].values[keep]
    f = cube[f"strip_{target}"].values[keep]
    if not keep.any():
        return {
            "n": 0,
            "multi_fidelity": scores([], []),
            "low_fidelity": scores([], []),
            "uvlm_over_strip": [],
            "attached_fraction": [],
            "point": [],
        }
    pred = predict(s, _columns(cube, keep), low_fidelity=f, out_of_bounds="flag")
    return {
        "n": int(keep.sum()),
        "multi_fidelity": scores(y, pred.mean, pred),
        "low_fidelity": scores(y, f),
        "uvlm_over_strip": (y / f).tolist(),
        "attached_fraction": cube["strip_attached_fraction"].values[keep].tolist(),
        "point": cube["point"].values[keep].tolist(),
    }


def fit_target(
    cube: xr.Dataset, target: str, settings: Mapping
) -> tuple[MultiFidelitySurrogate, dict[str, Any]]:
    """Fit the multi-fidelity surrogate of ``target`` on the attached training points and audit
    it on the attached test points (:func:`ipmc.analysis.fidelity.audit`: beside the strip
    theory alone and a UVLM-only GP), with the separated points scored apart.

    ``settings``: ``attached_min``, ``max_iterations``, ``gp`` and ``calibrate`` of the
    ``fidelity`` section; with ``calibrate`` (default) every interval is scaled by the
    training points' jackknife conformal leave-one-out quantile
    (:func:`ipmc.analysis.fidelity.calibrate`; its training and test designs are both
    space-filling over one box, so every training point scores).
    ValueError when fewer than :data:`ipmc.analysis.fidelity.MIN_TRAIN` attached training
    points are valid.
    """
    if target not in TARGETS:
        raise ValueError(f"target must be one of {list(TARGETS)}, got {target!r}")
    masks = _masks(cube, target, float(settings["attached_min"]))
    n_train = int(masks["train"].sum())
    if n_train < MIN_TRAIN:
        raise ValueError(
            f"{cube.attrs['species']}, {target}: {n_train} valid attached-flow training points "
            f"(of {int((cube['split'].values == 0).sum())}; {int(masks['train_separated'].sum())}"
            f" separated, {int((masks['invalid'] & (cube['split'].values == 0)).sum())} invalid, "
            f"{int((masks['outside_strip_validity'] & (cube['split'].values == 0)).sum())} of "
            "them outside the strip theory's validity domain)"
            f"; a fit needs at least {MIN_TRAIN} - narrow fidelity.inputs (voltage) to attached "
            "flow, raise the lower speed bound of fidelity.inputs where the points lie outside "
            "the strip theory's domain, add training points or lower fidelity.attached_min"
        )
    names = [str(n) for n in cube["input"].values]
    bounds = {
        n: (float(lo), float(hi))
        for n, lo, hi in zip(names, cube["lower"].values, cube["upper"].values, strict=True)
    }
    s = fit(
        _columns(cube, masks["train"]),
        cube[f"uvlm_{target}"].values[masks["train"]],
        cube[f"strip_{target}"].values[masks["train"]],
        regressor=_regressor(cube, target),
        name=target,
        bounds=bounds,
        target_units=UVLM_OUTPUTS[target][0],
        max_iterations=int(settings["max_iterations"]),
        **gp_settings(settings["gp"]),
    )
    scale = 1.0
    if settings.get("calibrate", True):  # the conformal leave-one-out quantile
        s, scale, _ = calibrate(s)
    test = masks["test"]
    report = audit(
        s,
        _columns(cube, test),
        cube[f"uvlm_{target}"].values[test],
        low_fidelity=cube[f"strip_{target}"].values[test],
    )
    report["test"]["point"] = cube["point"].values[test].tolist()
    report["separated"] = {
        "train": _separated(s, cube, target, masks["train_separated"]),
        "test": _separated(s, cube, target, masks["test_separated"]),
    }
    report["counts"] = {k: int(v.sum()) for k, v in masks.items()}
    report["attached_min"] = float(settings["attached_min"])
    report["interval_scale"] = float(scale)
    return s, report


def run_fidelity_fit(cube_path, target, settings, output, *, threads: int = 1):
    """Rule ``fidelity_fit``: :func:`fit_target`, then :func:`ipmc.analysis.fidelity.save`
    with the attached test points as the check points. Returns ``(surrogate, audit)``."""
    cube = load_netcdf(cube_path)
    with threadpool_limits(limits=threads):
        s, report = fit_target(cube, target, settings)
    masks = _masks(cube, target, float(settings["attached_min"]))
    check = masks["test"] if masks["test"].any() else masks["train"]
    meta = {
        "species": str(cube.attrs["species"]),
        "kinematics": str(cube.attrs["kinematics"]),
        "strip_method": str(cube.attrs["strip_method"]),
        "fixed_inputs": json.loads(cube.attrs["fixed_inputs"]),
        "uvlm_settings": json.loads(cube.attrs["uvlm_settings"]),
        "attached_min": float(settings["attached_min"]),
        "gp": dict(settings["gp"]),
        "config_sha256": str(cube.attrs["config_sha256"]),
    }
    save(s, output, audit=report, check_inputs=_columns(cube, check), extra_meta=meta)
    mf, low, gp = (
        report[k]["rmse"] for k in ("multi_fidelity", "low_fidelity", "high_fidelity_gp")
    )
    log.info(
        "wrote %s: rho %.4g +- %.2g, beta %.4g +- %.2g; test RMSE multi-fidelity %s, strip %s, "
        "UVLM-only GP %s; coverage 90 %% %s",
        output,
        s.rho,
        s.rho_se,
        s.beta,
        s.beta_se,
        mf,
        low,
        gp,
        (report["multi_fidelity"]["coverage"] or {}).get("0.9"),
    )
    return s, report
