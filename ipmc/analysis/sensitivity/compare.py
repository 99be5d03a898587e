"""Solver vs surrogate Sobol indices: :func:`compare` (two bootstrap intervals) and
:func:`agreement` (the solver against a surrogate's posterior interval)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from ipmc.analysis.sensitivity.problem import INPUT_DIM, TARGET_DIM

__all__ = [
    "AGREEMENT_CODES",
    "AGREEMENT_RULE",
    "AGREE_CODES",
    "COMPARE_VARIABLES",
    "INDEX_DIM",
    "agreement",
    "compare",
    "resolution_bounds",
]

INDEX_DIM = "index"
"""Dimension of :func:`compare`'s result over the index kinds ``S1`` and ``ST``."""

COMPARE_VARIABLES = ("direct", "direct_conf", "surrogate", "surrogate_conf", "difference")
"""Variables of :func:`compare`'s result on ``(target, input, index)`` (plus ``disagree``)."""


def compare(direct: xr.Dataset, surrogate: xr.Dataset) -> xr.Dataset:
    """Side-by-side Sobol indices of the solver and a surrogate, with a disagreement flag.

    Rule: an index disagrees when ``|S_direct - S_surrogate| > conf_direct + conf_surrogate``,
    i.e. when the two confidence intervals do not overlap. This is deliberately conservative
    (for independent estimates the combined half-width would be ``sqrt(c_d^2 + c_s^2)``, which
    flags more); a flag therefore means a real discrepancy, not noise. NaN indices never flag.

    Returns dims ``(target, input, index)`` with ``index`` in ``("S1", "ST")`` and variables
    ``direct``, ``direct_conf``, ``surrogate``, ``surrogate_conf``, ``difference``,
    ``disagree``; ``n_disagree`` counts the flags per target.
    """
    for name, ds in (("direct", direct), ("surrogate", surrogate)):
        if not isinstance(ds, xr.Dataset):
            raise TypeError(f"{name} must be an xarray.Dataset, got {type(ds).__name__}")
        missing = [v for v in ("S1", "S1_conf", "ST", "ST_conf") if v not in ds]
        if missing:
            raise ValueError(f"{name} is not a sobol_indices result: missing {missing!r}")
    targets = [t for t in direct[TARGET_DIM].values if t in set(surrogate[TARGET_DIM].values)]
    inputs = list(direct[INPUT_DIM].values)
    if sorted(inputs) != sorted(surrogate[INPUT_DIM].values):
        raise ValueError(
            f"direct and surrogate have different inputs: {inputs!r} vs "
            f"{list(surrogate[INPUT_DIM].values)!r}"
        )
    if not targets:
        raise ValueError("direct and surrogate have no target in common")
    sel = {TARGET_DIM: targets, INPUT_DIM: inputs}
    index = xr.DataArray(["S1", "ST"], dims=INDEX_DIM, name=INDEX_DIM)

    def pick(ds, suffix):
        return xr.concat([ds[f"S1{suffix}"].sel(sel), ds[f"ST{suffix}"].sel(sel)], dim=index)

    d, dc = pick(direct, ""), pick(direct, "_conf")
    s, sc = pick(surrogate, ""), pick(surrogate, "_conf")
    diff = d - s
    disagree = (np.abs(diff) > dc + sc).fillna(False)
    dims = (TARGET_DIM, INPUT_DIM, INDEX_DIM)
    parts = dict(zip(COMPARE_VARIABLES, (d, dc, s, sc, diff), strict=True))
    out = xr.Dataset({k: v.transpose(*dims) for k, v in {**parts, "disagree": disagree}.items()})
    out["n_disagree"] = out["disagree"].sum((INPUT_DIM, INDEX_DIM))
    for v in COMPARE_VARIABLES:
        out[v].attrs = {"units": "1"}
    out["disagree"].attrs = {
        "long_name": "|direct - surrogate| > direct_conf + surrogate_conf (intervals disjoint)"
    }
    out.attrs.update(
        {
            "rule": "disagree where |S_direct - S_surrogate| > conf_direct + conf_surrogate",
            "n_base_direct": direct.attrs.get("n_base", -1),
            "n_base_surrogate": surrogate.attrs.get("n_base", -1),
        }
    )
    return out


