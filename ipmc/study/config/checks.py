"""The config's checks: :func:`check_config` runs before Snakemake builds any job
(``Snakefile``).

It validates the config against the JSON schema (:mod:`ipmc.study.config.schema`; defaults
filled in place), then applies the checks a JSON schema cannot express: ``min <= max``, a whole
number of steps, Sobol sample counts, keys that refer to other keys, values inside the domains
of :data:`ipmc.study.domains.DOMAINS`, at most :data:`MAX_CHUNKS` chunk jobs per study; the
stages with sections of their own are checked by :mod:`ipmc.study.config.fidelity` and
:mod:`ipmc.study.config.design_search`. Every problem is reported at once
(:class:`~ipmc.study.config.errors.ConfigError`), one line each, naming the key path, the value
and what is allowed.
"""

from __future__ import annotations

import difflib
import itertools
import math
from collections.abc import Mapping
from decimal import Decimal, InvalidOperation
from pathlib import Path

from ipmc.study.config.design_search import check_design
from ipmc.study.config.errors import ConfigError, short
from ipmc.study.config.fidelity import check_fidelity
from ipmc.study.config.reading import marker_problems
from ipmc.study.config.schema import load_schema, validate_schema
from ipmc.study.config.spec import study_spec
from ipmc.study.domains import DOMAINS
from ipmc.study.experiments import axis_values, n_chunks

__all__ = ["KINDS", "MAX_CHUNKS", "check_config"]

MAX_CHUNKS = 1000
"""Most chunk jobs one study may create (Snakemake costs ~1-2 s per job: never a job per point)."""

KINDS = ("frequency_response", "operating_grid", "material_sweeps", "monte_carlo")


def _check_axis(path: str, axis: Mapping, problems: list[str]) -> None:
    keys = set(axis)
    if "values" in keys:
        other = sorted(keys - {"values"})
        if other:
            problems.append(
                f"{path}: give either `values` or `min`/`max` with `step` or `num`, not both "
                f"(found values and {', '.join(other)}). Several --configfile options are "
                "merged key by key, so an axis written in one form in one file and in the "
                "other form in the next gets both: write this axis in the same form in every "
                "file, or give one --configfile"
            )
            return
        values = list(axis["values"])
        if any(b <= a for a, b in itertools.pairwise(values)):
            problems.append(f"{path}.values: {short(values)} - must be strictly increasing")
        return
    missing = [k for k in ("min", "max") if k not in keys]
    if missing:
        problems.append(
            f"{path}: {short(dict(axis))} - missing {', '.join(missing)}; an axis is "
            "{values: [...]}, {min, max, step} or {min, max, num[, scale]}"
        )
        return
    lo, hi = axis["min"], axis["max"]
    if lo > hi:
        problems.append(f"{path}: min = {lo} > max = {hi}; allowed: min <= max")
        return
    if ("step" in keys) == ("num" in keys):
        problems.append(
            f"{path}: {short(dict(axis))} - give exactly one of `step` (spacing) or `num` "
            "(number of values)"
        )
        return
    scale = axis.get("scale", "linear")
    if "step" in keys:
        if scale == "log":
            problems.append(f"{path}.scale: 'log' needs `num`, not `step`")
        try:
            ratio = (Decimal(repr(float(hi))) - Decimal(repr(float(lo)))) / Decimal(
                repr(float(axis["step"]))
            )
        except (InvalidOperation, ZeroDivisionError):
            problems.append(f"{path}.step: {axis['step']} - must be > 0")
            return
        if ratio != ratio.to_integral_value():
            problems.append(
                f"{path}: max - min = {hi - lo:g} is not a whole number of steps of "
                f"{axis['step']} ({float(ratio):g} steps); allowed: max = min + k step"
            )
        elif ratio + 1 > 100000:
            problems.append(f"{path}: {int(ratio) + 1} values - allowed: at most 100000")
        return
    num = axis["num"]
    if num == 1 and lo != hi:
        problems.append(f"{path}: num = 1 needs min == max (got min = {lo}, max = {hi})")
    if num > 1 and lo == hi:
        problems.append(f"{path}: min == max = {lo} with num = {num}; allowed: min < max")
    if scale == "log" and lo <= 0:
        problems.append(f"{path}.min: {lo} - a log axis needs min > 0")


