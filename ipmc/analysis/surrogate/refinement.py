"""Active refinement: :func:`select_batch` (greedy conditional maximum variance) and
:func:`refine` (pick, let the caller's solver evaluate, refit; audit every round)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.spatial.distance import cdist

from ipmc.analysis.surrogate.auditing import audit
from ipmc.analysis.surrogate.fitting import update
from ipmc.analysis.surrogate.inputs import check_inside, matrix
from ipmc.analysis.surrogate.kernel import JITTER, correlation
from ipmc.analysis.surrogate.model import (
    Surrogate,
    check_surrogate,
    cross_covariance,
    predict,
    scaled_by_length,
)
from ipmc.physics.checks import check_int_at_least

__all__ = ["refine", "select_batch"]


def select_batch(surrogate: Surrogate, candidates, batch_size: int) -> np.ndarray:
    """Pick ``batch_size`` candidates for the solver: greedy maximum predictive variance.

    The first pick is the candidate with the largest predictive std; each next pick is the
    largest std *after conditioning on the picks so far* (the GP's variance does not depend on
    the outputs there, so this is exact at the current hyperparameters). Unlike the plain top-k,
    this spreads the batch instead of clustering it around one poorly known corner. It is a
    pivoted Cholesky factorisation of the candidates' posterior covariance. The variance is the
    latent one (of ``log(y)`` for log targets: relative uncertainty).

    Returns
    -------
    ndarray of int
        Indices into the flattened candidates, in order of selection.
    """
    s = check_surrogate(surrogate)
    X, _ = matrix(candidates, s.input_names, "candidates")
    batch_size = check_int_at_least("batch_size", batch_size, 1)
    if batch_size > X.shape[0]:
        raise ValueError(
            f"batch_size must be <= the number of candidates ({X.shape[0]}), got {batch_size}"
        )
    check_inside(s.input_names, X, s.lower, s.upper, "candidates")
    c, noise = s.kernel_signal_variance, s.kernel_noise_variance
    a = scaled_by_length(s, X)
    v = cross_covariance(s, X) @ s.cholesky_inverse_.T  # (L^-1 k(train, candidates))^T
    var = c - np.einsum("ij,ij->i", v, v)  # latent-function variance (no noise)
    G = np.zeros((X.shape[0], batch_size))
    chosen = np.empty(batch_size, dtype=int)
    for t in range(batch_size):
        j = int(np.argmax(var))
        chosen[t] = j
        kj = c * correlation(cdist(a, a[j : j + 1])[:, 0], s.nu)
        col = kj - v @ v[j] - G[:, :t] @ G[j, :t]
        g = col / math.sqrt(max(col[j], 0.0) + noise + JITTER)
        var -= g * g
        var[chosen[: t + 1]] = -np.inf
        G[:, t] = g
    return chosen


def _round_summary(round_: int, s: Surrogate, report: dict | None, max_std: float) -> dict:
    out = {"round": round_, "n_train": s.n_train, "max_candidate_latent_std": max_std}
    if report is not None:
        out.update(
            {k: report[k] for k in ("r2", "rmse", "max_abs_error_rel_range", "coverage", "trusted")}
        )
    out["hyperparameters"] = s.hyperparameters()
    return out


def refine(
    surrogate: Surrogate,
    candidates,
    evaluate: Callable[[dict[str, np.ndarray]], Any],
    *,
    rounds: int = 2,
    batch_size: int = 32,
    test_inputs=None,
    test_target=None,
    n_starts: int | None = None,
) -> tuple[Surrogate, list[dict]]:
    """Active refinement: per round, pick a batch by :func:`select_batch`, evaluate it, refit.

    Parameters
    ----------
    candidates : xarray.Dataset or mapping of str to 1-D array
        Candidate inputs (e.g. a large space-filling design inside the bounds); each is used at
        most once.
    evaluate : callable
        ``evaluate(points) -> target values``, ``points`` a dict of 1-D arrays by input name;
        the caller runs the solver here (the library never does). A NaN value (a point the
        solver could not evaluate; or a value <= 0 for a log target) is left out of the refit
        and counted in that round's ``n_failed_next``.
    rounds : int >= 0
    batch_size : int >= 1
    test_inputs, test_target : optional
        When given, every round (0 = before refinement) is audited.
    n_starts : int >= 1, optional
        Optimiser starts per refit (:func:`~ipmc.analysis.surrogate.update`; default: the
        surrogate's).

    Returns
    -------
    (Surrogate, list of dict)
        The refined surrogate and one summary per round: ``round``, ``n_train``,
        ``max_candidate_latent_std`` (of the remaining candidates, before that round's batch),
        the test ``r2``, ``rmse``, ``max_abs_error_rel_range``, ``coverage``, ``trusted`` when a
        test set is given, and the hyperparameters.
    """
    rounds = check_int_at_least("rounds", rounds, 0)
    batch_size = check_int_at_least("batch_size", batch_size, 1)
    if (test_inputs is None) != (test_target is None):
        raise ValueError("refine: pass both test_inputs and test_target, or neither")
    s = check_surrogate(surrogate)
    names = s.input_names
    X_all, _ = matrix(candidates, names, "candidates")
    if rounds * batch_size > X_all.shape[0]:
        raise ValueError(
            f"refine needs rounds * batch_size = {rounds * batch_size} candidates, "
            f"got {X_all.shape[0]}"
        )
    remaining = np.arange(X_all.shape[0])
    history = []
    for r in range(rounds + 1):
        pool = {n: X_all[remaining, j] for j, n in enumerate(names)}
        max_std = float(np.max(predict(s, pool).latent_std)) if remaining.size else math.nan
        report = audit(s, test_inputs, test_target) if test_inputs is not None else None
        history.append(_round_summary(r, s, report, max_std))
        if r == rounds:
            break
        pick = select_batch(s, pool, batch_size)
        points = {n: v[pick] for n, v in pool.items()}
        values = np.asarray(evaluate(points), dtype=float).reshape(-1)
        if values.shape != (pick.size,):
            raise ValueError(
                f"refine: evaluate returned {values.size} values for {pick.size} points"
            )
        ok = np.isfinite(values) & ((values > 0) | (not s.log_target))
        history[-1]["n_failed_next"] = int(pick.size - ok.sum())
        if ok.any():
            s = update(s, {n: v[ok] for n, v in points.items()}, values[ok], n_starts=n_starts)
        remaining = np.delete(remaining, pick)
    return s, history
