"""Uncertainty propagation statistics of a Monte-Carlo cube (lazy, dask-friendly).

Input: an :class:`xarray.Dataset` with a sample dimension (default ``"sample"``) plus any
operating-point dimensions (voltage, speed, species, ...), numpy- or dask-backed. Output:
per output variable and operating point

- :func:`summarize`: mean, standard deviation, standard error of the mean and the 5/50/95 %
  quantiles along a ``statistic`` dimension, and the number of valid (finite) samples;
- :func:`probability_positive`: ``P(x > 0)`` with a Wilson score (default) or Clopper-Pearson
  interval, e.g. for the net lift of a pair and for thrust;
- :func:`convergence`: running mean and its standard error at checkpoints ``N_k`` and the
  coefficient-of-variation stopping rule ``se(N) <= max(tol |mean(N)|, atol)``;
- :func:`analyze_monte_carlo`: all of the above in one Dataset (what the pipeline stores as
  ``results/uncertainty/{species}.nc``).

Non-finite samples (failed solver points) are excluded from every statistic and counted in
``n_valid``; they are never replaced.

Scaling to cubes larger than memory
-----------------------------------
Means, variances, counts and running sums are plain reductions/scans along the sample
dimension that dask evaluates chunk by chunk with any chunking. Exact quantiles are not: they
need all samples of an operating point at once (xarray refuses a chunked core dimension). The
functions here therefore rechunk to ``{sample: -1, other dims: "auto"}`` before taking
quantiles: each chunk holds *all samples of a block of operating points*, so memory is bounded
by dask's ``array.chunk-size`` per task no matter how large the cube is. Chunk the Monte-Carlo
cube over operating points, not samples, when writing it, and this rechunk is free.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr
from scipy import special

from ipmc.physics.checks import check_choice, check_in_range, check_int_at_least

__all__ = [
    "CONF_LEVEL_ATTR",
    "INTERVAL_METHOD_ATTR",
    "STATISTIC",
    "analyze_monte_carlo",
    "convergence",
    "default_checkpoints",
    "p_positive_names",
    "probability_positive",
    "quantile_label",
    "summarize",
]

QUANTILES = (0.05, 0.5, 0.95)

STATISTIC = "statistic"
"""Dimension of :func:`summarize`'s statistics (``mean``, ``std``, ``sem``, quantile labels)."""

CONF_LEVEL_ATTR = "conf_level"
"""Global attribute of :func:`analyze_monte_carlo`'s result: level of the P(> 0) intervals."""

INTERVAL_METHOD_ATTR = "interval_method"
"""Global attribute of :func:`analyze_monte_carlo`'s result: ``wilson`` or ``clopper_pearson``."""


def quantile_label(q: float) -> str:
    """Label of quantile ``q`` on the :data:`STATISTIC` dimension: 0.05 -> ``"q05"``."""
    return f"q{round(100 * q):02d}"


def p_positive_names(variable: str) -> tuple[str, str, str]:
    """Names of ``P(variable > 0)`` and of its interval's lower and upper bounds in the result
    of :func:`analyze_monte_carlo`."""
    base = f"{variable}_p_positive"
    return base, f"{base}_lower", f"{base}_upper"


def _sample_vars(ds: xr.Dataset, sample_dim: str, variables: Sequence[str] | None) -> list[str]:
    if sample_dim not in ds.dims:
        raise ValueError(
            f"sample_dim {sample_dim!r} is not a dimension of the dataset; it has "
            f"{sorted(map(str, ds.dims))!r}"
        )
    if variables is None:
        return [
            str(v)
            for v, da in ds.data_vars.items()
            if sample_dim in da.dims and np.issubdtype(da.dtype, np.number)
        ]
    for v in variables:
        if v not in ds.data_vars:
            raise ValueError(f"variable {v!r} not in the dataset; it has {sorted(ds.data_vars)!r}")
        if sample_dim not in ds[v].dims:
            raise ValueError(f"variable {v!r} has no {sample_dim!r} dimension")
    return list(variables)


def _as_dataset(x, sample_dim) -> xr.Dataset:
    if isinstance(x, xr.DataArray):
        return x.to_dataset(name=x.name or "x")
    if isinstance(x, xr.Dataset):
        return x
    arr = np.asarray(x, dtype=float)
    dims = [sample_dim] + [f"dim_{i}" for i in range(1, arr.ndim)]
    return xr.Dataset({"x": (dims, arr)})