def _check_domain(path: str, name: str, values, problems: list[str]) -> None:
    """One problem for the first of ``values`` outside ``DOMAINS[name]`` (config units)."""
    domain = DOMAINS[name]
    for v in values:
        if not domain.contains(v):
            problems.append(
                f"{path}: {v} is outside the domain of {name}; allowed: {domain.allowed}"
            )
            return


def _check_distribution(path: str, name: str, dist: Mapping, problems: list[str]) -> None:
    kind = dist["distribution"]
    needs = {
        "normal": {"mean", "cov"},
        "lognormal": {"mean", "cov"},
        "uniform": {"lower", "upper"},
        "truncnorm": {"mean", "cov", "lower", "upper"},
    }[kind]
    given = set(dist) - {"distribution", "relative"}
    missing, extra = sorted(needs - given), sorted(given - needs)
    if missing or extra:
        parts = [f"missing {', '.join(missing)}"] * bool(missing)
        parts += [f"unexpected {', '.join(extra)}"] * bool(extra)
        problems.append(
            f"{path}: a {kind} distribution takes {', '.join(sorted(needs))}; {'; '.join(parts)}"
        )
        return
    if kind == "lognormal" and dist["mean"] <= 0:
        problems.append(f"{path}.mean: {dist['mean']} - a lognormal needs mean > 0")
        return
    _check_mass_outside(path, name, dist, problems)
    if "lower" in needs:
        if dist["lower"] >= dist["upper"]:
            problems.append(
                f"{path}: lower = {dist['lower']} >= upper = {dist['upper']}; "
                "allowed: lower < upper"
            )
        elif not dist.get("relative", True):
            _check_domain(f"{path}.lower", name, [dist["lower"]], problems)
            _check_domain(f"{path}.upper", name, [dist["upper"]], problems)
        elif dist["lower"] < 0:
            problems.append(
                f"{path}.lower: {dist['lower']} - a relative draw multiplies the nominal; "
                "allowed: lower >= 0"
            )


MAX_MASS_OUTSIDE = 1e-6
"""Most probability a Monte-Carlo marginal may put outside its input's domain
(:data:`~ipmc.study.domains.DOMAINS`): one draw in a million, fewer than one expected invalid
sample in the largest Monte-Carlo design the schema allows (65536 draws per point). The
shipped configs' widest normal (cov 0.05) puts Phi(-20) = 2.75e-89 below zero
(``python -c "import math; print(0.5 * math.erfc(20 / math.sqrt(2)))"``)."""


def _normal_cdf(x: float, mean: float, std: float) -> float:
    return 0.5 * math.erfc((mean - x) / (std * math.sqrt(2.0)))


def _mass_below(dist: Mapping, x: float) -> float:
    """P(X < x) of a normal, lognormal or uniform marginal (closed forms: no scipy.stats at
    config time, which costs ~0.4 s to import)."""
    kind = dist["distribution"]
    if kind == "uniform":
        lo, hi = float(dist["lower"]), float(dist["upper"])
        return min(max((x - lo) / (hi - lo), 0.0), 1.0)
    mean, cov = float(dist["mean"]), float(dist["cov"])
    if kind == "normal":
        return _normal_cdf(x, mean, cov * abs(mean)) if cov > 0 else float(mean < x)
    sigma = math.sqrt(math.log1p(cov * cov))  # lognormal (ipmc.study.experiments.marginal)
    if x <= 0:
        return 0.0
    return _normal_cdf(math.log(x), math.log(mean) - 0.5 * sigma * sigma, sigma)


