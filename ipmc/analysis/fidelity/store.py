"""Storage of a multi-fidelity surrogate without pickle, as :mod:`ipmc.analysis.surrogate.store`:
:func:`save` writes a netCDF file (training inputs, both fidelities, the discrepancy GP's
training target and hyperparameters, the coefficients) and a JSON file beside it (the
regressor's description, audit, training-set sha256, versions, stored predictions);
:func:`load` rebuilds it with one Cholesky factorisation and the GLS step, and verifies the
stored coefficients and predictions (and that the regressor still gives the stored low
fidelity)."""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
import xarray as xr

from ipmc.analysis.fidelity.model import MultiFidelitySurrogate, predict, rebuild
from ipmc.analysis.fidelity.regressor import StripRegressor
from ipmc.analysis.surrogate.kernel import JITTER
from ipmc.analysis.surrogate.store import (
    AUDIT_KEY,
    META_KEY,
    check_json,
    check_points,
    check_reproduced,
    gp_from_dataset,
    gp_inputs_meta,
    gp_state_attrs,
    hyperparameter_labels,
    open_stored,
)
from ipmc.study.io import read_json, write_json, write_netcdf
from ipmc.study.provenance import package_versions, provenance

__all__ = ["FORMAT", "REPRODUCE_RTOL", "load", "save", "training_sha256"]

FORMAT = "ipmc.analysis.fidelity/1"
"""Identifier written into every stored multi-fidelity surrogate; :func:`load` refuses others."""

REPRODUCE_RTOL = 1e-10
"""Relative tolerance of the reproduction checks in :func:`load` (rounding only)."""

_N_CHECK_DEFAULT = 32


def training_sha256(s: MultiFidelitySurrogate) -> str:
    """SHA-256 of the training set: per input in sorted name order the UTF-8 name, a NUL byte
    and its column as little-endian float64, then ``y_high`` and ``f_low`` the same way."""
    h = hashlib.sha256()
    for j in sorted(range(len(s.input_names)), key=lambda j: s.input_names[j]):
        h.update(s.input_names[j].encode() + b"\0")
        h.update(np.ascontiguousarray(s.x_train[:, j], dtype="<f8").tobytes())
    for label, values in (("y_high", s.y_high), ("f_low", s.f_low)):
        h.update(label.encode() + b"\0")
        h.update(np.ascontiguousarray(values, dtype="<f8").tobytes())
    return h.hexdigest()


def _to_dataset(s: MultiFidelitySurrogate, sha: str, meta: Mapping) -> xr.Dataset:
    d = s.delta
    units = s.target_units
    ds = xr.Dataset(
        {
            "x_train": (("point", "input"), d.x_train, {"long_name": "training inputs"}),
            "y_high": (
                ("point",),
                s.y_high,
                {"long_name": "high-fidelity training values", "units": units},
            ),
            "f_low": (
                ("point",),
                s.f_low,
                {"long_name": "low-fidelity values at the training inputs", "units": units},
            ),
            "delta_target": (
                ("point",),
                d.y_train,
                {
                    "long_name": "training target of the discrepancy GP (residual of the last GP "
                    "step of the alternation)",
                    "units": units,
                },
            ),
            "lower": (("input",), d.lower, {"long_name": "lower bound of the input (scaling)"}),
            "upper": (("input",), d.upper, {"long_name": "upper bound of the input (scaling)"}),
            "input_units": (("input",), np.array(d.input_units, dtype=object)),
            "theta": (
                ("hyperparameter",),
                d.theta,
                {"long_name": "maximum-likelihood log hyperparameters of delta"},
            ),
            "coefficients": (
                ("coefficient",),
                s.coefficients,
                {"long_name": "GLS coefficients (rho [1], beta [target units])"},
            ),
            "coefficient_covariance": (
                ("coefficient", "coefficient_"),
                s.coefficient_covariance,
                {"long_name": "covariance of the GLS coefficients"},
            ),
        },
        coords={
            "input": np.array(d.input_names, dtype=object),
            "coefficient": np.array(["rho", "beta"], dtype=object),
            "coefficient_": np.array(["rho", "beta"], dtype=object),
            "hyperparameter": hyperparameter_labels(d.input_names),
        },
        attrs={
            "title": f"multi-fidelity surrogate of {s.name}: rho f_low + beta + delta",
            "format": FORMAT,
            "target": s.name,
            "target_units": units,
            "nu": d.nu,
            "jitter": JITTER,
            "bounds_source": d.bounds_source,
            **gp_state_attrs(d),
            "log_likelihood": s.log_likelihood,
            "rho": s.rho,
            "beta": s.beta,
            "training_sha256": sha,
            **provenance("ipmc.analysis.fidelity.save"),
        },
    )
    if "config_sha256" in meta:
        ds.attrs["config_sha256"] = str(meta["config_sha256"])
    return ds


