"""Stage `design`, the end of the multi-fidelity search: the final fit, its audit on the
held-out runs and every run beside its prediction (config ``design.mf``).

:func:`run_mf_audit` (rule ``design_mf_audit``) fits the design-space surrogate
(:mod:`ipmc.analysis.design_search.mf`) on every training run (initial and acquired: never a
held-out one) and writes

- ``results/design/mf_audit.nc``: per ``target`` the held-out 90 % coverage ``coverage_90`` of
  the calibrated intervals (and ``coverage_90_uncalibrated``, the GP's own), the held-out RMSE of
  the multi-fidelity surrogate ``rmse_mf``, of the strip model alone ``rmse_strip`` and of a
  UVLM-only GP on the same training runs ``rmse_uvlm_gp`` (:func:`ipmc.analysis.surrogate.fit`),
  ``rho``, ``beta``, the interval scale; the held-out points' unit coordinates ``u_holdout``
  and the training runs' ``u_train`` (so that a reader can check that they are disjoint);
- ``results/design/mf/search.nc``: every UVLM run of the search (dim ``run``: round, split,
  unit and edge coordinates, the direct UVLM values, the strip values, the final surrogate's
  mean and 90 % bounds), the verified front (``verified_run``: indices along ``run``) and the
  design that comes closest when nothing flies (``closest_run``, ``binding_constraint``).
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from ipmc.analysis.design_search.mf import (
    TARGETS,
    Z90,
    closest_design,
    coverage,
    loo_residuals,
    verified_front,
)
from ipmc.analysis.surrogate import fit as fit_gp
from ipmc.analysis.surrogate import predict as predict_gp
from ipmc.physics.units import rad_to_deg
from ipmc.stages.design_mf import (
    fit_on,
    read_blocks,
    runs_table,
    training_mask,
    verified_inputs,
)
from ipmc.stages.design_search import _attrs, _check_sha, space_of
from ipmc.study.adapters import gp_settings
from ipmc.study.formats.design_search import MF_SPLITS, MF_UVLM_OUTPUTS, VARIABLES
from ipmc.study.io import load_netcdf, write_netcdf

__all__ = ["audit_dataset", "run_design_front_verified", "run_mf_audit", "search_dataset"]

log = logging.getLogger(__name__)


def _rmse(y, p) -> float:
    y, p = np.asarray(y, float), np.asarray(p, float)
    return float(np.sqrt(np.mean((y - p) ** 2))) if y.size else math.nan


def _uvlm_gp(table, train, test, names, spec, target):
    """The UVLM-only GP of ``target`` (no strip regressor) on the training runs, at the test
    runs: mean and standard deviation."""
    u = table["u"]
    gp = fit_gp(
        {n: u[train, j] for j, n in enumerate(names)},
        table[f"uvlm_{target}"][train],
        name=f"uvlm_{target}",
        bounds={n: (0.0, 1.0) for n in names},
        log_target=False,
        **gp_settings(spec["mf"]["gp"]),
    )
    p = predict_gp(gp, {n: u[test, j] for j, n in enumerate(names)}, out_of_bounds="flag")
    return np.asarray(p.mean), np.asarray(p.std)


def audit_dataset(table, models, names, spec) -> xr.Dataset:
    """``mf_audit.nc`` of the module docstring (the final fit ``models`` on the training runs)."""
    train, test = training_mask(table), (table["split"] == 1) & (table["reason"] == 0)
    rows: dict[str, list] = {
        k: []
        for k in (
            "coverage_90",
            "coverage_90_uncalibrated",
            "coverage_90_uvlm_gp",
            "rmse_mf",
            "rmse_strip",
            "rmse_uvlm_gp",
            "interval_scale",
            "rho",
            "beta",
        )
    }
    for t in TARGETS:
        y = table[f"uvlm_{t}"][test]
        m = models[t]
        mean, std = m.predict(table["u"][test], table[f"strip_{t}"][test])
        raw = std / m.scale
        g_mean, g_std = _uvlm_gp(table, train, test, names, spec, t)
        rows["coverage_90"].append(coverage(y, mean - Z90 * std, mean + Z90 * std))
        rows["coverage_90_uncalibrated"].append(coverage(y, mean - Z90 * raw, mean + Z90 * raw))
        rows["coverage_90_uvlm_gp"].append(coverage(y, g_mean - Z90 * g_std, g_mean + Z90 * g_std))
        rows["rmse_mf"].append(_rmse(y, mean))
        rows["rmse_strip"].append(_rmse(y, table[f"strip_{t}"][test]))
        rows["rmse_uvlm_gp"].append(_rmse(y, g_mean))
        rows["interval_scale"].append(m.scale)
        rows["rho"].append(m.surrogate.rho)
        rows["beta"].append(m.surrogate.beta)
    units = {t: MF_UVLM_OUTPUTS[t][0] for t in TARGETS}
    data: dict[str, Any] = {
        k: (("target",), np.array(v, dtype=float), {"units": "1"}) for k, v in rows.items()
    }
    for k in ("rmse_mf", "rmse_strip", "rmse_uvlm_gp", "beta"):
        data[k][2]["comment"] = "target units: " + ", ".join(f"{t} {u}" for t, u in units.items())
    data["coverage_90"][2]["long_name"] = "share of held-out UVLM runs inside the 90 % interval"
    data["u_train"] = (("train", "input"), table["u"][train], {"units": "1"})
    data["u_holdout"] = (("holdout", "input"), table["u"][test], {"units": "1"})
    ds = xr.Dataset(
        data,
        coords={
            "target": ("target", np.array(TARGETS, dtype="S")),
            "input": ("input", np.array(names, dtype="S")),
        },
    )
    ds.attrs = {
        "n_train": int(train.sum()),
        "n_holdout": int(test.sum()),
        "n_runs": len(table["round"]),
        "n_failed": int(np.sum(table["reason"] != 0)),
        "nominal_level": 0.9,
        "calibration": "jackknife conformal quantile of the space-filling training runs"
        if spec["mf"]["calibrate"]
        else "none",
    }
    return ds


def _predictions(table, models) -> dict[str, Any]:
    """The surrogate's prediction of every run without that run: the final fit at the held-out
    and failed runs, its exact leave-one-out prediction at the training runs
    (:func:`ipmc.analysis.design_search.mf.loo_residuals`, intervals scaled alike); 90 %
    bounds ``mf_lower_<t>``/``mf_upper_<t>`` and the mean ``mf_mean_<t>``."""
    train = training_mask(table)
    n = len(train)
    out = {}
    for t in TARGETS:
        units = {"units": MF_UVLM_OUTPUTS[t][0]}
        mean, std = np.full(n, np.nan), np.full(n, np.nan)
        if n:
            mean, std = models[t].predict(table["u"], table[f"strip_{t}"])
            e, sd = loo_residuals(models[t].surrogate)
            mean[train] = table[f"uvlm_{t}"][train] - e
            std[train] = sd * models[t].scale
        out[f"mf_mean_{t}"] = (("run",), mean, units)
        out[f"mf_lower_{t}"] = (("run",), mean - Z90 * std, units)
        out[f"mf_upper_{t}"] = (("run",), mean + Z90 * std, units)
    return out


def search_dataset(table, models, names, spec) -> xr.Dataset:
    """``mf/search.nc`` of the module docstring."""
    space = space_of(spec)
    n = len(table["round"])
    data: dict[str, Any] = {
        "u": (("run", "input"), table["u"], {"units": "1"}),
        "round": (("run",), table["round"], {"units": "1"}),
        "split": (
            ("run",),
            table["split"],
            {"flag_values": np.arange(3, dtype=np.int8), "flag_meanings": " ".join(MF_SPLITS)},
        ),
        "uvlm_invalid_reason": (("run",), table["reason"], {"units": "1"}),
    }
    values = space.from_unit(table["u"]) if n else {k: np.zeros(0) for k in VARIABLES}
    for k, var in VARIABLES.items():
        v = np.broadcast_to(np.asarray(values.get(k, space.fixed.get(k)), float), (n,))
        v = rad_to_deg(v) if var.units == "rad" else v
        data[k] = (("run",), np.asarray(v, float), {"units": var.edge_units})
    for k, (units, long_name) in MF_UVLM_OUTPUTS.items():
        data[f"uvlm_{k}"] = (("run",), table[f"uvlm_{k}"], {"units": units, "long_name": long_name})
    for t in (*TARGETS, "flapping_angle"):
        data[f"strip_{t}"] = (("run",), table[f"strip_{t}"], {"units": MF_UVLM_OUTPUTS[t][0]})
    data.update(_predictions(table, models))
    v = verified_inputs(table, spec)
    usable = training_mask(table)  # the held-out runs stay out of the search's answer
    front = verified_front(
        np.where(usable, v["net_lift_pair"], np.nan),
        v["power_pair"],
        v["thrust"],
        usable & v["feasible"],
    )
    closest, binding = closest_design(v["net_lift_pair"], v["thrust"], usable & v["feasible"])
    data["verified_run"] = (("verified",), front.astype(np.int32), {"long_name": "index on run"})
    ds = xr.Dataset(data, coords={"input": ("input", np.array(names, dtype="S"))})
    ds.attrs = {
        "n_verified": int(front.size),
        "closest_run": int(closest),
        "binding_constraint": binding,
        "max_flapping_angle_deg": float(spec["constraints"]["max_flapping_angle"]),
    }
    return ds


def run_mf_audit(
    points_path: str | os.PathLike,
    block_paths: Sequence[str | os.PathLike],
    spec: Mapping,
    audit_output: str | os.PathLike,
    search_output: str | os.PathLike,
    *,
    command: str | None = None,
    threads: int = 1,
) -> tuple[xr.Dataset, xr.Dataset]:
    """Rule ``design_mf_audit``: the final fit, ``mf_audit.nc`` and ``mf/search.nc``."""
    ds = load_netcdf(points_path)
    _check_sha(points_path, ds.attrs, spec)
    names = [v.decode() for v in ds["input"].values.tolist()]
    table = runs_table(read_blocks(block_paths, spec), names)
    with threadpool_limits(limits=threads):
        models = fit_on(table, training_mask(table), names, spec)
        audit = audit_dataset(table, models, names, spec)
        search = search_dataset(table, models, names, spec)
    counts = {
        k: v
        for k, v in ds.attrs.items()
        if k.split("_n_")[0] in ("initial", "holdout", "candidate")
    }
    audit.attrs = _attrs(spec, command, **audit.attrs, **counts)
    search.attrs = _attrs(spec, command, **search.attrs, **counts)
    write_netcdf(audit, audit_output)
    write_netcdf(search, search_output)
    log.info(
        "mf audit: coverage_90 %s, rmse mf %s strip %s uvlm-gp %s",
        audit["coverage_90"].values.round(3).tolist(),
        audit["rmse_mf"].values.tolist(),
        audit["rmse_strip"].values.tolist(),
        audit["rmse_uvlm_gp"].values.tolist(),
    )
    return audit, search


# --------------------------------------------------------------------------------------------
# front.nc: the strip fronts (the screening) with the verified front
# --------------------------------------------------------------------------------------------

STRIP_LABEL = (
    "the strip model's screening front: not verified by the UVLM; see the verified front "
    "(dim verified) and strip_front_refuted_fraction"
)
"""What front.nc says of its strip-model fronts."""


def _refuted(uvlm_path) -> dict[str, Any]:
    """Share of the rechecked picks of the strip front (``uvlm.nc``) that the UVLM refutes:
    direct thrust < 0 or net lift <= 0."""
    if uvlm_path is None:
        return {"strip_front_checked_n": 0, "strip_front_refuted_n": 0,
                "strip_front_refuted_fraction": math.nan}  # fmt: skip
    u = load_netcdf(uvlm_path)
    ran = u["design_index"].values >= 0
    bad = (u["uvlm_thrust"].values < 0) | (u["uvlm_net_lift_pair"].values <= 0)
    n, k = int(ran.sum()), int((bad & ran).sum())
    return {
        "strip_front_checked_n": n,
        "strip_front_refuted_n": k,
        "strip_front_refuted_fraction": k / n if n else math.nan,
    }


def _verified_vars(search: xr.Dataset) -> dict[str, Any]:
    idx = search["verified_run"].values.astype(int)
    out: dict[str, Any] = {}
    for k, var in VARIABLES.items():
        out[f"verified_{k}"] = (("verified",), search[k].values[idx], {"units": var.edge_units})
    for name in ("thrust", "net_lift_pair", "power_pair"):
        out[f"{name}_uvlm"] = (
            ("verified",),
            search[f"uvlm_{name}"].values[idx],
            {"units": MF_UVLM_OUTPUTS[name][0], "long_name": MF_UVLM_OUTPUTS[name][1]},
        )
    for name, t, f in (("thrust", "thrust", 1.0), ("net_lift_pair", "net_lift_pair", 1.0),
                       ("power_pair", "power", 2.0)):  # fmt: skip
        for end in ("lower", "upper"):
            out[f"{name}_mf_{end}"] = (
                ("verified",),
                f * search[f"mf_{end}_{t}"].values[idx],
                {
                    "units": MF_UVLM_OUTPUTS[name][0],
                    "long_name": f"{end} end of the surrogate's 90 % interval (without the run)",
                },
            )
    c = int(search.attrs["closest_run"])
    for name in ("thrust", "net_lift_pair", "power_pair"):
        v = float(search[f"uvlm_{name}"].values[c]) if c >= 0 else math.nan
        out[f"closest_{name}_uvlm"] = ((), v, {"units": MF_UVLM_OUTPUTS[name][0]})
    for k, var in VARIABLES.items():
        v = float(search[k].values[c]) if c >= 0 else math.nan
        out[f"closest_{k}"] = ((), v, {"units": var.edge_units})
    return out


AUDIT_COPIED = (
    "coverage_90",
    "coverage_90_uncalibrated",
    "coverage_90_uvlm_gp",
    "rmse_mf",
    "rmse_strip",
    "rmse_uvlm_gp",
    "interval_scale",
)
"""Variables of mf_audit.nc that front.nc repeats as ``audit_<name>`` (dim ``target``)."""


def _audit_vars(audit: xr.Dataset, search: xr.Dataset) -> dict[str, Any]:
    out: dict[str, Any] = {
        f"audit_{k}": (("target",), audit[k].values, dict(audit[k].attrs)) for k in AUDIT_COPIED
    }
    out["audit_target"] = (("target",), audit["target"].values)
    rounds = search["round"].values
    split = search["split"].values
    n = int(rounds.max()) + 1 if rounds.size else 0
    for name, code in (("initial", 0), ("holdout", 1), ("acquired", 2)):
        counts = [int(np.sum((rounds == r) & (split == code))) for r in range(n)]
        out[f"uvlm_runs_{name}"] = (("round",), np.array(counts, dtype=np.int32), {"units": "1"})
    out["audit_n_train"] = ((), np.int32(audit.attrs["n_train"]), {"units": "1"})
    out["audit_n_holdout"] = ((), np.int32(audit.attrs["n_holdout"]), {"units": "1"})
    return out


def run_design_front_verified(
    strip_path: str | os.PathLike,
    search_path: str | os.PathLike | None,
    audit_path: str | os.PathLike | None,
    uvlm_path: str | os.PathLike | None,
    spec: Mapping,
    mf_spec: Mapping,
    output: str | os.PathLike,
    *,
    command: str | None = None,
) -> xr.Dataset:
    """Rule ``design_front_verified``: ``front.nc`` = ``strip_front.nc`` (labelled as the
    strip model's screening) + the verified front of ``mf/search.nc`` (dim ``verified``: the
    direct UVLM values, the surrogate's 90 % bounds, the designs) + the closest design when
    nothing flies + the share of the picks the UVLM refutes. ``search_path`` None: the search
    did not run (an empty verified front, ``mf_ran = 0``)."""
    ds = load_netcdf(strip_path)
    _check_sha(strip_path, ds.attrs, spec)
    extra: dict[str, Any] = {"strip_front_label": STRIP_LABEL, **_refuted(uvlm_path)}
    if search_path is not None:
        search = load_netcdf(search_path)
        _check_sha(search_path, search.attrs, mf_spec)
        ds = ds.assign(_verified_vars(search))
        ds = ds.assign(_audit_vars(load_netcdf(audit_path), search))
        extra |= {
            "mf_ran": 1,
            "n_verified": int(search.attrs["n_verified"]),
            "binding_constraint": str(search.attrs["binding_constraint"]),
            "mf_config_sha256": str(search.attrs["config_sha256"]),
            "n_uvlm_runs": int(search.sizes["run"]),
            **{k: int(v) for k, v in search.attrs.items() if k.startswith("candidate_n_")},
        }
    else:
        extra |= {"mf_ran": 0, "n_verified": 0, "binding_constraint": ""}
    ds.attrs = {**ds.attrs, **extra}
    if command:
        ds.attrs["history"] = str(ds.attrs.get("history", "")) + f"; {command}"
    write_netcdf(ds, output)
    return ds
