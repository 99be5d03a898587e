"""Stage `fidelity`, its Sobol job: UVLM-level Sobol indices of the sensitivity stage's operating
point through the multi-fidelity surrogates (config ``fidelity.sobol``).

Per species (:func:`fidelity_sobol`): the multi-fidelity surrogates ``UVLM = rho f_strip + beta
+ delta`` of the ``fidelity.sobol.targets`` (:mod:`ipmc.analysis.fidelity`) with voltage, pitch
and speed fixed at the ``sensitivity`` stage's operating point of that species
(:func:`operating_point`: the same config keys the sensitivity stage reads; a point outside the
fidelity design's box is refused, :func:`check_operating_point`), analysed by
:func:`ipmc.analysis.sensitivity.posterior_sobol` over the uncertain inputs of the fidelity
stage's ``monte_carlo`` study with their distributions
(:func:`ipmc.stages.sensitivity.study_problem`: the unit-cube transform of the Monte-Carlo
design). Sobol points outside the surrogate's box (the tails beyond its ``[q, 1 - q]``
quantiles) are moved onto its edge, as the sensitivity stage does with its surrogates, and
counted (``n_clipped``).

The intervals are only as good as the surrogate's own. Beside the indices the file records the
surrogate's held-out audit (:func:`ipmc.stages.fidelity_fit.fit_target`): the RMSE of the
multi-fidelity surrogate and of the strip theory alone, and the empirical coverage of its
central 90 % predictive intervals; a coverage below ``fidelity.sobol.coverage_min`` marks the
target's indices ``intervals optimistic`` (:data:`OPTIMISTIC`), no held-out point ``not
audited``. The indices are kept either way: they are the best UVLM-level estimate there is, but
not validated ones. The strip model's attached fraction on the Sobol sample is recorded too
(``separated_fraction``): where the strip flow separates the surrogate, fitted on attached flow,
extrapolates an attached-flow bound.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from ipmc.analysis.fidelity import MultiFidelitySurrogate, StripRegressor, load
from ipmc.analysis.sensitivity import INDICES, posterior_sobol, sobol_sample
from ipmc.analysis.surrogate import AUDIT_KEY
from ipmc.stages.sensitivity import study_problem
from ipmc.study.config import sha256_of
from ipmc.study.formats.fidelity import (
    ATTACHED_ROUNDING,
    AUDITED,
    INTERVAL_STATUS,
    NOT_AUDITED,
    OPTIMISTIC,
)
from ipmc.study.io import read_json, write_netcdf
from ipmc.study.provenance import provenance

__all__ = [
    "CONDITIONS",
    "COVERAGE_LEVEL",
    "FidelityPosterior",
    "check_operating_point",
    "fidelity_sobol",
    "operating_point",
    "run_fidelity_sobol",
]

log = logging.getLogger(__name__)

CONDITIONS = ("voltage", "pitch", "speed")
"""The operating conditions fixed at the sensitivity stage's point ([V], [deg], [m/s])."""

COVERAGE_LEVEL = "0.9"
"""Key of the audit's coverage that the threshold applies to (central 90 % intervals)."""

PITCH_ATOL = 1e-9
"""[deg] A fixed pitch of the surrogate equals the operating point's within this (both come
from config values; anything more is a different pitch)."""


def operating_point(sensitivity: Mapping, species: str) -> dict[str, float]:
    """``{voltage [V], pitch [deg], speed [m/s]}`` of ``species`` from the ``sensitivity``
    config section's ``operating_point`` (the point the strip-theory indices are computed at).
    ValueError when the section has no speed for the species."""
    op = sensitivity["operating_point"]
    speeds = op["speed"]
    if species not in speeds:
        raise ValueError(
            f"sensitivity.operating_point.speed has no speed for {species!r}; allowed: one of "
            f"{sorted(speeds)} (or add a speed [m/s] for it)"
        )
    return {
        "voltage": float(op["voltage"]),
        "pitch": float(op["pitch"]),
        "speed": float(speeds[species]),
    }