AGREEMENT_CODES = {
    "inside": "the solver's estimate lies inside the surrogate's posterior interval",
    "overlap": "the solver's interval overlaps the posterior interval (its estimate is outside)",
    "within_resolution": "the intervals are disjoint, but the solver's interval reaches the "
    "bounds the surrogate's measured error 1 - Q^2 allows: the posterior interval is too narrow",
    "solver_above": "the solver's interval lies above even what the surrogate's error allows",
    "solver_below": "the solver's interval lies below even what the surrogate's error allows",
    "not_comparable": "an index is NaN (non-finite or constant output, or no surrogate)",
}
"""Codes of :func:`agreement` and their meaning; the first two are agreement."""

AGREE_CODES = ("inside", "overlap")

AGREEMENT_RULE = (
    "agree where the solver's interval [S - c, S + c] (estimate S, bootstrap half-width c) "
    "overlaps the surrogate's posterior interval [lower, upper] (inside: lower <= S <= upper, "
    "else overlap); otherwise within_resolution where [S - c, S + c] overlaps the bounds of "
    "resolution_bounds(min(lower, point), max(upper, point), 1 - Q^2), else solver_above or "
    "solver_below"
)


def resolution_bounds(low, high, r):
    """The range of the solver's index consistent with a surrogate index in ``[low, high]`` when
    the surrogate's error has the fraction ``r = 1 - Q^2`` of the solver's variance:
    ``((sqrt(low) (1 - sqrt(r)) - sqrt(r))_+^2, (sqrt(high) (1 + sqrt(r)) + sqrt(r))^2)``.

    Derivation: the unnormalised first-order and total effects, ``V_j(h) = Var E[h | x_j]`` and
    ``T_j(h) = E Var(h | x_~j)``, are squared seminorms of ``h``, so for the solver ``g = f + e``
    (``f`` the surrogate's mean, ``e`` its error) the triangle inequality gives
    ``|sqrt(T_j(g)) - sqrt(T_j(f))| <= sqrt(T_j(e))``, with ``T_j(e) <= E e^2 = r Var g``
    (the definition of ``Q^2`` on the analysis's distribution); and
    ``(1 - sqrt(r))^2 <= Var f / Var g <= (1 + sqrt(r))^2``. Dividing by ``Var g`` gives the
    bounds (the same for ``V_j``). Negative ``low``, ``high`` count as 0.
    """
    lo = np.sqrt(np.maximum(low, 0.0))
    hi = np.sqrt(np.maximum(high, 0.0))
    e = np.sqrt(np.maximum(r, 0.0))
    return np.square(np.maximum(lo * (1.0 - e) - e, 0.0)), np.square(hi * (1.0 + e) + e)


