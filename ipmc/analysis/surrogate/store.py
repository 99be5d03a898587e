"""Storage without pickle: :func:`save` writes a netCDF file (training data, bounds,
hyperparameters) and a JSON file beside it (audit, training-set sha256, package versions, seed,
stored predictions); :func:`load` rebuilds the surrogate with one Cholesky factorisation and
verifies that it reproduces the stored predictions."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from ipmc.analysis.surrogate.inputs import matrix
from ipmc.analysis.surrogate.kernel import JITTER
from ipmc.analysis.surrogate.model import Surrogate, build, check_surrogate, predict
from ipmc.study.io import load_netcdf, read_json, write_json, write_netcdf
from ipmc.study.provenance import package_versions, provenance

__all__ = [
    "AUDIT_KEY",
    "FORMAT",
    "HISTORY_KEY",
    "META_KEY",
    "REPRODUCE_RTOL",
    "check_json",
    "check_points",
    "check_reproduced",
    "gp_from_dataset",
    "gp_inputs_meta",
    "gp_state_attrs",
    "gp_state_from_attrs",
    "hyperparameter_labels",
    "load",
    "open_stored",
    "save",
    "training_sha256",
]

FORMAT = "ipmc.analysis.surrogate/1"
"""Identifier written into every stored surrogate; :func:`load` refuses other formats."""

REPRODUCE_RTOL = 1e-10
"""Relative tolerance of the reproduction check in :func:`load`."""

AUDIT_KEY = "audit"
"""Key of the audit (:func:`~ipmc.analysis.surrogate.audit`) in the stored JSON."""

HISTORY_KEY = "history"
"""Key of the refinement history (one summary per round) in the stored JSON."""

META_KEY = "meta"
"""Key of the caller's metadata (``extra_meta``: species, config hash, ...) in the stored JSON."""

_N_CHECK_DEFAULT = 64


def training_sha256(surrogate: Surrogate) -> str:
    """SHA-256 of the training set, independent of input column order.

    Canonical byte stream: for each input name in sorted order, the UTF-8 name, a NUL byte and
    its training column as little-endian float64; then ``b"target\\0"`` and the target the same
    way.
    """
    s = check_surrogate(surrogate)
    h = hashlib.sha256()
    order = sorted(range(len(s.input_names)), key=lambda j: s.input_names[j])
    for j in order:
        h.update(s.input_names[j].encode() + b"\0")
        h.update(np.ascontiguousarray(s.x_train[:, j], dtype="<f8").tobytes())
    h.update(b"target\0")
    h.update(np.ascontiguousarray(s.y_train, dtype="<f8").tobytes())
    return h.hexdigest()


def hyperparameter_labels(input_names: Sequence[str]) -> np.ndarray:
    """Coordinate ``hyperparameter`` of a stored GP: the labels of ``theta``, in its order."""
    return np.array(
        ["log_constant", *[f"log_length_scale_{n}" for n in input_names], "log_noise"],
        dtype=object,
    )


def gp_state_attrs(gp: Surrogate) -> dict:
    """Global attrs of a stored GP's variance calibration and optimiser settings, in the order
    every stored file has them: ``variance_calibration``, ``variance_scale`` [1], the
    ``length_scale_bounds``, ``constant_bounds`` and ``noise_bounds`` (arrays [1]),
    ``n_starts`` and ``seed``. :func:`gp_state_from_attrs` reads them back."""
    return {
        "variance_calibration": gp.variance_calibration,
        "variance_scale": gp.variance_scale,
        "length_scale_bounds": np.array(gp.length_scale_bounds),
        "constant_bounds": np.array(gp.constant_bounds),
        "noise_bounds": np.array(gp.noise_bounds),
        "n_starts": gp.n_starts,
        "seed": gp.seed,
    }


def _pair(value) -> tuple[float, float]:
    return tuple(float(v) for v in np.atleast_1d(value))


def gp_state_from_attrs(attrs: Mapping) -> dict:
    """Keyword arguments of :func:`~ipmc.analysis.surrogate.model.build` from the attrs that
    :func:`gp_state_attrs` wrote (the same keys, as Python floats, ints and tuples)."""
    a = attrs
    return {
        "variance_calibration": str(a["variance_calibration"]),
        "variance_scale": float(a["variance_scale"]),
        "length_scale_bounds": _pair(a["length_scale_bounds"]),
        "constant_bounds": _pair(a["constant_bounds"]),
        "noise_bounds": _pair(a["noise_bounds"]),
        "n_starts": int(a["n_starts"]),
        "seed": int(a["seed"]),
    }


def _json_path(path: Path) -> Path:
    return path.with_suffix(".json")