def _one_variable(x, sample_dim: str, caller: str) -> xr.DataArray:
    """``x`` (a DataArray, a Dataset of one variable or an array) as a DataArray with the
    dimension ``sample_dim``; ValueError otherwise (``caller`` names the function)."""
    if isinstance(x, xr.Dataset):
        if len(x.data_vars) != 1:
            raise ValueError(f"{caller} takes one variable (a DataArray)")
        x = next(iter(x.data_vars.values()))
    if not isinstance(x, xr.DataArray):
        x = _as_dataset(x, sample_dim)["x"]
    if sample_dim not in x.dims:
        raise ValueError(f"sample_dim {sample_dim!r} is not a dimension of x ({x.dims!r})")
    return x


def _finite(da: xr.DataArray) -> xr.DataArray:
    """NaN where ``da`` is not finite (inf would otherwise poison the sums)."""
    da = da.astype(float)
    return da.where(np.isfinite(da))


def _quantile_ready(da: xr.DataArray, sample_dim: str) -> xr.DataArray:
    """Rechunk a dask array so the sample dim is one chunk and other dims are auto-sized."""
    if da.chunks is None:
        return da
    return da.chunk({d: (-1 if d == sample_dim else "auto") for d in da.dims})


def summarize(
    cube,
    sample_dim: str = "sample",
    *,
    variables: Sequence[str] | None = None,
    quantiles: Sequence[float] = QUANTILES,
) -> xr.Dataset:
    """Mean, std, sem and quantiles of every variable along ``sample_dim``.

    Returns a Dataset with the same variable names, dims ``(statistic, *operating dims)``,
    ``statistic`` in ``("mean", "std", "sem", "q05", "q50", "q95")`` (quantile labels follow
    ``quantiles``), the variable's attrs kept, and ``{name}_n_valid`` (finite samples). ``std``
    uses ``ddof=1``; ``sem = std / sqrt(n_valid)``. Lazy in, lazy out.
    """
    ds = _as_dataset(cube, sample_dim)
    names = _sample_vars(ds, sample_dim, variables)
    qs = [float(q) for q in quantiles]
    for q in qs:
        check_in_range("quantiles", q, 0.0, 1.0)
    labels = ["mean", "std", "sem"] + [quantile_label(q) for q in qs]
    if len(set(labels)) != len(labels):
        raise ValueError(f"quantiles must be distinct at percent resolution, got {qs!r}")
    out = xr.Dataset()
    for v in names:
        da = _finite(ds[v])
        n = da.notnull().sum(sample_dim)
        mean = da.mean(sample_dim, skipna=True)
        std = da.std(sample_dim, ddof=1, skipna=True)
        sem = std / np.sqrt(n.where(n > 0))
        qda = _quantile_ready(da, sample_dim).quantile(qs, dim=sample_dim, skipna=True)
        parts = [mean, std, sem] + [qda.sel(quantile=q, drop=True) for q in qs]
        stacked = xr.concat(
            [p.drop_vars("quantile", errors="ignore") for p in parts],
            dim=xr.DataArray(labels, dims=STATISTIC, name=STATISTIC),
            coords="minimal",
        )
        out[v] = stacked.transpose(STATISTIC, ...)
        out[v].attrs = dict(ds[v].attrs)
        out[f"{v}_n_valid"] = n.astype(np.int64)
        out[f"{v}_n_valid"].attrs = {"units": "1", "long_name": f"finite samples of {v}"}
    out[STATISTIC].attrs = {"long_name": "sample statistic (std with ddof=1; sem = std/sqrt(n))"}
    out.attrs.update({"sample_dim": sample_dim, "quantiles": qs})
    return out


