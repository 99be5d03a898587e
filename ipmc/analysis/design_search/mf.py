"""The design-space multi-fidelity surrogate, its calibrated intervals, the acquisition of the
UVLM-level search and its verified front.

Over the unit box of the design variables (:class:`ipmc.analysis.design_search.space.DesignSpace`)
each target ``y`` of :data:`TARGETS` (lift, thrust, input power of one wing, net lift of a pair,
at UVLM level) is ``rho f_strip(x) + beta + delta(x)`` (:func:`ipmc.analysis.fidelity.fit`), the
strip model's exact output ``f_strip`` the regressor and ``delta`` a Gaussian process.

Intervals [choice]. The GP's own intervals come from hyperparameters fitted by maximum
likelihood on a few tens of points, treated as known: too narrow where the data are few. Every
interval here is scaled by one factor per target, the jackknife conformal factor of
:func:`ipmc.analysis.fidelity.interval_scale` (the ``ceil((n + 1) 0.9)``-th smallest of ``n``
standardised exact leave-one-out residuals, :func:`ipmc.analysis.fidelity.loo_residuals`,
Dubrule 1983, Math. Geol. 15:687-699; Barber et al. 2021, Ann. Statist. 49:486-507). The
surrogate is fitted on every training run, but only the space-filling initial runs score
(``calibration`` of :func:`fit_targets`): they are exchangeable with the space-filling points
the intervals are audited on, whereas the acquired runs are placed by the surrogate itself
(clustered near the front, where dense neighbours make their leave-one-out residuals small,
or at the box's edges, where extrapolation makes them large). Nothing held out enters it.

Acquisition [choice]: expected improvement of the net lift at fixed power levels, weighted by
the probability of feasibility (thrust >= 0), on a fixed space-filling candidate set whose strip
values are exact (:func:`select_batch`): a candidate's improvement is over the best verified
feasible net lift at no more than its own predicted power (the gain of the verified front
there), and the batch takes one design per power level (quantile bins of the predicted power)
plus one for the front's low-power end (the expected improvement of the least power), so one
round spreads along the front. Where no verified design is feasible the improvement is over
zero net lift and is dominated by the probability of feasibility: the rounds then go where a
self-propelled design is most likely, which is where the design that comes closest lies. All
in log space (:func:`log_expected_improvement`), since the probabilities can be 1e-30.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.special import erfcx, log_ndtr, ndtr

from ipmc.analysis.fidelity import (
    MultiFidelitySurrogate,
    calibration_mask,
    interval_scale,
    loo_residuals,
    predict,
)
from ipmc.analysis.fidelity import fit as fit_mf

__all__ = [
    "TARGETS",
    "Z90",
    "CalibratedSurrogate",
    "closest_design",
    "coverage",
    "fit_targets",
    "interval_scale",
    "log_expected_improvement",
    "loo_residuals",
    "pareto_mask",
    "select_batch",
    "verified_front",
]

TARGETS = ("lift", "thrust", "power", "net_lift_pair")
"""Targets of the design-space surrogate: lift, thrust, input power of one wing [N, N, W] and the
net lift of a pair [N], UVLM level (inviscid UVLM plus the strip model's friction)."""

Z90 = 1.6448536269514722
"""Half-width of the central 90 % interval of a standard normal (scipy.stats.norm.ppf(0.95))."""


@dataclass(frozen=True)
class CalibratedSurrogate:
    """A multi-fidelity surrogate over the unit box with its leave-one-out interval scale and
    the standardised leave-one-out residuals ``loo_z`` of every training run."""

    surrogate: MultiFidelitySurrogate
    scale: float
    loo_z: np.ndarray

    def predict(self, u: np.ndarray, f_low: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean and calibrated standard deviation [target units] at unit-box points ``u``
        (n, d) whose strip values are ``f_low`` (n,)."""
        names = self.surrogate.input_names
        u = np.asarray(u, dtype=float)
        p = predict(
            self.surrogate,
            {n: u[:, j] for j, n in enumerate(names)},
            low_fidelity=np.asarray(f_low, dtype=float),
            out_of_bounds="flag",
        )
        return np.asarray(p.mean), np.asarray(p.std) * self.scale

    def bounds(self, u, f_low, z: float = Z90) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper ends of the central interval of half-width ``z`` standard
        deviations (default the 90 % one)."""
        mean, std = self.predict(u, f_low)
        return mean - z * std, mean + z * std


def fit_targets(
    u: np.ndarray,
    names: Sequence[str],
    uvlm: Mapping[str, np.ndarray],
    strip: Mapping[str, np.ndarray],
    *,
    targets: Sequence[str] = TARGETS,
    calibrate: bool = True,
    calibration: np.ndarray | None = None,
    max_iterations: int = 10,
    **gp_options,
) -> dict[str, CalibratedSurrogate]:
    """One calibrated multi-fidelity surrogate per target on unit-box training points ``u``
    (n, d) with columns ``names``, UVLM values ``uvlm[target]`` and strip values
    ``strip[target]`` (n,) [target units]; ``gp_options`` as :func:`ipmc.analysis.fidelity.fit`.
    ``calibrate`` False: scale 1 (the GP's own intervals); ``calibration`` (bool, (n,); default
    all): the runs whose leave-one-out residuals set the scale, the space-filling ones (module
    docstring)."""
    u = np.asarray(u, dtype=float)
    keep = calibration_mask(calibration, len(u))
    cols = {n: u[:, j] for j, n in enumerate(names)}
    bounds = {n: (0.0, 1.0) for n in names}
    out = {}
    for t in targets:
        s = fit_mf(
            cols,
            np.asarray(uvlm[t], dtype=float),
            np.asarray(strip[t], dtype=float),
            name=t,
            bounds=bounds,
            max_iterations=max_iterations,
            **gp_options,
        )
        e, sd = loo_residuals(s)
        z = e / sd
        out[t] = CalibratedSurrogate(s, interval_scale(z[keep]) if calibrate else 1.0, z)
    return out


def coverage(y, lower, upper) -> float:
    """Share of ``y`` inside ``[lower, upper]`` (NaN when empty)."""
    y = np.asarray(y, dtype=float)
    if not y.size:
        return math.nan
    return float(np.mean((y >= lower) & (y <= upper)))


# --------------------------------------------------------------------------------------------
# The acquisition
# --------------------------------------------------------------------------------------------


def log_expected_improvement(mean, std, best) -> np.ndarray:
    """``log E[max(y - best, 0)]`` for ``y ~ N(mean, std^2)``, stable for improvements many
    standard deviations away: ``EI = std h(z)``, ``z = (mean - best) / std``,
    ``h(z) = z Phi(z) + phi(z)``, for ``z < 0`` written ``phi(z) (1 - |z| sqrt(pi / 2)
    erfcx(|z| / sqrt 2))`` (no underflow), and below ``z = -30`` (where that difference
    cancels) its asymptotic series ``phi(z) / z^2 (1 - 3 / z^2 + 15 / z^4)`` (relative error
    105 / z^6 < 2e-7; Abramowitz & Stegun 7.1.23)."""
    mean, std = np.broadcast_arrays(np.asarray(mean, float), np.asarray(std, float))
    z = (mean - best) / std
    log_phi = -0.5 * z**2 - 0.5 * math.log(2.0 * math.pi)
    a = np.abs(z)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        positive = np.log(z * ndtr(z) + np.exp(log_phi))
        bracket = 1.0 - a * math.sqrt(0.5 * math.pi) * erfcx(a / math.sqrt(2.0))
        negative = log_phi + np.log(np.maximum(bracket, 1e-300))
        w = 1.0 / np.maximum(a, 1.0) ** 2
        tail = log_phi + np.log(w) + np.log1p(-3.0 * w + 15.0 * w**2)
    out = np.where(z >= 0, positive, np.where(z > -30.0, negative, tail))
    return np.log(std) + out


def select_batch(
    u: np.ndarray,
    pred: Mapping[str, tuple[np.ndarray, np.ndarray]],
    verified: Mapping[str, np.ndarray],
    batch_size: int,
    *,
    min_distance: float = 0.05,
) -> tuple[np.ndarray, np.ndarray]:
    """Indices of ``batch_size`` candidates and their log acquisition values.

    ``u`` (n, d): the candidates' unit-box coordinates; ``pred[target] = (mean, std)`` at them
    (targets ``thrust``, ``net_lift_pair``, ``power``); ``verified``: the direct UVLM runs so
    far (``thrust``, ``net_lift_pair``, ``power_pair``, ``feasible`` of the other constraints).
    A candidate's value is ``log EI(net lift over the best verified feasible net lift at no
    more than its predicted power, or 0) + log P(thrust >= 0)``: the expected gain of the
    verified front at that power. With ``batch_size`` > 1 the first candidate is the front's
    low-power end: the largest ``log EI(least verified feasible pair power, minimised) +
    log P(thrust >= 0) + log P(net lift > 0)``. The rest take one candidate per power level
    (the ``batch_size - 1`` bins between quantiles of the predicted pair power of the
    candidates with P(thrust >= 0) >= 0.5, or of the ``8 batch_size`` most likely feasible ones
    when fewer are), the best of its bin at least ``min_distance`` (unit box) from the
    designs already taken; a bin without such a candidate takes the best remaining one of any power.
    """
    thrust_m, thrust_s = pred["thrust"]
    lift_m, lift_s = pred["net_lift_pair"]
    power = 2.0 * pred["power"][0]
    log_pof = log_ndtr(thrust_m / thrust_s)
    ok = (
        (np.asarray(verified["thrust"]) >= 0)
        & (np.asarray(verified["net_lift_pair"]) > 0)
        & np.asarray(verified["feasible"], bool)
    )
    v_lift = np.asarray(verified["net_lift_pair"])[ok]
    v_power = np.asarray(verified["power_pair"])[ok]
    # the best verified feasible net lift at no more power than each candidate's (0 if none)
    order = np.argsort(v_power, kind="stable")
    best_at = np.maximum.accumulate(np.r_[0.0, np.maximum(v_lift[order], 0.0)])
    best = best_at[np.searchsorted(v_power[order], power, side="right")]
    acq = log_expected_improvement(lift_m, lift_s, best) + log_pof
    # the power levels: quantiles over the candidates likely to be feasible (P >= 0.5), or
    # over the 8 batch_size most likely ones when fewer are (nothing flies yet)
    likely = log_pof >= math.log(0.5)
    if likely.sum() < batch_size:
        likely = np.zeros(len(u), bool)
        likely[np.argsort(-log_pof, kind="stable")[: 8 * batch_size]] = True
    n_levels = max(1, batch_size - 1)
    quantiles = np.quantile(power[likely], np.arange(1, n_levels) / n_levels)
    edges = np.r_[-np.inf, quantiles, np.inf]
    # the front's low-power end: the expected improvement of the least verified feasible power
    # (minimised), weighted by P(thrust >= 0) P(net lift > 0)
    power_s = 2.0 * pred["power"][1]
    least = float(v_power.min()) if v_power.size else float(power.max())
    end = log_expected_improvement(-power, power_s, -least) + log_pof + log_ndtr(lift_m / lift_s)
    chosen, values = [], []
    free = np.ones(len(u), bool)
    slots = [(end, free)] if batch_size > 1 else []
    slots += [(acq, (power > lo) & (power <= hi)) for lo, hi in itertools.pairwise(edges)]
    for value, level in slots:
        pool = free & level if (free & level).any() else free
        if not pool.any():
            break
        i = int(np.flatnonzero(pool)[np.argmax(value[pool])])
        chosen.append(i)
        values.append(float(value[i]))
        free &= np.linalg.norm(u - u[i], axis=1) >= min_distance
    return np.array(chosen, dtype=np.int64), np.array(values)


# --------------------------------------------------------------------------------------------
# The verified front
# --------------------------------------------------------------------------------------------


def pareto_mask(maximise: np.ndarray, minimise: np.ndarray) -> np.ndarray:
    """Non-dominated points of (maximise, minimise): no other point is at least as good in
    both and better in one (ties kept)."""
    a = np.asarray(maximise, float)[:, None]
    b = np.asarray(minimise, float)[:, None]
    dominated = ((a.T >= a) & (b.T <= b) & ((a.T > a) | (b.T < b))).any(axis=1)
    return ~dominated


def verified_front(
    net_lift: np.ndarray, power_pair: np.ndarray, thrust: np.ndarray, feasible: np.ndarray
) -> np.ndarray:
    """Indices of the verified self-propelled front: direct UVLM values with thrust >= 0, net
    lift > 0 and the other constraints met (``feasible``), non-dominated in (net lift max,
    power min), by increasing power. Judged on the direct runs only, never on predictions."""
    ok = (np.asarray(thrust) >= 0) & (np.asarray(net_lift) > 0) & np.asarray(feasible, bool)
    idx = np.flatnonzero(ok)
    if not idx.size:
        return idx
    keep = idx[pareto_mask(np.asarray(net_lift)[idx], np.asarray(power_pair)[idx])]
    return keep[np.argsort(np.asarray(power_pair)[keep], kind="stable")]


def closest_design(
    net_lift: np.ndarray, thrust: np.ndarray, feasible: np.ndarray
) -> tuple[int, str]:
    """The verified design that comes closest to flying, and the constraint that binds it.

    Among the direct runs meeting the other constraints (``feasible``): the largest thrust with
    net lift > 0 (binding: ``thrust >= 0``); else the largest net lift with thrust >= 0
    (binding: ``net lift > 0``); else the largest thrust (binding: both). ``(-1, "")`` when no
    run meets the other constraints.
    """
    net_lift, thrust = np.asarray(net_lift, float), np.asarray(thrust, float)
    ok = np.asarray(feasible, bool) & np.isfinite(net_lift) & np.isfinite(thrust)
    for mask, value, binding in (
        (ok & (net_lift > 0), thrust, "thrust >= 0"),
        (ok & (thrust >= 0), net_lift, "net lift > 0"),
        (ok, thrust, "thrust >= 0 and net lift > 0"),
    ):
        if mask.any():
            idx = np.flatnonzero(mask)
            return int(idx[np.argmax(value[idx])]), binding
    return -1, ""
