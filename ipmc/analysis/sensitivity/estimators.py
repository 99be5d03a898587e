"""First-order and total Sobol estimators, vectorised over many output vectors and bootstrap
resamples of one Saltelli sample.

The estimators are SALib's (``SALib.analyze.sobol``, the ones :func:`sobol_analyze` calls),
written once here for a stack of ``K`` output vectors (e.g. posterior realizations of a
surrogate) and ``B`` bootstrap resamples at once:

- each output vector is standardised over all its rows, ``y <- (y - mean) / std`` (SALib does
  this "to reduce the bias of non-centred outputs");
- with the blocks ``A_i``, ``AB_i^(j)``, ``B_i`` of base sample ``i`` and ``V`` the (ddof 0)
  variance of the ``2 N`` values ``[A, B]``:
  ``S1_j = mean_i(B_i (AB_i^(j) - A_i)) / V`` (Saltelli et al. 2010, Table 2 (b)) and
  ``ST_j = mean_i((A_i - AB_i^(j))^2) / (2 V)`` (Jansen 1999; Saltelli et al. 2010, Table 2 (f));
- a bootstrap resample draws ``N`` base samples with replacement (whole blocks: the estimators
  pair rows by position). Resample ``b`` is represented by its *counts* ``c_bi`` (how often
  block ``i`` is drawn), so every resampled mean is ``sum_i c_bi h_i / N``: one matrix product
  ``C @ H`` for all resamples and output vectors, instead of ``B`` fancy-indexed copies.

:func:`bootstrap_counts` draws the resamples as SALib does (``default_rng(seed).integers(N,
size=(N, B))``, column ``b`` is resample ``b``), so that for the same seed the bootstrap values,
and SALib's ``*_conf = z * std(ddof=1)`` of them, agree with ``SALib.analyze.sobol.analyze`` to
rounding (tests/unit/test_sensitivity_posterior.py checks 1e-12).
"""

from __future__ import annotations

import numpy as np

from ipmc.analysis.sensitivity.problem import check_integer

__all__ = ["bootstrap_counts", "saltelli_indices"]


def bootstrap_counts(n_base: int, n_bootstrap: int, seed: int) -> np.ndarray:
    """How often each base sample is drawn in each bootstrap resample, shape
    ``(n_bootstrap, n_base)`` (float; every row sums to ``n_base``).

    The draws are SALib's: ``numpy.random.default_rng(seed).integers(n_base, size=(n_base,
    n_bootstrap))``, column ``b`` the indices of resample ``b``. Note that SALib treats
    ``seed=0`` as "unseeded"; here every seed >= 0 is a seed.
    """
    check_integer("n_base", n_base, 2)
    check_integer("n_bootstrap", n_bootstrap, 1)
    check_integer("seed", seed, 0)
    r = np.random.default_rng(seed).integers(n_base, size=(n_base, n_bootstrap))
    flat = r + n_base * np.arange(n_bootstrap)[None, :]  # resample b's entries in [b N, (b+1) N)
    counts = np.bincount(flat.ravel(), minlength=n_base * n_bootstrap)
    return counts.reshape(n_bootstrap, n_base).astype(float)


def _blocks(y: np.ndarray, n_inputs: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A`` (K, N), ``AB`` (K, N, D), ``B`` (K, N) of standardised outputs ``y`` (K, rows)."""
    k, rows = y.shape
    step = n_inputs + 2
    if rows % step or rows < 2 * step:
        raise ValueError(
            f"outputs have {rows} rows; a Saltelli sample of {n_inputs} inputs (first and total "
            f"order) has N ({n_inputs} + 2) rows with N >= 2"
        )
    z = y - y.mean(axis=1, keepdims=True)
    z /= y.std(axis=1, keepdims=True)
    blocks = z.reshape(k, rows // step, step)
    return blocks[:, :, 0], blocks[:, :, 1:-1], blocks[:, :, -1]


def saltelli_indices(y, n_inputs: int, counts: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """S1 and ST of every output vector of ``y``, on the full sample and on bootstrap resamples.

    Parameters
    ----------
    y : array of shape (K, N (D + 2)) or (N (D + 2),)
        ``K`` output vectors in the Saltelli row order of
        :func:`ipmc.analysis.sensitivity.sobol_sample` (first and total order only). Each must
        be finite and not constant (the caller checks: see :func:`posterior_sobol`).
    n_inputs : int
        ``D``.
    counts : array of shape (B, N), optional
        Bootstrap resamples as counts per base sample (:func:`bootstrap_counts`).

    Returns
    -------
    dict
        ``S1``, ``ST`` of shape (K, D) (full sample) and, with ``counts``, ``S1_boot``,
        ``ST_boot`` of shape (B, K, D) [1].
    """
    d = check_integer("n_inputs", n_inputs, 1)
    y = np.asarray(y, dtype=float)
    y2 = y[None, :] if y.ndim == 1 else y
    if y2.ndim != 2:
        raise ValueError(f"y must have shape (K, rows) or (rows,), got {y.shape}")
    a, ab, b = _blocks(y2, d)
    k, n = a.shape
    first = b[:, :, None] * (ab - a[:, :, None])  # (K, N, D), Saltelli 2010 Table 2 (b)
    total = np.square(a[:, :, None] - ab)
    total *= 0.5  # Jansen: (A - AB)^2 / 2
    level = a + b
    square = a * a + b * b
    var = square.mean(axis=1) / 2.0 - np.square(level.mean(axis=1) / 2.0)  # var of [A, B]
    out = {
        "S1": first.mean(axis=1) / var[:, None],
        "ST": total.mean(axis=1) / var[:, None],
    }
    if counts is None:
        return out
    counts = np.asarray(counts, dtype=float)
    if counts.ndim != 2 or counts.shape[1] != n:
        raise ValueError(f"counts must have shape (n_bootstrap, {n}), got {counts.shape}")
    w = counts / n
    n_boot = counts.shape[0]
    var_b = (w @ square.T) / 2.0 - np.square((w @ level.T) / 2.0)  # (B, K)
    for key, h in (("S1", first), ("ST", total)):
        means = w @ h.transpose(1, 0, 2).reshape(n, k * d)  # (B, K D)
        out[f"{key}_boot"] = means.reshape(n_boot, k, d) / var_b[:, :, None]
    return out