def probability_positive(
    x,
    sample_dim: str = "sample",
    *,
    conf_level: float = 0.95,
    method: str = "wilson",
) -> xr.Dataset:
    """``P(x > 0)`` over ``sample_dim`` with a binomial confidence interval.

    ``method="wilson"`` is the Wilson score interval (good coverage also near 0 and 1);
    ``"clopper_pearson"`` the exact (conservative) beta interval. Non-finite samples are
    excluded. Returns ``p``, ``lower``, ``upper``, ``n_positive``, ``n_valid`` per operating
    point (NaN where ``n_valid = 0``).
    """
    check_in_range("conf_level", conf_level, 0.5, 0.9999)
    check_choice("method", method, ("wilson", "clopper_pearson"))
    x = _one_variable(x, sample_dim, "probability_positive")
    da = _finite(x)
    n = da.notnull().sum(sample_dim).astype(float)
    k = (da > 0).sum(sample_dim).astype(float)
    nn = n.where(n > 0)
    p = k / nn
    alpha = 1.0 - conf_level
    if method == "wilson":
        # Wilson (1927) score interval
        z = special.ndtri(1.0 - alpha / 2.0)  # the normal quantile (scipy.stats.norm.ppf's own)
        denom = 1.0 + z**2 / nn
        centre = (p + z**2 / (2.0 * nn)) / denom
        half = z / denom * np.sqrt(p * (1.0 - p) / nn + z**2 / (4.0 * nn**2))
        lower, upper = (centre - half).clip(0.0, 1.0), (centre + half).clip(0.0, 1.0)
        # exactly 0 at k = 0 and 1 at k = n (centre -/+ half cancels there only to rounding,
        # which would leave the estimate outside its own interval)
        lower, upper = lower.where(k > 0, 0.0).where(n > 0), upper.where(k < n, 1.0).where(n > 0)
    else:
        # Clopper & Pearson (1934): beta quantiles, lower = 0 at k = 0, upper = 1 at k = n
        def _cp(kk, nv):
            with np.errstate(invalid="ignore"):
                lo = np.where(kk > 0, special.betaincinv(kk, nv - kk + 1, alpha / 2), 0.0)
                hi = np.where(kk < nv, special.betaincinv(kk + 1, nv - kk, 1 - alpha / 2), 1.0)
            bad = ~(nv > 0)
            return np.where(bad, np.nan, lo), np.where(bad, np.nan, hi)

        lower, upper = xr.apply_ufunc(
            _cp, k, n, output_core_dims=[[], []], dask="parallelized", output_dtypes=[float, float]
        )
    name = x.name or "x"
    out = xr.Dataset(
        {
            "p": p.assign_attrs(units="1", long_name=f"estimated P({name} > 0)"),
            "lower": lower.assign_attrs(units="1", long_name=f"{conf_level:g} interval, lower"),
            "upper": upper.assign_attrs(units="1", long_name=f"{conf_level:g} interval, upper"),
            "n_positive": k.astype(np.int64).assign_attrs(units="1"),
            "n_valid": n.astype(np.int64).assign_attrs(units="1"),
        }
    )
    out.attrs.update({"method": method, "conf_level": conf_level})
    return out


def default_checkpoints(n: int, first: int = 16) -> np.ndarray:
    """Powers of two from ``first`` up to ``n``, plus ``n`` itself."""
    check_int_at_least("n", n, 1)
    pts = [2**k for k in range(int(np.log2(first)), int(np.floor(np.log2(n))) + 1) if 2**k < n]
    return np.array([*pts, n], dtype=np.int64)


def convergence(
    x,
    sample_dim: str = "sample",
    *,
    checkpoints: Sequence[int] | None = None,
    tol: float = 0.01,
    atol: float = 0.0,
) -> xr.Dataset:
    """Running mean and its standard error vs N, and the CoV stopping rule.

    At each checkpoint ``N_k`` (default: powers of two and the full N) the mean and standard
    error of the first ``N_k`` samples (finite ones only) are computed from cumulative sums of
    ``x - shift`` (``shift`` = the overall mean, so the variance formula does not cancel).
    The rule is met at ``N_k`` when ``se(N_k) <= max(tol * |mean(N_k)|, atol)`` (``tol`` is the
    target coefficient of variation of the mean estimate; ``atol`` [units of x] keeps outputs
    whose mean is ~0, such as a net lift near break-even, from never converging).

    Returns ``running_mean``, ``running_se``, ``cov`` with dims ``(n, *operating dims)``;
    ``converged`` (rule met at the full N) and ``n_converged`` (the smallest checkpoint from
    which the rule holds at every later checkpoint; -1 if never).
    """
    check_in_range("tol", tol, 0.0, np.inf)
    check_in_range("atol", atol, 0.0, np.inf)
    x = _one_variable(x, sample_dim, "convergence")
    n_total = x.sizes[sample_dim]
    cps = default_checkpoints(n_total) if checkpoints is None else np.asarray(checkpoints)
    cps = np.unique(cps.astype(np.int64))
    if cps.size == 0 or cps[0] < 2 or cps[-1] > n_total:
        raise ValueError(f"checkpoints must lie in [2, {n_total}] (the sample size), got {cps!r}")
    da = _finite(x)
    shift = da.mean(sample_dim, skipna=True).fillna(0.0)
    valid = da.notnull()
    dev = (da - shift).fillna(0.0)
    idx = {sample_dim: cps - 1}
    cnt = valid.astype(float).cumsum(sample_dim).isel(idx)
    s1 = dev.cumsum(sample_dim).isel(idx)
    s2 = (dev**2).cumsum(sample_dim).isel(idx)
    cnt_ok = cnt.where(cnt > 1)
    mean = shift + s1 / cnt_ok
    var = ((s2 - s1**2 / cnt_ok) / (cnt_ok - 1)).clip(min=0.0)
    se = np.sqrt(var / cnt_ok)
    rename = {sample_dim: "n"}
    mean = mean.rename(rename).assign_coords(n=cps).transpose("n", ...)
    se = se.rename(rename).assign_coords(n=cps).transpose("n", ...)
    cov = se / np.abs(mean).where(mean != 0)  # NaN, not a 0/0 warning, where the mean is 0
    met = se <= np.maximum(tol * np.abs(mean), atol)
    # holds from checkpoint k to the end  <=>  reverse cumulative "all"
    holds = met.isel(n=slice(None, None, -1)).cumprod("n").isel(n=slice(None, None, -1)) > 0
    never = np.iinfo(np.int64).max
    n_conv = xr.where(holds, holds["n"], never).min("n")
    n_conv = xr.where(n_conv == never, -1, n_conv)
    units = x.attrs.get("units", "")
    out = xr.Dataset(
        {
            "running_mean": mean.assign_attrs(units=units, long_name="mean of the first n samples"),
            "running_se": se.assign_attrs(units=units, long_name="standard error of that mean"),
            "cov": cov.assign_attrs(units="1", long_name="running_se / |running_mean|"),
            "converged": met.isel(n=-1, drop=True).assign_attrs(
                long_name=f"se <= max({tol:g} |mean|, {atol:g}) at the full sample"
            ),
            "n_converged": n_conv.astype(np.int64).assign_attrs(
                units="1", long_name="first checkpoint from which the rule always holds (-1: never)"
            ),
        }
    )
    out["n"].attrs = {"units": "1", "long_name": "number of samples"}
    out.attrs.update({"tol": tol, "atol": atol, "rule": "se <= max(tol*|mean|, atol)"})
    return out