def _to_dataset(s: Surrogate, sha: str, extra_meta: Mapping) -> xr.Dataset:
    ds = xr.Dataset(
        {
            "x_train": (("point", "input"), s.x_train, {"long_name": "training inputs"}),
            "y_train": (
                ("point",),
                s.y_train,
                {"long_name": f"training target {s.name}", "units": s.target_units},
            ),
            "lower": (("input",), s.lower, {"long_name": "lower bound of the input (scaling)"}),
            "upper": (("input",), s.upper, {"long_name": "upper bound of the input (scaling)"}),
            "input_units": (("input",), np.array(s.input_units, dtype=object)),
            "length_scale": (
                ("input",),
                np.exp(s.theta[1:-1]),
                {"long_name": "Matern length scale", "units": "1", "comment": "fraction of range"},
            ),
            "theta": (
                ("hyperparameter",),
                s.theta,
                {"long_name": "maximum-likelihood log hyperparameters (before variance_scale)"},
            ),
        },
        coords={
            "input": np.array(s.input_names, dtype=object),
            "hyperparameter": hyperparameter_labels(s.input_names),
        },
        attrs={
            "title": f"Gaussian-process surrogate of {s.name}",
            "format": FORMAT,
            "target": s.name,
            "target_units": s.target_units,
            "log_target": int(s.log_target),
            "bounds_source": s.bounds_source,
            "kernel": "ConstantKernel * Matern(anisotropic) + WhiteKernel",
            "nu": s.nu,
            "normalize_y": 1,
            "jitter": JITTER,
            "constant_value": s.constant_value,
            "noise_level": s.noise_level,
            **gp_state_attrs(s),
            "log_marginal_likelihood": s.log_marginal_likelihood,
            "training_sha256": sha,
            **provenance("ipmc.analysis.surrogate.save"),
        },
    )
    if "config_sha256" in extra_meta:
        ds.attrs["config_sha256"] = str(extra_meta["config_sha256"])
    return ds


def check_points(gp: Surrogate, check_inputs, n_check: int) -> dict[str, np.ndarray]:
    """The points whose predictions a stored file keeps for its load to reproduce:
    ``check_inputs`` (a mapping or Dataset of the GP's inputs), or ``n_check`` scrambled Sobol
    points in the GP's bounds drawn with its ``seed``; input name -> 1-D array."""
    if check_inputs is not None:
        X, _ = matrix(check_inputs, gp.input_names, "check_inputs")
    else:
        # imported here: scipy.stats takes about 0.5 s to import, a cost of every job start
        # that reads a surrogate otherwise (this branch runs only when a fit is saved)
        from scipy.stats import qmc

        u = qmc.Sobol(d=len(gp.input_names), scramble=True, rng=np.random.default_rng(gp.seed))
        X = gp.lower + u.random(n_check) * (gp.upper - gp.lower)
    return {n: X[:, j] for j, n in enumerate(gp.input_names)}


def gp_inputs_meta(gp: Surrogate) -> dict:
    """The stored JSON's ``inputs``, ``input_units`` and ``bounds`` (name -> [lower, upper]
    [input units]) of a GP."""
    return {
        "inputs": list(gp.input_names),
        "input_units": list(gp.input_units),
        "bounds": {
            n: [float(lo), float(hi)]
            for n, lo, hi in zip(gp.input_names, gp.lower, gp.upper, strict=True)
        },
    }


def check_json(meta: Mapping) -> None:
    """Raise (ValueError for a non-finite number, TypeError for an object JSON cannot hold)
    unless ``meta`` can be stored as JSON: called before anything is written."""
    json.dumps(meta, allow_nan=False, default=_json_default)


def save(
    surrogate: Surrogate,
    path,
    *,
    audit: Mapping | None = None,
    history: Sequence[Mapping] | None = None,
    check_inputs=None,
    extra_meta: Mapping | None = None,
) -> tuple[Path, Path]:
    """Write ``path`` (netCDF) and ``path`` with suffix ``.json``, each atomically.

    The JSON holds ``format``, ``target``, ``inputs``, ``training_sha256``, ``seed``,
    ``versions``, ``hyperparameters``, ``audit`` (with its flags), ``history`` (refinement rounds),
    ``check`` (inputs and the predicted mean/std that :func:`load` must reproduce; default 64
    Sobol points in the bounds, or ``check_inputs``, e.g. the test design) and ``meta``
    (``extra_meta``, e.g. config hash, species).

    Returns
    -------
    (Path, Path)
        The netCDF and JSON paths.
    """
    s = check_surrogate(surrogate)
    path = Path(path)
    if path.suffix != ".nc":
        raise ValueError(f"path must end in .nc, got {str(path)!r}")
    sha = training_sha256(s)
    pts = check_points(s, check_inputs, _N_CHECK_DEFAULT)
    pred = predict(s, pts, out_of_bounds="flag")
    meta = {
        "format": FORMAT,
        "target": s.name,
        "target_units": s.target_units,
        **gp_inputs_meta(s),
        "log_target": s.log_target,
        "n_train": s.n_train,
        "training_sha256": sha,
        "seed": s.seed,
        "versions": package_versions(),
        "hyperparameters": s.hyperparameters(),
        "optimizer_runs": list(s.optimizer_runs),
        "at_bound": s.at_bound(),
        AUDIT_KEY: dict(audit) if audit is not None else None,
        HISTORY_KEY: [dict(h) for h in history] if history is not None else None,
        "check": {
            "inputs": {n: v.tolist() for n, v in pts.items()},
            "mean": pred.mean.tolist(),
            "std": pred.std.tolist(),
        },
        META_KEY: dict(extra_meta) if extra_meta is not None else {},
    }
    check_json(meta)  # fail before writing anything
    json_path = _json_path(path)
    # netCDF first, JSON (the seal load() requires) last; each write is atomic and sealed
    write_netcdf(_to_dataset(s, sha, meta[META_KEY]), path)
    write_json(meta, json_path)
    return path, json_path


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"cannot store {type(o).__name__} in the surrogate JSON")


