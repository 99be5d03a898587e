"""Side-by-side Sobol indices of the solver and a surrogate, with a disagreement flag."""

from __future__ import annotations

import numpy as np
import xarray as xr

from ipmc.analysis.sensitivity.problem import INPUT_DIM, TARGET_DIM

__all__ = ["COMPARE_VARIABLES", "INDEX_DIM", "compare"]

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