def agreement(
    direct: xr.Dataset, posterior: xr.Dataset, resolution: xr.DataArray | None = None
) -> xr.Dataset:
    """Per index, whether the solver's Sobol index agrees with a surrogate's posterior interval.

    ``direct`` is a :func:`~ipmc.analysis.sensitivity.sobol_indices` result (dims target,
    input: ``S1``, ``S1_conf``, ``ST``, ``ST_conf``); ``posterior`` holds ``lower``, ``upper``
    and ``point`` with dims (target, input, index) (index ``S1``, ``ST``: stacked
    :func:`~ipmc.analysis.sensitivity.posterior_sobol` results); ``resolution`` (dims target)
    is ``r = 1 - Q^2`` of each surrogate on the analysis's distribution (default 0).

    Rule (:data:`AGREEMENT_RULE`, codes :data:`AGREEMENT_CODES`): the two *agree* when the
    solver's own interval (its estimate +- its bootstrap half-width: the solver's Monte-Carlo
    error) overlaps the posterior interval (the surrogate's and its own Monte-Carlo error): if
    both cover the true index they overlap, so a disagreement is a discrepancy at their levels.
    A disagreement is explained as ``within_resolution`` when the solver's interval still
    reaches the range that the measured ``Q^2`` guarantees (:func:`resolution_bounds`): the
    posterior interval, conditioned on the fitted hyperparameters, is then too narrow (typically
    an input whose length scale the fit put at its upper bound, so that no realization varies
    with it). Beyond that range it is ``solver_above`` or ``solver_below``. NaN on either side:
    ``not_comparable``.

    Returns dims (target, input, index): ``direct``, ``direct_conf`` (the solver's indices on
    the ``index`` dim), ``agreement`` (a code of :data:`AGREEMENT_CODES`), ``agree`` (bool);
    per target ``n_agree`` and ``n_inside``.
    """
    for name, ds, need in (
        ("direct", direct, ("S1", "S1_conf", "ST", "ST_conf")),
        ("posterior", posterior, ("lower", "upper", "point")),
    ):
        if not isinstance(ds, xr.Dataset):
            raise TypeError(f"{name} must be an xarray.Dataset, got {type(ds).__name__}")
        missing = [v for v in need if v not in ds]
        if missing:
            raise ValueError(f"{name} lacks the variables {missing!r}")
    targets = [t for t in posterior[TARGET_DIM].values if t in set(direct[TARGET_DIM].values)]
    if not targets:
        raise ValueError("direct and posterior have no target in common")
    sel = {TARGET_DIM: targets, INPUT_DIM: list(direct[INPUT_DIM].values)}
    dims = (TARGET_DIM, INPUT_DIM, INDEX_DIM)
    index = xr.DataArray(["S1", "ST"], dims=INDEX_DIM, name=INDEX_DIM)
    s = xr.concat([direct["S1"].sel(sel), direct["ST"].sel(sel)], dim=index).transpose(*dims)
    c = xr.concat([direct["S1_conf"].sel(sel), direct["ST_conf"].sel(sel)], dim=index)
    c = c.transpose(*dims)
    post = posterior.sel(sel).sel({INDEX_DIM: ["S1", "ST"]}).transpose(*dims, ...)
    lo, hi, point = post["lower"], post["upper"], post["point"]
    r = 0.0 if resolution is None else resolution.sel({TARGET_DIM: targets})
    env_lo, env_hi = resolution_bounds(np.minimum(lo, point), np.maximum(hi, point), r)
    finite = np.isfinite(s) & np.isfinite(c) & np.isfinite(lo) & np.isfinite(hi)
    finite &= np.isfinite(point) & np.isfinite(r)
    code = xr.where(s - c > env_hi, "solver_above", "solver_below")
    code = xr.where((s + c >= env_lo) & (s - c <= env_hi), "within_resolution", code)
    code = xr.where((s + c >= lo) & (s - c <= hi), "overlap", code)
    code = xr.where((s >= lo) & (s <= hi), "inside", code)
    code = xr.where(finite, code, "not_comparable").astype(str).transpose(*dims)
    agree = code.isin(list(AGREE_CODES))
    out = xr.Dataset(
        {
            "direct": s.assign_attrs(units="1", long_name="solver's Sobol index"),
            "direct_conf": c.assign_attrs(
                units="1", long_name="half-width of the solver's bootstrap interval"
            ),
            "agreement": code.assign_attrs(long_name=" | ".join(AGREEMENT_CODES)),
            "agree": agree.assign_attrs(long_name=AGREEMENT_RULE),
        }
    )
    out["n_agree"] = agree.sum((INPUT_DIM, INDEX_DIM)).assign_attrs(units="1")
    out["n_inside"] = (code == "inside").sum((INPUT_DIM, INDEX_DIM)).assign_attrs(units="1")
    out.attrs["agreement_rule"] = AGREEMENT_RULE
    return out