def gp_from_dataset(ds: xr.Dataset, *, name: str, target: str, log_target: bool) -> Surrogate:
    """The GP stored in ``ds`` rebuilt (one Cholesky, no optimiser run): inputs, bounds,
    ``bounds_source``, ``nu``, training inputs, ``theta``, the attrs of :func:`gp_state_attrs`
    and the units, with the variable ``target`` as training target (no optimiser runs)."""
    a = ds.attrs
    return build(
        name=name,
        input_names=tuple(str(v) for v in ds["input"].values),
        lower=np.array(ds["lower"].values, dtype=float),
        upper=np.array(ds["upper"].values, dtype=float),
        bounds_source=str(a["bounds_source"]),
        log_target=log_target,
        nu=float(a["nu"]),
        x_train=np.array(ds["x_train"].values, dtype=float),
        y_train=np.array(ds[target].values, dtype=float),
        theta=np.array(ds["theta"].values, dtype=float),
        **gp_state_from_attrs(a),
        optimizer_runs=(),
        target_units=str(a.get("target_units", "")),
        input_units=tuple(str(v) for v in ds["input_units"].values),
    )


def open_stored(path: Path, fmt: str) -> xr.Dataset:
    """The verified netCDF file ``path`` (checksums, content hash) of the stored format
    ``fmt``; ValueError for another format."""
    ds = load_netcdf(path)
    if ds.attrs.get("format") != fmt:
        raise ValueError(f"{path}: not an {fmt} file (format={ds.attrs.get('format')!r})")
    return ds


def check_reproduced(path, label: str, got, ref, floor: float, rtol: float) -> None:
    """ValueError unless the rebuilt ``got`` reproduces the stored ``ref`` to ``rtol`` relative
    to each value's magnitude, with ``floor`` (e.g. the training target's spread) as the least
    magnitude; ``label`` names the quantity in the message."""
    got, ref = np.asarray(got, dtype=float), np.asarray(ref, dtype=float)
    bad = np.abs(got - ref) > rtol * np.maximum(np.abs(ref), floor)
    if bad.any():
        raise ValueError(
            f"{path}: the rebuilt surrogate does not reproduce the stored {label} (max abs "
            f"difference {float(np.max(np.abs(got - ref))):.3g} at {int(bad.sum())} point(s), "
            f"tolerance {rtol:g} relative)"
        )


def load(path, *, verify: bool = True) -> Surrogate:
    """Rebuild a surrogate written by :func:`save` (no optimiser run: one Cholesky).

    With ``verify`` (default), checks the training-set sha256 and that the rebuilt model
    reproduces the stored check predictions to a relative 1e-10 (``REPRODUCE_RTOL``, relative to
    each value's magnitude, with the training target's spread as the floor); raises ValueError
    otherwise.
    """
    path = Path(path)
    ds = open_stored(path, FORMAT)
    a = ds.attrs
    s = gp_from_dataset(
        ds, name=str(a["target"]), target="y_train", log_target=bool(int(a["log_target"]))
    )
    if not verify:
        return s
    meta = read_json(_json_path(path))
    sha = training_sha256(s)
    if sha != meta["training_sha256"] or sha != ds.attrs["training_sha256"]:
        raise ValueError(f"{path}: training-set sha256 {sha} does not match the stored one")
    s = dataclasses.replace(s, optimizer_runs=tuple(meta.get("optimizer_runs", ())))
    pred = predict(s, meta["check"]["inputs"], out_of_bounds="flag")
    floor = float(np.std(s.y_train))
    for key in ("mean", "std"):
        got, ref = getattr(pred, key), meta["check"][key]
        check_reproduced(path, f"predictive {key}", got, ref, floor, REPRODUCE_RTOL)
    return s
