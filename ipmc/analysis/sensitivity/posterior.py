"""Sobol indices of a surrogate with the surrogate's own uncertainty (Le Gratiet, Cannamela &
Iooss 2014; Marrel et al. 2009).

A surrogate's Sobol indices carry two errors: the *Monte-Carlo* error of the estimator on a
finite Saltelli sample, and the *surrogate* error (the GP is not the solver). Following Le
Gratiet et al. (2014, "A Bayesian approach for global sensitivity analysis of (multifidelity)
computer codes", SIAM/ASA J. Uncertainty Quantification 2, 336-363, sec. 3), both are sampled:
``K`` joint realizations ``f_k`` of the posterior (conditioned on the training data,
hyperparameters fixed at their fit) are drawn on the Saltelli sample, and each is analysed on
the full sample and on ``B`` bootstrap resamples of its base samples, giving ``S_kb``. Then,
per index,

- ``mean``: the mean over ``k`` of the full-sample estimates ``S_k`` (the posterior mean of the
  index estimate);
- ``lower``, ``upper``: the ``(1 -+ conf_level) / 2`` quantiles of all ``K B`` values ``S_kb``
  (an interval covering both errors);
- ``var_gp``: the variance over ``k`` of ``mean_b S_kb`` (the surrogate part; ddof 1);
- ``var_mc``: the mean over ``k`` of the variance over ``b`` of ``S_kb`` (the Monte-Carlo
  part; ddof 1), so that ``var_gp + var_mc`` is the total variance (law of total variance);
- ``point``: the index of the posterior *mean* function on the same sample (the plug-in
  estimate a mean-only predictor gives; it has no surrogate error bar).

The estimators are SALib's (:mod:`ipmc.analysis.sensitivity.estimators`), vectorised over
``k`` and ``b``; every realization uses the same bootstrap resamples (common random numbers,
so the bootstrap spread of one realization is comparable with another's).

The posterior protocol
----------------------
Anything with two methods is a posterior (:class:`Posterior`; the GP adapter is
:class:`ipmc.analysis.sensitivity.SurrogatePosterior`, a multi-fidelity surrogate implements
the same two):

- ``mean(inputs) -> ndarray (n,)``: the function the realizations scatter about, in natural
  units (for a GP of ``log y``: ``exp`` of the latent mean, the median);
- ``sample(inputs, n_samples, seed) -> ndarray (n_samples, n)``: joint realizations of the
  (noise-free) posterior at the ``n`` points, in natural units, the same for the same seed.

``inputs`` maps every input name of the problem to an array of shape ``(n,)``. The analysis
calls ``sample`` on all Saltelli rows at once, for groups of at most ``group_size``
realizations (group ``g`` with ``seed = sample_seed + g``), which bounds the memory at about
``48 group_size n`` bytes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol, runtime_checkable

import numpy as np
import xarray as xr

from ipmc.analysis.sensitivity.estimators import bootstrap_counts, saltelli_indices
from ipmc.analysis.sensitivity.problem import (
    Transform,
    check_integer,
    check_n_base,
    check_problem,
)
from ipmc.analysis.sensitivity.sobol import index_attrs, sobol_sample
from ipmc.physics.checks import check_in_range

__all__ = ["GROUP_BUDGET", "INDICES", "Posterior", "posterior_sobol"]

INDICES = ("S1", "ST")
"""Coordinate of the ``index`` dimension of :func:`posterior_sobol`'s result."""

GROUP_BUDGET = 256 * 2**20
"""[bytes] Memory of one group of realizations (about ``48 bytes x rows x group size``: the
realizations, their standardised copy and the per-block estimator terms), which sets the
default ``group_size`` (so it depends only on the sample size, never on the machine). A group
costs one pass of the sampler over the points (for the pathwise sampler, the random features:
the bulk of the time), so fewer, larger groups are faster."""

_LONG_NAMES = {
    "mean": "posterior mean of the Sobol index estimate (mean over realizations)",
    "lower": "lower end of the posterior interval (GP and Monte-Carlo error)",
    "upper": "upper end of the posterior interval (GP and Monte-Carlo error)",
    "var_gp": "variance of the index due to the surrogate (over realizations)",
    "var_mc": "variance of the index due to the Monte-Carlo sample (bootstrap)",
    "point": "Sobol index of the posterior mean function (plug-in estimate)",
}


@runtime_checkable
class Posterior(Protocol):
    """A surrogate's posterior over the solver's output: see the module docstring."""

    def mean(self, inputs: Mapping[str, np.ndarray]) -> np.ndarray:
        """The function the realizations scatter about, shape ``(n,)`` [target units]."""

    def sample(self, inputs: Mapping[str, np.ndarray], n_samples: int, seed: int) -> np.ndarray:
        """Joint noise-free realizations, shape ``(n_samples, n)`` [target units]."""


def _checked(values, shape: tuple[int, ...], what: str) -> np.ndarray:
    out = np.asarray(values, dtype=float)
    if out.shape != shape:
        raise ValueError(f"posterior.{what} returned shape {out.shape}, expected {shape}")
    return out


def _usable(y: np.ndarray) -> str:
    """``ok``, ``nonfinite`` or ``constant`` for output vectors ``y`` (K, rows)."""
    if not np.all(np.isfinite(y)):
        return "nonfinite"
    if np.any(np.ptp(y, axis=1) == 0.0):
        return "constant"
    return "ok"