def check_operating_point(s: MultiFidelitySurrogate, point: Mapping[str, float]) -> dict:
    """The conditions of ``point`` that are inputs of ``s``, after checking each lies in the
    fidelity design's box (and a pitch the surrogate holds fixed equals the point's).

    ValueError naming the condition, its value and the box: the surrogate would extrapolate
    the discrepancy ``delta`` from nowhere near its training points.
    """
    names = list(s.input_names)
    fixed = dict(s.regressor.fixed) if isinstance(s.regressor, StripRegressor) else {}
    used = {}
    for name in CONDITIONS:
        value = float(point[name])
        if name in names:
            j = names.index(name)
            lo, hi = float(s.lower[j]), float(s.upper[j])
            if not lo <= value <= hi:
                raise ValueError(
                    f"the sensitivity operating point's {name} = {value:g} lies outside the "
                    f"fidelity design's box [{lo:g}, {hi:g}] of surrogate {s.name!r}; allowed: "
                    f"a {name} inside it (widen fidelity.inputs.{name} or move "
                    "sensitivity.operating_point)"
                )
            used[name] = value
        elif name in fixed and not abs(float(fixed[name]) - value) <= PITCH_ATOL:
            raise ValueError(
                f"the sensitivity operating point's {name} = {value:g} differs from the "
                f"{name} = {float(fixed[name]):g} surrogate {s.name!r} was fitted at; allowed: "
                f"{float(fixed[name]):g} (or make {name} a fidelity input)"
            )
        elif name not in fixed:
            raise ValueError(
                f"surrogate {s.name!r} has no {name} (inputs {names}, fixed {sorted(fixed)}); "
                "it cannot be placed at an operating point"
            )
    return used


class FidelityPosterior:
    """A multi-fidelity surrogate as a posterior of
    :func:`ipmc.analysis.sensitivity.posterior_sobol`, with operating conditions ``fixed`` and
    the analysis points clipped onto its box (:meth:`n_outside` counts them)."""

    def __init__(self, surrogate: MultiFidelitySurrogate, fixed: Mapping[str, float]):
        if not isinstance(surrogate, MultiFidelitySurrogate):
            raise TypeError(
                f"surrogate must be a MultiFidelitySurrogate, got {type(surrogate).__name__}"
            )
        self.surrogate = surrogate
        self.fixed = {k: float(v) for k, v in fixed.items()}

    def points(self, inputs: Mapping) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """The surrogate's inputs at the analysis points (the fixed conditions added, clipped
        onto its box) and which points had an input outside it."""
        s = self.surrogate
        n = np.shape(next(iter(inputs.values())))
        x, outside = {}, np.zeros(n, dtype=bool)
        for j, name in enumerate(s.input_names):
            v = np.full(n, self.fixed[name]) if name in self.fixed else np.asarray(inputs[name])
            lo, hi = float(s.lower[j]), float(s.upper[j])
            outside |= (v < lo) | (v > hi)
            x[name] = np.clip(np.asarray(v, dtype=float), lo, hi)
        return x, outside

    def n_outside(self, inputs: Mapping) -> int:
        """Points of ``inputs`` with at least one input outside the surrogate's box."""
        return int(self.points(inputs)[1].sum())

    def mean(self, inputs: Mapping) -> np.ndarray:
        """Posterior mean [target units] (the strip solver at the clipped points)."""
        return self.surrogate.mean(self.points(inputs)[0])

    def sample(self, inputs: Mapping, n_samples: int, seed: int) -> np.ndarray:
        """Joint realizations ``(n_samples, n)`` [target units]."""
        return self.surrogate.sample(self.points(inputs)[0], n_samples, seed)


def _audit_numbers(audit: Mapping, coverage_min: float) -> dict:
    """RMSE (multi-fidelity, strip alone), held-out count and 90 % coverage, and the verdict."""
    mf = audit.get("multi_fidelity") or {}
    coverage = (mf.get("coverage") or {}).get(COVERAGE_LEVEL)
    n_test = int(audit.get("n_test") or 0)
    if coverage is None or not n_test:
        status = NOT_AUDITED
    else:
        status = AUDITED if float(coverage) >= coverage_min else OPTIMISTIC
    return {
        "coverage": math.nan if coverage is None else float(coverage),
        "rmse": _number(mf.get("rmse")),
        "rmse_strip": _number((audit.get("low_fidelity") or {}).get("rmse")),
        "n_test": n_test,
        "status": status,
    }


def _number(value) -> float:
    return float(value) if isinstance(value, int | float) else math.nan


