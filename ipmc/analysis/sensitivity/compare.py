"""Side-by-side Sobol indices of the solver and a surrogate, with a disagreement flag."""

from __future__ import annotations

import numpy as np
import xarray as xr

__all__ = ["compare"]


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
    targets = [t for t in direct["target"].values if t in set(surrogate["target"].values)]
    inputs = list(direct["input"].values)
    if sorted(inputs) != sorted(surrogate["input"].values):
        raise ValueError(
            f"direct and surrogate have different inputs: {inputs!r} vs "
            f"{list(surrogate['input'].values)!r}"
        )
    if not targets:
        raise ValueError("direct and surrogate have no target in common")
    sel = {"target": targets, "input": inputs}
    index = xr.DataArray(["S1", "ST"], dims="index", name="index")

    def pick(ds, suffix):
        return xr.concat([ds[f"S1{suffix}"].sel(sel), ds[f"ST{suffix}"].sel(sel)], dim=index)

    d, dc = pick(direct, ""), pick(direct, "_conf")
    s, sc = pick(surrogate, ""), pick(surrogate, "_conf")
    diff = d - s
    disagree = (np.abs(diff) > dc + sc).fillna(False)
    out = xr.Dataset(
        {
            "direct": d.transpose("target", "input", "index"),
            "direct_conf": dc.transpose("target", "input", "index"),
            "surrogate": s.transpose("target", "input", "index"),
            "surrogate_conf": sc.transpose("target", "input", "index"),
            "difference": diff.transpose("target", "input", "index"),
            "disagree": disagree.transpose("target", "input", "index"),
        }
    )
    out["n_disagree"] = out["disagree"].sum(("input", "index"))
    for v in ("direct", "direct_conf", "surrogate", "surrogate_conf", "difference"):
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
