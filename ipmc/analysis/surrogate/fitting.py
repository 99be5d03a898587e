"""Fitting a surrogate: :func:`fit` (maximum-likelihood hyperparameters from scratch) and
:func:`update` (more training points, refit from the current hyperparameters)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr

from ipmc.analysis.surrogate.inputs import (
    check_bound_pair,
    check_inside,
    columns,
    matrix,
    resolve_bounds,
    units,
)
from ipmc.analysis.surrogate.kernel import NU_CHOICES
from ipmc.analysis.surrogate.model import Surrogate, build, check_surrogate
from ipmc.analysis.surrogate.optimize import fit_theta, starts
from ipmc.physics.checks import check_choice, check_int_at_least

__all__ = ["fit", "update"]


def _kernel_bounds(length_scale_bounds, constant_bounds, noise_bounds):
    return (
        check_bound_pair("length_scale_bounds", length_scale_bounds),
        check_bound_pair("constant_bounds", constant_bounds),
        check_bound_pair("noise_bounds", noise_bounds),
    )


def _normalised_latent(y: np.ndarray, log_target: bool) -> np.ndarray:
    z = np.log(y) if log_target else y
    return (z - z.mean()) / z.std()


def _training_inputs(inputs, input_names) -> tuple[tuple[str, ...], np.ndarray]:
    names, _ = columns(inputs, input_names, "inputs")
    X, shape = matrix(inputs, names, "inputs")
    if len(shape) != 1:
        raise ValueError(f"inputs must be 1-D (one entry per training point), got shape {shape}")
    return names, X


def _training_target(target, n: int, name, target_units, log_target):
    """Validated ``(y, name, target_units, log_target)`` of a training target."""
    if isinstance(target, xr.DataArray):
        name = name if name is not None else (str(target.name) if target.name else None)
        if target_units is None:
            target_units = str(target.attrs.get("units", ""))
    name = "target" if name is None else str(name)
    y = np.array(target, dtype=float)  # a copy: the surrogate's arrays are made read-only
    if y.shape != (n,):
        raise ValueError(f"target must have shape ({n},) to match the inputs, got {y.shape}")
    if not np.all(np.isfinite(y)):
        raise ValueError(f"target {name!r} must be finite, got {float(y[~np.isfinite(y)][0])!r}")
    if n < 3:
        raise ValueError(f"inputs must hold at least 3 training points, got {n}")
    if np.ptp(y) == 0:
        raise ValueError(f"target {name!r} is constant ({float(y[0])!r}); a surrogate is pointless")
    if log_target is None:
        log_target = bool(np.all(y > 0))
    elif log_target and not np.all(y > 0):
        raise ValueError(
            f"log_target=True needs target {name!r} > 0 everywhere, got {float(y[y <= 0][0])!r} "
            f"({int(np.sum(y <= 0))} entries <= 0); allowed range: (0, inf)"
        )
    return y, name, target_units or "", bool(log_target)


def fit(
    inputs,
    target,
    *,
    name: str | None = None,
    input_names: Sequence[str] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    log_target: bool | None = None,
    nu: float = 2.5,
    n_starts: int = 6,
    seed: int = 0,
    length_scale_bounds: tuple[float, float] = (1e-2, 1e3),
    constant_bounds: tuple[float, float] = (1e-3, 1e4),
    noise_bounds: tuple[float, float] = (1e-8, 1e-1),
    variance_calibration: str = "loo",
    target_units: str | None = None,
) -> Surrogate:
    """Fit a GP surrogate of ``target`` over ``inputs``.

    Parameters
    ----------
    inputs : xarray.Dataset or mapping of str to 1-D array
        Training inputs, one variable per input, all of length ``n_train`` [input units; units
        are taken from a Dataset's ``units`` attrs].
    target : array of shape (n_train,) or xarray.DataArray
        Training outputs [target units].
    name : str, optional
        Target name; default the DataArray's name, else ``"target"``.
    input_names : sequence of str, optional
        Which variables of ``inputs`` are inputs, in model order; default all of them.
    bounds : mapping of input name to (low, high), optional
        Trusted domain and scaling box [input units]; pass the design bounds. Default: the
        training min/max (then a test design over the same box has points outside it).
    log_target : bool, optional
        Model ``log(target)``. Default (None): True when every training value is > 0.
    nu : {0.5, 1.5, 2.5, inf}
        Matern smoothness; 2.5 (twice differentiable) suits the smooth solver outputs.
    n_starts : int >= 1
        L-BFGS-B starts of the likelihood maximisation: the initial guess (unit signal variance,
        length scales 0.5, noise ``max(1e-6, 10 noise_bounds[0])``), then ``n_starts - 1``
        log-uniform random hyperparameters within the bounds.
    seed : int >= 0
        Seed of the random starts.
    length_scale_bounds : (float, float)
        Bounds of the length scales as fractions of each input's range.
    constant_bounds, noise_bounds : (float, float)
        Bounds of the signal variance and of the white-noise variance, in units of the
        normalised (zero-mean, unit-variance) training target, squared. The noise floor is tiny
        by default because the solver is deterministic.
    variance_calibration : {"loo", "ml"}
        ``"loo"`` (default): keep the maximum-likelihood length scales but rescale the kernel's
        signal and noise variances so that the leave-one-out residuals of the training points
        are calibrated on average (Bachoc 2013; see :attr:`Surrogate.variance_scale`). For the
        smooth deterministic targets of this project, plain maximum likelihood (``"ml"``) gives
        intervals that are far too wide (90 % intervals covering ~100 % of test points).
    target_units : str, optional
        UDUNITS string of the target (default: the DataArray's ``units`` attr or ``""``).
    """
    check_choice("nu", nu, NU_CHOICES)
    check_choice("variance_calibration", variance_calibration, ("loo", "ml"))
    n_starts = check_int_at_least("n_starts", n_starts, 1)
    seed = check_int_at_least("seed", seed, 0)
    kernel_bounds = _kernel_bounds(length_scale_bounds, constant_bounds, noise_bounds)
    names, X = _training_inputs(inputs, input_names)
    y, name, target_units, log_target = _training_target(
        target, X.shape[0], name, target_units, log_target
    )
    lower, upper, source = resolve_bounds(names, X, bounds)
    theta0 = np.log(np.r_[1.0, np.full(len(names), 0.5), max(1e-6, 10 * kernel_bounds[2][0])])
    theta, runs = fit_theta(
        (X - lower) / (upper - lower),
        _normalised_latent(y, log_target),
        float(nu),
        kernel_bounds,
        starts(theta0, len(names), kernel_bounds, n_starts, seed, "initial"),
    )
    return build(
        name=name,
        input_names=tuple(names),
        lower=lower,
        upper=upper,
        bounds_source=source,
        log_target=log_target,
        nu=float(nu),
        x_train=X,
        y_train=y,
        theta=theta,
        variance_calibration=variance_calibration,
        length_scale_bounds=kernel_bounds[0],
        constant_bounds=kernel_bounds[1],
        noise_bounds=kernel_bounds[2],
        n_starts=n_starts,
        seed=seed,
        optimizer_runs=tuple(runs),
        target_units=target_units,
        input_units=units(inputs, names),
    )


def update(surrogate: Surrogate, inputs, target, *, n_starts: int | None = None) -> Surrogate:
    """Add training points and refit the hyperparameters (bounds, scaling and seed unchanged).

    The optimiser starts from the current hyperparameters, then ``n_starts - 1`` random starts
    (``n_starts`` default: the surrogate's) drawn with the seed ``surrogate.seed + n_train``
    (``n_train`` after the update: fixed, and new for every training-set size). New points must
    lie inside the bounds.
    """
    s = check_surrogate(surrogate)
    n_starts = check_int_at_least("n_starts", s.n_starts if n_starts is None else n_starts, 1)
    X_new, shape = matrix(inputs, s.input_names, "inputs")
    y_new = np.asarray(target, dtype=float).ravel()
    if len(shape) != 1 or y_new.shape != (X_new.shape[0],):
        raise ValueError(
            f"update: inputs must be 1-D and target of the same length, got input shape {shape} "
            f"and target shape {np.shape(target)}"
        )
    if not np.all(np.isfinite(y_new)):
        raise ValueError(f"update: target {s.name!r} must be finite")
    if s.log_target and not np.all(y_new > 0):
        raise ValueError(
            f"update: target {s.name!r} is modelled in log space and must be > 0, "
            f"got {float(y_new[y_new <= 0][0])!r}; allowed range: (0, inf)"
        )
    check_inside(s.input_names, X_new, s.lower, s.upper, "update inputs")
    X = np.concatenate([s.x_train, X_new])
    y = np.concatenate([s.y_train, y_new])
    kernel_bounds = (s.length_scale_bounds, s.constant_bounds, s.noise_bounds)
    theta, runs = fit_theta(
        (X - s.lower) / (s.upper - s.lower),
        _normalised_latent(y, s.log_target),
        s.nu,
        kernel_bounds,
        starts(s.theta, len(s.input_names), kernel_bounds, n_starts, s.seed + len(X), "previous"),
    )
    return build(
        name=s.name,
        input_names=s.input_names,
        lower=np.array(s.lower),
        upper=np.array(s.upper),
        bounds_source=s.bounds_source,
        log_target=s.log_target,
        nu=s.nu,
        x_train=X,
        y_train=y,
        theta=theta,
        variance_calibration=s.variance_calibration,
        length_scale_bounds=s.length_scale_bounds,
        constant_bounds=s.constant_bounds,
        noise_bounds=s.noise_bounds,
        n_starts=n_starts,
        seed=s.seed,
        optimizer_runs=tuple(runs),
        target_units=s.target_units,
        input_units=s.input_units,
    )