def _separated_fraction(s: MultiFidelitySurrogate, x: Mapping, attached_min: float) -> float:
    """Fraction of the (clipped) Sobol points where the strip model separates."""
    if not isinstance(s.regressor, StripRegressor):
        return math.nan
    out, reason = s.regressor.evaluate(x)
    frac = np.asarray(out["attached_fraction"], dtype=float)[reason == 0]
    if not frac.size:
        return math.nan
    return float(np.mean(frac < attached_min - ATTACHED_ROUNDING))


def fidelity_sobol(
    spec: Mapping,
    species: str,
    surrogates: Mapping[str, tuple[MultiFidelitySurrogate, Mapping]],
    point: Mapping[str, float],
    settings: Mapping,
) -> xr.Dataset:
    """UVLM-level Sobol indices of one species at an operating point (module docstring).

    Parameters
    ----------
    spec : mapping
        The fidelity stage's ``monte_carlo`` study specification (its ``parameters``).
    species : str
    surrogates : mapping
        ``{target: (surrogate, audit)}``: the multi-fidelity surrogates and their audits (the
        ``audit`` of the JSON beside each, :func:`ipmc.stages.fidelity_fit.fit_target`).
    point : mapping
        ``voltage`` [V], ``pitch`` [deg], ``speed`` [m/s] (:func:`operating_point`).
    settings : mapping
        ``fidelity.sobol``: ``n_base``, ``n_realizations``, ``n_bootstrap``, ``conf_level``,
        ``seed`` (the Saltelli sequence; bootstrap ``seed + 1``, realizations ``seed + 2``),
        ``coverage_min``; and ``attached_min`` (of ``fidelity``).

    Returns
    -------
    xarray.Dataset
        Dims ``(target, input, index)``: ``mean``, ``lower``, ``upper``, ``var_gp``,
        ``var_mc``, ``point``; per target ``status``, ``n_clipped``, ``separated_fraction``,
        ``audit_coverage_90``, ``audit_rmse``, ``audit_rmse_strip``, ``audit_n_test``,
        ``rho``, ``beta``, ``interval_status`` and ``intervals_optimistic``; attrs: species,
        the operating point, the settings.
    """
    if not surrogates:
        raise ValueError("surrogates must map at least one target to (surrogate, audit)")
    fixed = {t: check_operating_point(s, point) for t, (s, _) in surrogates.items()}
    problem, transform = study_problem(spec, species)
    for t, (s, _) in surrogates.items():
        missing = [n for n in problem["names"] if n not in s.input_names]
        if missing:
            raise ValueError(
                f"surrogate {t!r} lacks the uncertain inputs {missing} of the study; its "
                f"inputs: {list(s.input_names)}"
            )
    n_base, seed = int(settings["n_base"]), int(settings["seed"])
    _, sample = sobol_sample(problem, n_base, seed=seed, transform=transform)
    parts, rows = [], []
    for t, (s, audit) in surrogates.items():
        post = FidelityPosterior(s, fixed[t])
        ds = posterior_sobol(
            post,
            problem,
            n_base,
            n_realizations=int(settings["n_realizations"]),
            n_bootstrap=int(settings["n_bootstrap"]),
            conf_level=float(settings["conf_level"]),
            seed=seed,
            sample_seed=seed + 2,
            transform=transform,
        )
        parts.append(ds.expand_dims(target=[t]))
        row = _audit_numbers(audit, float(settings["coverage_min"]))
        row["n_clipped"] = post.n_outside(sample)
        row["separated"] = _separated_fraction(
            s, post.points(sample)[0], float(settings["attached_min"])
        )
        row.update(rho=s.rho, beta=s.beta, units=s.target_units)
        rows.append(row)
    out = xr.concat(parts, dim="target", combine_attrs="drop_conflicts")
    out = out.assign(_per_target(list(surrogates), rows))
    out.attrs.update(_attrs(problem, species, point, settings, out.attrs))
    return out