def save(
    surrogate: MultiFidelitySurrogate,
    path,
    *,
    audit: Mapping | None = None,
    check_inputs=None,
    extra_meta: Mapping | None = None,
) -> tuple[Path, Path]:
    """Write ``path`` (netCDF) and ``path`` with suffix ``.json``, each atomically.

    The check points (default 32 Sobol points in the bounds, or ``check_inputs``, e.g. the
    test design) must have a finite low fidelity; the JSON stores it with the predicted mean
    and std there. A regressor that is a :class:`StripRegressor` is stored as its
    :meth:`~StripRegressor.to_dict` (``regressor``; null otherwise).
    """
    s = surrogate
    if not isinstance(s, MultiFidelitySurrogate):
        raise TypeError(f"surrogate must be a MultiFidelitySurrogate, got {type(s).__name__}")
    path = Path(path)
    if path.suffix != ".nc":
        raise ValueError(f"path must end in .nc, got {str(path)!r}")
    sha = training_sha256(s)
    pts = check_points(s.delta, check_inputs, _N_CHECK_DEFAULT)
    pred = predict(s, pts, out_of_bounds="flag")
    if not np.all(np.isfinite(pred.low_fidelity)):
        raise ValueError("the check points must have a finite low fidelity (valid solver points)")
    regressor = s.regressor.to_dict() if isinstance(s.regressor, StripRegressor) else None
    meta = {
        "format": FORMAT,
        "target": s.name,
        "target_units": s.target_units,
        **gp_inputs_meta(s.delta),
        "n_train": s.n_train,
        "training_sha256": sha,
        "seed": s.delta.seed,
        "versions": package_versions(),
        "bias": s.bias(),
        "log_likelihood": s.log_likelihood,
        "iterations": list(s.iterations),
        "delta_hyperparameters": s.delta.hyperparameters(),
        "regressor": regressor,
        AUDIT_KEY: dict(audit) if audit is not None else None,
        "check": {
            "inputs": {n: v.tolist() for n, v in pts.items()},
            "low_fidelity": pred.low_fidelity.tolist(),
            "mean": pred.mean.tolist(),
            "std": pred.std.tolist(),
        },
        META_KEY: dict(extra_meta) if extra_meta is not None else {},
    }
    check_json(meta)  # fail before writing anything
    # netCDF first, JSON (the seal load() requires) last; each write is atomic and sealed
    write_netcdf(_to_dataset(s, sha, meta[META_KEY]), path)
    write_json(meta, path.with_suffix(".json"))
    return path, path.with_suffix(".json")


def _from_dataset(ds: xr.Dataset, iterations, regressor) -> MultiFidelitySurrogate:
    a = ds.attrs
    delta = gp_from_dataset(
        ds, name=f"delta_{a['target']}", target="delta_target", log_target=False
    )
    return rebuild(
        str(a["target"]),
        delta,
        np.array(ds["y_high"].values, dtype=float),
        np.array(ds["f_low"].values, dtype=float),
        iterations=iterations,
        regressor=regressor,
    )


def _verify(path, label: str, got, ref, floor: float) -> None:
    check_reproduced(path, label, got, ref, floor, REPRODUCE_RTOL)


def load(path, *, regressor: Callable | None = None, verify: bool = True) -> MultiFidelitySurrogate:
    """Rebuild a surrogate written by :func:`save` (no optimiser run).

    ``regressor`` default: the stored :class:`StripRegressor` (None if none was stored). With
    ``verify`` (default), checks the training-set sha256, the coefficients, the predictions at
    the stored check points (with the stored low fidelity) and that the regressor reproduces
    the stored low fidelity, each to ``REPRODUCE_RTOL``; ValueError otherwise (a changed strip
    model makes a stored surrogate stale).
    """
    path = Path(path)
    ds = open_stored(path, FORMAT)
    meta = read_json(path.with_suffix(".json"))
    if regressor is None and meta.get("regressor") is not None:
        regressor = StripRegressor.from_dict(meta["regressor"])
    s = _from_dataset(ds, tuple(meta.get("iterations", ())), regressor)
    if not verify:
        return s
    sha = training_sha256(s)
    if sha != meta["training_sha256"] or sha != ds.attrs["training_sha256"]:
        raise ValueError(f"{path}: training-set sha256 {sha} does not match the stored one")
    floor = float(np.std(s.y_high))
    stored = ds["coefficients"].values
    _verify(path, "rho", s.rho, stored[0], 1.0)  # rho is O(1) [1]
    _verify(path, "beta", s.beta, stored[1], floor)  # beta in target units
    check = meta["check"]
    pred = predict(s, check["inputs"], low_fidelity=check["low_fidelity"], out_of_bounds="flag")
    _verify(path, "predictive mean", pred.mean, check["mean"], floor)
    _verify(path, "predictive std", pred.std, check["std"], floor)
    if s.regressor is not None:
        _verify(
            path,
            "low fidelity (the regressor changed?)",
            s.regressor(check["inputs"]),
            check["low_fidelity"],
            floor,
        )
    return s
