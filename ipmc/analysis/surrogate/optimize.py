"""Maximum-likelihood hyperparameters: L-BFGS-B from several starts (the initial guess, then
log-uniform random starts within the bounds, as scikit-learn draws them)."""

from __future__ import annotations

import warnings

import numpy as np

from ipmc.analysis.surrogate.kernel import log_marginal_likelihood

__all__ = ["fit_theta", "log_bounds", "starts"]


def log_bounds(n_inputs: int, kernel_bounds) -> np.ndarray:
    """Optimisation bounds of ``theta`` (log hyperparameters), one row per hyperparameter.

    ``kernel_bounds`` is ``(length_scale_bounds, constant_bounds, noise_bounds)``.
    """
    ls_b, c_b, n_b = kernel_bounds
    return np.log(np.array([c_b] + [ls_b] * n_inputs + [n_b]))


def starts(
    theta0, n_inputs: int, kernel_bounds, n_starts: int, seed: int, kind: str
) -> list[tuple[str, np.ndarray]]:
    """``n_starts`` optimiser starts: ``theta0`` (labelled ``kind``), then ``n_starts - 1``
    log-uniform random starts within the bounds drawn from ``np.random.default_rng(seed)``."""
    bounds = log_bounds(n_inputs, kernel_bounds)
    rng = np.random.default_rng(seed)
    out = [(kind, np.asarray(theta0, dtype=float))]
    out += [("random", rng.uniform(bounds[:, 0], bounds[:, 1])) for _ in range(n_starts - 1)]
    return out


def _maximise(
    xs: np.ndarray,
    y: np.ndarray,
    nu: float,
    bounds: np.ndarray,
    start_list: list[tuple[str, np.ndarray]],
) -> tuple[np.ndarray, float, list[dict]]:
    """Maximise the log marginal likelihood from each start with L-BFGS-B; return the best."""
    # imported here: scipy.optimize takes about 0.5 s to import, paid otherwise by every job
    # that only reads or samples a fitted surrogate (the UVLM jobs of the design search too)
    from scipy.optimize import minimize

    def objective(theta):
        lml, grad = log_marginal_likelihood(theta, xs, y, nu)
        return -lml, -grad

    runs, best = [], None
    for kind, theta0 in start_list:
        x0 = np.clip(theta0, bounds[:, 0], bounds[:, 1])
        res = minimize(objective, x0, method="L-BFGS-B", jac=True, bounds=bounds)
        runs.append(
            {
                "start": kind,
                "log_marginal_likelihood": float(-res.fun) if np.isfinite(res.fun) else None,
                "converged": bool(res.success),
                "n_iter": int(res.nit),
                "message": str(res.message),
            }
        )
        if np.isfinite(res.fun) and (best is None or res.fun < best.fun):
            best = res
    if best is None:
        raise ValueError(
            "surrogate fit failed: the kernel matrix is not positive definite at any optimiser "
            "start; raise noise_bounds[0] (the lower bound of the white-noise variance)"
        )
    return np.asarray(best.x, dtype=float), float(-best.fun), runs


def fit_theta(
    xs: np.ndarray, z_norm: np.ndarray, nu: float, kernel_bounds, start_list
) -> tuple[np.ndarray, list[dict]]:
    """Maximum-likelihood ``theta`` for scaled inputs ``xs`` and the normalised latent target
    ``z_norm``, and one record per start (``start``, ``log_marginal_likelihood``, ``converged``,
    ``n_iter``, ``message``)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        theta, _, runs = _maximise(
            xs, z_norm, nu, log_bounds(xs.shape[1], kernel_bounds), start_list
        )
    return theta, runs