def _check_mass_outside(path: str, name: str, dist: Mapping, problems: list[str]) -> None:
    """Refuse a marginal with more than :data:`MAX_MASS_OUTSIDE` outside the input's domain:
    of the value itself for an absolute draw, of ``multiplier > 0`` for a relative one of a
    positive input (value = multiplier x nominal)."""
    if dist["distribution"] in ("truncnorm", "uniform") or name not in DOMAINS:
        return  # bounded: their lower and upper are checked against the domain above
    domain, relative = DOMAINS[name], dist.get("relative", True)
    if relative and domain.lower < 0:
        return  # a multiplier of a signed input: its domain depends on the nominal
    lower, upper = (0.0, math.inf) if relative else (domain.lower, domain.upper)
    mass = _mass_below(dist, lower)
    if math.isfinite(upper):
        mass += 1.0 - _mass_below(dist, upper)
    if mass > MAX_MASS_OUTSIDE:
        where = "at multiplier <= 0 (value = multiplier x nominal)" if relative else (
            f"outside {domain.allowed}"
        )  # fmt: skip
        problems.append(
            f"{path}: this {dist['distribution']} marginal puts {mass:.3g} of its probability "
            f"{where}, more than the {MAX_MASS_OUTSIDE:g} allowed ({name}: {domain.long_name}"
            f", {domain.allowed}); use a lognormal (always > 0) or a truncnorm with lower and "
            "upper inside the domain"
        )


def _check_study(name: str, study: dict, problems: list[str]) -> None:
    path = f"studies.{name}"
    kind = study["kind"]
    for key in ("frequency", "voltage", "pitch", "speed"):
        if isinstance(study.get(key), Mapping) and kind != "material_sweeps":
            _check_axis(f"{path}.{key}", study[key], problems)
    if kind == "material_sweeps":
        missing = [s for s in study["species"] if s not in study["speed"]]
        if missing:
            problems.append(
                f"{path}.speed: no speed for species {', '.join(missing)}; every species of "
                f"{path}.species needs one (m/s)"
            )
        params = study["parameters"]
        for pname, setting in params.items():
            mode, axis = next(iter(setting.items()))
            before = len(problems)
            _check_axis(f"{path}.parameters.{pname}.{mode}", axis, problems)
            if mode == "value" and len(problems) == before:
                _check_domain(
                    f"{path}.parameters.{pname}.value", pname, axis_values(axis), problems
                )
        for i, pname in enumerate(study.get("one_at_a_time", [])):
            if pname not in params:
                problems.append(
                    f"{path}.one_at_a_time[{i}]: {pname!r} has no axis in {path}.parameters "
                    f"(defined: {', '.join(params)})"
                )
        seen = set()
        for i, pair in enumerate(study["two_way"]):
            for pname in pair:
                if pname not in params:
                    problems.append(
                        f"{path}.two_way[{i}]: {pname!r} has no axis in {path}.parameters "
                        f"(defined: {', '.join(params)})"
                    )
            if len(set(pair)) != 2:
                problems.append(f"{path}.two_way[{i}]: {pair} - a pair needs two distinct names")
            if frozenset(pair) in seen:
                problems.append(f"{path}.two_way[{i}]: {pair} - repeats an earlier pair")
            seen.add(frozenset(pair))
    if kind == "monte_carlo":
        n = study["n_samples"]
        if study["design"] == "sobol" and n & (n - 1):
            m = n.bit_length() - 1
            problems.append(
                f"{path}.n_samples: {n} - design 'sobol' needs a power of two "
                f"(e.g. {2**m} or {2 ** (m + 1)}); use design 'lhs' or 'random' otherwise"
            )
        for pname, dist in study["parameters"].items():
            _check_distribution(f"{path}.parameters.{pname}", pname, dist, problems)


def _check_model(model: Mapping, problems: list[str]) -> None:
    aero = model["aero"]
    lo, hi = aero["stall_angle_min"], aero["stall_angle_max"]
    if lo is not None and hi is not None and lo >= hi:
        problems.append(
            f"model.aero: stall_angle_min = {lo} >= stall_angle_max = {hi} (deg); "
            "allowed: stall_angle_min < stall_angle_max"
        )


