"""Accuracy of a surrogate on the distribution an analysis samples, and the gate built on it.

A global R^2 says little about a slice: a surrogate fitted over a wide box of operating
conditions can have R^2 = 0.997 there and still miss most of the variance at one fixed operating
point, where the output varies by about as much as the surrogate's error. Before a surrogate's
Sobol indices are used, :func:`predictivity` measures it on fresh solver points drawn from
exactly the distribution the analysis samples (Marrel et al. 2008, "An efficient methodology for
modeling complex computer codes with Gaussian processes", Comput. Stat. Data Anal. 52, sec. 3.3:
the predictivity coefficient ``Q^2``), and :func:`gate` turns it into a verdict.

- ``Q^2 = 1 - sum (y - y_hat)^2 / sum (y - mean y)^2`` (:func:`q2`) with ``y_hat`` the posterior
  mean: the fraction of the output's variance *on those points* that the surrogate explains
  (1 is perfect, 0 is no better than the constant mean, negative is worse).
- ``variance_ratio``: the mean posterior variance over the points divided by the output's
  variance there. For a calibrated posterior it is close to ``1 - Q^2`` (the mean squared error
  over the output variance); much smaller means over-confident intervals, much larger
  conservative ones.

:func:`choose_source` picks between the global surrogate (fitted over the surrogate stage's
box) and a local one (fitted on the analysis's own input space) by ``Q^2`` on the same points.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ipmc.analysis.sensitivity.posterior import Posterior
from ipmc.analysis.sensitivity.problem import check_integer
from ipmc.physics.checks import check_choice

__all__ = ["SOURCES", "choose_source", "format_q2", "gate", "predictivity", "q2"]

SOURCES = ("global", "local")
"""The surrogates :func:`choose_source` picks from."""


def q2(y_true, y_pred) -> float:
    """Predictivity coefficient ``1 - sum (y - y_hat)^2 / sum (y - mean y)^2`` [1].

    NaN when ``y_true`` is constant (no variance to explain). Both arrays must be finite and of
    the same shape (at least 2 points).
    """
    y = np.asarray(y_true, dtype=float).ravel()
    p = np.asarray(y_pred, dtype=float).ravel()
    if y.shape != p.shape or y.size < 2:
        raise ValueError(
            f"y_true and y_pred must have the same size >= 2, got {y.size} and {p.size}"
        )
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(p))):
        raise ValueError("y_true and y_pred must be finite")
    total = float(np.sum(np.square(y - y.mean())))
    if total == 0.0:
        return math.nan
    return 1.0 - float(np.sum(np.square(y - p))) / total


def predictivity(
    posterior: Posterior,
    inputs: Mapping[str, np.ndarray],
    y_true,
    *,
    n_samples: int = 100,
    seed: int = 0,
) -> dict[str, float]:
    """``Q^2`` and the posterior-variance ratio of ``posterior`` at fresh solver points.

    Parameters
    ----------
    posterior : Posterior
        See :mod:`ipmc.analysis.sensitivity.posterior`.
    inputs : mapping of str to array (n,)
        The check points, drawn from the analysis's own distribution.
    y_true : array (n,)
        The solver's outputs there [target units]; must be finite.
    n_samples : int >= 2
        Realizations from which the pointwise posterior variance is estimated.
    seed : int >= 0
        Seed of those realizations.

    Returns
    -------
    dict
        ``q2`` [1], ``variance_ratio`` [1] (mean posterior variance / variance of ``y_true``,
        both ddof 0 over the points), ``rmse`` [target units], ``output_std`` [target units]
        and ``n_points``.
    """
    check_integer("n_samples", n_samples, 2)
    check_integer("seed", seed, 0)
    y = np.asarray(y_true, dtype=float).ravel()
    mean = np.asarray(posterior.mean(inputs), dtype=float).ravel()
    draws = np.asarray(posterior.sample(inputs, n_samples, seed), dtype=float)
    if draws.shape != (n_samples, y.size):
        raise ValueError(f"posterior.sample returned shape {draws.shape}, expected "
                         f"{(n_samples, y.size)}")  # fmt: skip
    out_var = float(np.var(y))
    return {
        "q2": q2(y, mean),
        "variance_ratio": (
            float(np.mean(np.var(draws, axis=0, ddof=1))) / out_var if out_var > 0 else math.nan
        ),
        "rmse": float(np.sqrt(np.mean(np.square(y - mean)))),
        "output_std": math.sqrt(out_var),
        "n_points": int(y.size),
    }


def format_q2(value: float) -> str:
    """``Q^2`` for a sentence: 3 significant digits, or ``1 - 6e-06`` close to 1 (where
    ``0.99999`` and ``0.9999994`` would both print as ``1``)."""
    value = float(value)
    if not math.isfinite(value):
        return "nan"
    if 0.99 <= value < 1.0:
        return f"1 - {1.0 - value:.2g}"
    return f"{value:.3g}"


def gate(q2_value: float, q2_min: float, n_points: int) -> tuple[bool, str]:
    """Whether a surrogate with predictivity ``q2_value`` on ``n_points`` check points may be
    used (``q2_value >= q2_min``), and the reason in one sentence."""
    where = f"on {n_points} fresh solver points of the analysis's input distribution"
    if not math.isfinite(q2_value):
        return False, f"no Q² {where} (no surrogate, or the solver output is constant there)"
    if q2_value >= q2_min:
        return True, f"Q² = {format_q2(q2_value)} >= {q2_min:g} {where}"
    return False, (
        f"Q² = {format_q2(q2_value)} < {q2_min:g} {where}: the surrogate's error is "
        f"{_percent(1.0 - q2_value)} of the output's variance at this operating point"
    )


def _percent(fraction: float) -> str:
    return f"{100.0 * fraction:.2g} %" if fraction < 10 else f"{fraction:.3g} times"


def choose_source(q2_values: Mapping[str, float], mode: str) -> tuple[str | None, str]:
    """The surrogate to analyse and why.

    ``q2_values`` maps ``"global"`` and/or ``"local"`` to their ``Q^2`` on the same check
    points (NaN or absent: not available). ``mode``: ``"global"`` or ``"local"`` takes that one
    if available; ``"auto"`` the available one of larger ``Q^2`` (the global one on a tie).
    Returns ``(source or None, reason)``.
    """
    check_choice("mode", mode, ("auto", *SOURCES))
    unknown = [k for k in q2_values if k not in SOURCES]
    if unknown:
        raise ValueError(f"q2_values keys must be among {SOURCES!r}, got {unknown!r}")
    have = {k: float(v) for k, v in q2_values.items() if math.isfinite(float(v))}
    if mode != "auto":
        if mode in have:
            return mode, f"surrogate_source: {mode} (Q² {format_q2(have[mode])})"
        return None, f"surrogate_source: {mode}, but no {mode} surrogate is available"
    if not have:
        return None, "surrogate_source: auto, but no surrogate is available"
    best = max(SOURCES, key=lambda k: have.get(k, -math.inf))  # ties: the first, global
    others = ", ".join(f"{k} {format_q2(v)}" for k, v in have.items() if k != best)
    if not others:
        return best, f"auto: only the {best} surrogate is available (Q² {format_q2(have[best])})"
    return best, f"auto: the larger Q², {best} {format_q2(have[best])} against {others}"