def analyze_monte_carlo(
    cube: xr.Dataset,
    sample_dim: str = "sample",
    *,
    variables: Sequence[str] | None = None,
    positive: Sequence[str] = ("net_lift_pair", "thrust"),
    quantiles: Sequence[float] = QUANTILES,
    conf_level: float = 0.95,
    method: str = "wilson",
    tol: float = 0.01,
    atol: float | Mapping[str, float] = 0.0,
    checkpoints: Sequence[int] | None = None,
) -> xr.Dataset:
    """Summary, P(> 0) with intervals and convergence of a Monte-Carlo cube, in one Dataset.

    Variables: ``{v}`` (statistic, *op) and ``{v}_n_valid`` from :func:`summarize`, and
    ``{v}_n_dropped`` (samples drawn but not finite, left out of every statistic of ``v``;
    attr ``n_dropped_max``: the most at any point);
    for ``v`` in ``positive`` (skipped if absent): ``{v}_p_positive``, ``{v}_p_positive_lower``,
    ``{v}_p_positive_upper``; for every ``v``: ``{v}_running_mean``, ``{v}_running_se``
    (n, *op), ``{v}_converged``, ``{v}_n_converged``. ``atol`` is a float or a dict
    ``{variable: atol}`` (missing: 0). Global attrs of the cube are carried over.
    """
    names = _sample_vars(cube, sample_dim, variables)
    out = summarize(cube, sample_dim, variables=names, quantiles=quantiles)
    for v in positive:
        if v not in names:
            continue
        pp = probability_positive(cube[v], sample_dim, conf_level=conf_level, method=method)
        for name, part in zip(p_positive_names(v), ("p", "lower", "upper"), strict=True):
            out[name] = pp[part]
    for v in names:
        a = atol.get(v, 0.0) if isinstance(atol, Mapping) else float(atol)
        cv = convergence(cube[v], sample_dim, checkpoints=checkpoints, tol=tol, atol=a)
        out[f"{v}_running_mean"] = cv["running_mean"]
        out[f"{v}_running_se"] = cv["running_se"]
        out[f"{v}_converged"] = (
            cv["converged"].astype(np.int8).assign_attrs(cv["converged"].attrs, units="1")
        )
        out[f"{v}_n_converged"] = cv["n_converged"]
    n_drawn = int(cube.sizes[sample_dim])
    dropped = {}
    for v in names:  # samples drawn but not finite (invalid points): the statistics omit them
        out[f"{v}_n_dropped"] = (n_drawn - out[f"{v}_n_valid"]).assign_attrs(
            units="1", long_name=f"samples of {v} drawn but excluded (not finite: invalid points)"
        )
        dropped[v] = int(out[f"{v}_n_dropped"].max())
    attrs = dict(cube.attrs)
    history = attrs.get("history", "")
    attrs["history"] = (
        history + "\n" if history else ""
    ) + "ipmc.analysis.uncertainty.analyze_monte_carlo"
    attrs.update(
        {
            "sample_dim": sample_dim,
            "n_samples": n_drawn,
            # the most samples any statistic of the file omits (0: every one over all draws)
            "n_dropped_max": max(dropped.values(), default=0),
            "quantiles": [float(q) for q in quantiles],
            CONF_LEVEL_ATTR: conf_level,
            INTERVAL_METHOD_ATTR: method,
            "cov_tol": tol,
            "convergence_rule": "se <= max(cov_tol*|mean|, atol)",
        }
    )
    out.attrs = attrs
    return out