def _per_target(targets: Sequence[str], rows: Sequence[Mapping]) -> dict[str, xr.DataArray]:
    def col(key, dtype=float):
        return np.array([r[key] for r in rows], dtype=dtype)

    level = f"{100 * float(COVERAGE_LEVEL):g} %"
    spec = {
        "n_clipped": (col("n_clipped", np.int64), "1", "Sobol points outside the surrogate's "
                      "box (predicted at its edge)"),
        "separated_fraction": (col("separated"), "1", "fraction of the Sobol points where the "
                               "strip model separates (the surrogate extrapolates there)"),
        "audit_coverage_90": (col("coverage"), "1", f"held-out coverage of the surrogate's "
                              f"central {level} predictive intervals (attached test points)"),
        "audit_rmse": (col("rmse"), None, "held-out RMSE of the multi-fidelity surrogate"),
        "audit_rmse_strip": (col("rmse_strip"), None, "held-out RMSE of the strip theory alone"),
        "audit_n_test": (col("n_test", np.int64), "1", "attached held-out UVLM points"),
        "rho": (col("rho"), "1", "fitted scale of the strip theory (UVLM = rho strip + beta + "
                "delta)"),
        "beta": (col("beta"), None, "fitted offset of the multi-fidelity surrogate"),
        INTERVAL_STATUS: (col("status", str), None, f"{AUDITED} | {OPTIMISTIC} | "
                            f"{NOT_AUDITED}: the held-out {level} coverage against coverage_min"),
        "intervals_optimistic": (col("status", str) != AUDITED, None, "the intervals rest on a "
                                 "surrogate whose held-out coverage is short or unknown"),
    }  # fmt: skip
    units = [str(r["units"]) for r in rows]
    out = {}
    for name, (values, unit, long_name) in spec.items():
        attrs = {"long_name": long_name}
        if unit is not None:
            attrs["units"] = unit
        elif name in ("audit_rmse", "audit_rmse_strip", "beta"):
            attrs["comment"] = "units per target: " + ", ".join(
                f"{t} {u}" for t, u in zip(targets, units, strict=True)
            )
        out[name] = xr.DataArray(values, dims="target", coords={"target": list(targets)},
                                 attrs=attrs)  # fmt: skip
    return out


def _attrs(problem, species, point, settings, existing) -> dict:
    return {
        "title": f"UVLM-level Sobol indices of {species} through the multi-fidelity surrogates",
        "Conventions": "CF-1.8",
        "species": species,
        "voltage": float(point["voltage"]),
        "pitch_deg": float(point["pitch"]),
        "speed": float(point["speed"]),
        "n_base": int(settings["n_base"]),
        "n_realizations": int(settings["n_realizations"]),
        "n_bootstrap": int(settings["n_bootstrap"]),
        "conf_level": float(settings["conf_level"]),
        "seed": int(settings["seed"]),
        "coverage_min": float(settings["coverage_min"]),
        "attached_min": float(settings["attached_min"]),
        "indices": " ".join(INDICES),
        "input_distributions": "; ".join(
            f"{n}: {d}" for n, d in zip(problem["names"], problem["dists"], strict=True)
        ),
        "method": existing.get("method", ""),
    }


def run_fidelity_sobol(
    spec: Mapping,
    species: str,
    settings: Mapping,
    sensitivity: Mapping,
    surrogate_paths: Sequence,
    output,
    *,
    command: str | None = None,
    threads: int = 1,
) -> xr.Dataset:
    """Rule ``fidelity_sobol``: load the surrogates (``{target}.nc`` beside ``{target}.json``),
    :func:`fidelity_sobol` at :func:`operating_point`, written as a sealed CF file."""
    point = operating_point(sensitivity, species)
    surrogates = {}
    for path in surrogate_paths:
        s = load(path)
        meta = read_json(str(path)[: -len(".nc")] + ".json")
        surrogates[s.name] = (s, meta.get(AUDIT_KEY) or {})
    with threadpool_limits(limits=threads):
        result = fidelity_sobol(spec, species, surrogates, point, settings)
    result.attrs.update(provenance(command))
    result.attrs["config_sha256"] = sha256_of(
        {"sobol": dict(settings), "study": spec, "operating_point": point}
    )
    write_netcdf(result, output)
    for t in result["target"].values:
        sel = result.sel(target=t)
        log.info(
            "%s %s: ST %s; held-out coverage %.2f (%s)",
            species,
            t,
            dict(
                zip(
                    sel["input"].values.tolist(),
                    np.round(sel["mean"].sel(index="ST").values, 3).tolist(),
                    strict=True,
                )
            ),
            float(sel["audit_coverage_90"]),
            str(sel["interval_status"].values),
        )
    return result