def _check_stages(config: Mapping, problems: list[str]) -> None:
    """Cross-references of the analysis stages that JSON schema cannot express."""
    studies = config["studies"]
    mc = sorted(k for k, v in studies.items() if v.get("kind") == "monte_carlo")
    for section in ("uncertainty", "sensitivity", "surrogates", "fidelity"):
        block = config.get(section)
        if not isinstance(block, Mapping) or not block.get("enabled", True):
            continue
        name = block.get("study")
        if name not in mc:
            close = difflib.get_close_matches(str(name), mc, n=1)
            problems.append(
                f"{section}.study: {short(name)} - must name a monte_carlo study of "
                f"`studies`{f' (did you mean {close[0]!r}?)' if close else ''}; allowed: "
                f"{', '.join(mc) or '(none defined)'}, or set {section}.enabled: false"
            )
    sens = config.get("sensitivity")
    if isinstance(sens, Mapping) and sens.get("enabled", True):
        speeds = (sens.get("operating_point") or {}).get("speed") or {}
        missing = [sp for sp in sens.get("species", []) if sp not in speeds]
        if missing:
            problems.append(
                f"sensitivity.operating_point.speed: no speed for {', '.join(missing)}; "
                "allowed: a speed [m/s] for every species in sensitivity.species"
            )
        local = sens.get("local_surrogate") or {}
        n_train = local.get("n_train", 0)
        if local.get("design") == "sobol" and n_train & (n_train - 1):
            problems.append(
                f"sensitivity.local_surrogate.n_train: {n_train} - a sobol design needs a power "
                "of two; allowed: 8, 16, ..., 256, ... or design lhs | random"
            )
    _check_calibration_bounds(config.get("calibration"), problems)
    for section in ("surrogates", "fidelity"):
        block = config.get(section)
        if isinstance(block, Mapping) and block.get("enabled", True):
            for name, rng in (block.get("inputs") or {}).items():
                if isinstance(rng, Mapping) and {"min", "max"} <= set(rng):
                    if not rng["min"] < rng["max"]:
                        problems.append(
                            f"{section}.inputs.{name}: min = {rng['min']} >= max = "
                            f"{rng['max']}; allowed: min < max"
                        )
    check_fidelity(config, problems)


def _check_calibration_bounds(block, problems: list[str]) -> None:
    """Bound overrides of the calibration: lower < upper, both inside the parameter's domain."""
    if not isinstance(block, Mapping) or not block.get("enabled", True):
        return
    for name, pair in (block.get("bounds") or {}).items():
        path = f"calibration.bounds.{name}"
        if not pair[0] < pair[1]:
            problems.append(f"{path}: {short(pair)} - allowed: [lower, upper] with lower < upper")
        else:
            _check_domain(path, name, pair, problems)


def check_config(config: dict, schema_path: str | Path) -> dict:
    """Validate ``config`` in place (schema, then semantics); fill defaults; raise on problems.

    Raises
    ------
    ConfigError
        With one line per problem: ``key.path: value - what is wrong; allowed: ...``.
    """
    # an overlay marker left over (load_configs merges every one away) is named as such, not
    # as an unknown key
    problems = marker_problems(config) or validate_schema(config, load_schema(schema_path))
    if problems:
        raise ConfigError(problems)
    _check_model(config["model"], problems)
    for name, study in config["studies"].items():
        _check_study(name, study, problems)
    _check_stages(config, problems)
    check_design(config, problems, max_chunks=MAX_CHUNKS)
    if not problems:
        for name in config["studies"]:
            spec = study_spec(config, name)
            count = n_chunks(spec)
            if count > MAX_CHUNKS:
                problems.append(
                    f"studies.{name}.chunk_size: {spec['chunk_size']} makes {count} chunk jobs; "
                    f"allowed: at most {MAX_CHUNKS} jobs per study (raise chunk_size to at "
                    f"least {math.ceil(count * spec['chunk_size'] / MAX_CHUNKS)})"
                )
    if problems:
        raise ConfigError(problems)
    return config