def _group_sizes(n_realizations: int, n_rows: int, group_size: int | None) -> list[int]:
    if group_size is None:
        group_size = max(1, min(n_realizations, GROUP_BUDGET // (48 * n_rows)))
    group_size = check_integer("group_size", group_size, 1)
    full, rest = divmod(n_realizations, group_size)
    return [group_size] * full + ([rest] if rest else [])


def posterior_sobol(
    posterior: Posterior,
    problem: Mapping,
    n_base: int,
    *,
    n_realizations: int = 100,
    n_bootstrap: int = 100,
    conf_level: float = 0.95,
    seed: int = 0,
    sample_seed: int = 0,
    transform: Transform | None = None,
    group_size: int | None = None,
) -> xr.Dataset:
    """First-order and total Sobol indices under a surrogate's posterior, with their split.

    Parameters
    ----------
    posterior : Posterior
        ``mean`` and ``sample`` methods (module docstring).
    problem : dict
        SALib problem (names, bounds); with ``transform``, the unit-cube map of the inputs.
    n_base : int
        Base samples ``N`` (a power of 2): ``N (D + 2)`` points per realization.
    n_realizations : int >= 2
        ``K`` posterior realizations.
    n_bootstrap : int >= 10
        ``B`` bootstrap resamples per realization.
    conf_level : float in [0.5, 0.999]
        Probability of the posterior interval.
    seed : int >= 0
        Seed of the scrambled Sobol' sequence (:func:`sobol_sample`); the bootstrap uses
        ``seed + 1`` (as :func:`sobol_analyze` does).
    sample_seed : int >= 0
        Seed of the first group of realizations (group ``g``: ``sample_seed + g``).
    transform : callable, optional
        Unit-cube to input map (the Monte-Carlo design's inverse CDFs).
    group_size : int, optional
        Realizations per ``posterior.sample`` call; default from ``GROUP_BUDGET``.

    Returns
    -------
    xarray.Dataset
        Dims ``(input, index)`` (index ``S1``, ``ST``): ``mean``, ``lower``, ``upper``,
        ``var_gp``, ``var_mc``, ``point`` [1]; ``status`` (ok | nonfinite | constant: then
        every index is NaN); attrs ``n_base``, ``n_evaluations``, ``n_realizations``,
        ``n_bootstrap``, ``conf_level``, ``seed``, ``sample_seed``, ``group_sizes``.
    """
    problem = check_problem(problem)
    check_n_base(n_base)
    check_integer("n_realizations", n_realizations, 2)
    check_integer("n_bootstrap", n_bootstrap, 10)
    check_in_range("conf_level", conf_level, 0.5, 0.999)
    check_integer("sample_seed", sample_seed, 0)
    if not isinstance(posterior, Posterior):
        raise TypeError(
            "posterior must have methods mean(inputs) and sample(inputs, n_samples, seed), "
            f"got {type(posterior).__name__}"
        )
    d = problem["num_vars"]
    _, inputs = sobol_sample(problem, n_base, seed=seed, transform=transform)
    rows = n_base * (d + 2)
    counts = bootstrap_counts(n_base, n_bootstrap, seed + 1)
    point = _checked(posterior.mean(inputs), (rows,), "mean")[None, :]
    sizes = _group_sizes(n_realizations, rows, group_size)
    status, full, boot = _usable(point), [], []
    for g, size in enumerate(sizes):
        if status != "ok":
            break
        y = _checked(posterior.sample(inputs, size, sample_seed + g), (size, rows), "sample")
        status = _usable(y)
        if status == "ok":
            est = saltelli_indices(y, d, counts)
            full.append(np.stack([est["S1"], est["ST"]], axis=-1))  # (k, D, 2)
            boot.append(np.stack([est["S1_boot"], est["ST_boot"]], axis=-1))  # (B, k, D, 2)
    if status == "ok":
        plug = saltelli_indices(point, d)
        values = _summary(np.concatenate(full), np.concatenate(boot, axis=1), conf_level, plug)
    else:
        values = {k: np.full((d, 2), np.nan) for k in _LONG_NAMES}
    ds = _dataset(values, problem["names"], status)
    ds.attrs.update(
        {
            "n_base": n_base,
            "n_evaluations": rows,
            "n_realizations": n_realizations,
            "n_bootstrap": n_bootstrap,
            "conf_level": conf_level,
            "seed": seed,
            "sample_seed": sample_seed,
            "group_sizes": " ".join(map(str, sizes)),
        }
    )
    return ds


def _dataset(values: Mapping[str, np.ndarray], names, status: str) -> xr.Dataset:
    ds = xr.Dataset(
        {k: (("input", "index"), v, index_attrs(_LONG_NAMES[k])) for k, v in values.items()},
        coords={"input": list(names), "index": list(INDICES)},
    )
    ds["status"] = ((), status, {"long_name": "ok | nonfinite | constant"})
    ds.attrs["method"] = (
        "Sobol indices under posterior realizations (Le Gratiet et al. 2014): Saltelli 2010 "
        "S1, Jansen ST, bootstrap over base samples"
    )
    return ds


def _summary(full, boot, conf_level, plug) -> dict[str, np.ndarray]:
    """Per-index statistics of ``full`` (K, D, 2) and ``boot`` (B, K, D, 2)."""
    n_boot, k = boot.shape[:2]
    pooled = boot.reshape(n_boot * k, *boot.shape[2:])
    alpha = 0.5 * (1.0 - conf_level)
    return {
        "mean": full.mean(axis=0),
        "lower": np.quantile(pooled, alpha, axis=0),
        "upper": np.quantile(pooled, 1.0 - alpha, axis=0),
        "var_gp": boot.mean(axis=0).var(axis=0, ddof=1),
        "var_mc": boot.var(axis=0, ddof=1).mean(axis=0),
        "point": np.stack([plug["S1"][0], plug["ST"][0]], axis=-1),
    }
