"""Clamped-free Euler-Bernoulli beam modes (seed eqs 9-10), dimensionless, stable for every n.

docs/model.md sec. 1 ("Clamped-free modes", "Numerics"): the eigenvalues ``lambda_n`` of
``cos(lambda) cosh(lambda) = -1``, the constants ``sigma_n``, the shapes ``Phi_n`` and their
derivatives in an exponentially stable form, and the weights of the modal sums that
:mod:`ipmc.physics.structure` uses.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ipmc.physics import checks as _checks

__all__ = ["DEFAULT_N_MODES", "CantileverModes", "cantilever_modes", "modal_weights"]

DEFAULT_N_MODES = 6
"""Number of assumed modes used by default [choice, model.md sec. 1]."""


@dataclass(frozen=True)
class CantileverModes:
    """Clamped-free Euler-Bernoulli modes ``n = 1 .. n_modes`` (seed eqs 9-10), dimensionless.

    Attributes
    ----------
    eigenvalues : numpy.ndarray
        ``lambda_n = beta_n L_f``, roots of ``cos(lambda) cosh(lambda) = -1`` [-].
    sigma : numpy.ndarray
        ``sigma_n = (sinh lambda_n - sin lambda_n) / (cosh lambda_n + cos lambda_n)`` [-]
        (equal, at the roots, to the seed's eq. 10 form ``(cosh + cos)/(sinh + sin)``).
    tip_value : numpy.ndarray
        ``Phi_n(L_f)`` [-] (= 2 (-1)^(n+1)).
    tip_slope : numpy.ndarray
        ``L_f Phi_n'(L_f)`` [-] (-> 2 lambda_n (-1)^(n+1) for large n).

    Notes
    -----
    The textbook form ``cosh - cos - sigma (sinh - sin)`` cancels catastrophically above
    ``lambda ~ 12`` (model.md sec. 1, numerics). Here it is written as
    ``(1+sigma)/2 e^(-lambda xi) + g e^(lambda (xi-1)) - cos(lambda xi) + sigma sin(lambda xi)``
    with ``g = (1 - sigma) e^lambda / 2 = (e^-lambda + cos lambda + sin lambda) /
    (1 + e^(-2 lambda) + 2 cos(lambda) e^-lambda)``, which is exact and stable for every n
    and tends to the asymptotic values (``sigma_n -> 1``, ``lambda_n -> (n - 1/2) pi``) by
    itself.
    """

    eigenvalues: np.ndarray
    sigma: np.ndarray
    growth: np.ndarray = field(repr=False)
    tip_value: np.ndarray = field(repr=False)
    tip_slope: np.ndarray = field(repr=False)

    @property
    def n_modes(self) -> int:
        """Number of modes."""
        return int(self.eigenvalues.size)

    def _parts(self, xi):
        xi = np.asarray(xi, dtype=float)[..., None]
        lam = self.eigenvalues
        lx = lam * xi
        decay = 0.5 * (1.0 + self.sigma) * np.exp(-lx)
        rise = self.growth * np.exp(lam * (xi - 1.0))
        return lam, lx, decay, rise

    def shape(self, xi):
        """``Phi_n(xi L_f)`` [-] at ``xi = x / L_f`` in [0, 1]; mode on a new last axis."""
        _, lx, decay, rise = self._parts(xi)
        return decay + rise - np.cos(lx) + self.sigma * np.sin(lx)

    def slope(self, xi):
        """``L_f Phi_n'(xi L_f)`` [-] at ``xi = x / L_f``; mode on a new last axis."""
        lam, lx, decay, rise = self._parts(xi)
        return lam * (-decay + rise + np.sin(lx) + self.sigma * np.cos(lx))

    def curvature(self, xi):
        """``L_f^2 Phi_n''(xi L_f)`` [-] at ``xi = x / L_f``; mode on a new last axis."""
        lam, lx, decay, rise = self._parts(xi)
        return lam**2 * (decay + rise + np.cos(lx) - self.sigma * np.sin(lx))


def readonly(arr):
    arr = np.array(arr, dtype=float)
    arr.setflags(write=False)
    return arr


@lru_cache(maxsize=64)
def cantilever_modes(n_modes: int = DEFAULT_N_MODES) -> CantileverModes:
    """The first ``n_modes`` clamped-free modes (seed eqs 9-10), computed once and cached.

    Parameters
    ----------
    n_modes : int
        Number of modes, >= 1.
    """
    n_modes = _checks.check_int_at_least("n_modes", n_modes, 1)
    n = np.arange(1, n_modes + 1, dtype=float)
    lam = (n - 0.5) * np.pi
    # Newton on cos(lambda) + sech(lambda) = 0 (the frequency equation divided by cosh,
    # well conditioned for every n); sech and tanh through exp(-lambda), no overflow.
    for _ in range(50):
        e = np.exp(-lam)
        sech = 2.0 * e / (1.0 + e * e)
        tanh = (1.0 - e * e) / (1.0 + e * e)
        step = (np.cos(lam) + sech) / (-np.sin(lam) - tanh * sech)
        lam = lam - step
        if np.all(np.abs(step) <= 1e-15 * lam):
            break
    e = np.exp(-lam)
    cos, sin = np.cos(lam), np.sin(lam)
    norm = 1.0 + e * e + 2.0 * cos * e  # (cosh + cos) * 2 e^-lambda
    sigma = (1.0 - e * e - 2.0 * sin * e) / norm  # seed eq. 10 (sinh - sin)/(cosh + cos)
    growth = (e + cos + sin) / norm  # (1 - sigma) e^lambda / 2
    tip_value = 0.5 * (1.0 + sigma) * e + growth - cos + sigma * sin
    tip_slope = lam * (-0.5 * (1.0 + sigma) * e + growth + sin + sigma * cos)
    return CantileverModes(
        eigenvalues=readonly(lam),
        sigma=readonly(sigma),
        growth=readonly(growth),
        tip_value=readonly(tip_value),
        tip_slope=readonly(tip_slope),
    )


@lru_cache(maxsize=64)
def modal_weights(n_modes: int, static_correction: bool, blocked: bool) -> np.ndarray:
    """Weights (n_modes, 2 or 3) of the modal sums for W, Theta (and the tip-force compliance)."""
    modes = cantilever_modes(n_modes)
    lam4 = modes.eigenvalues**4
    columns = [
        modes.tip_value * modes.tip_slope,  # a_n = Phi_n(L) L Phi_n'(L)
        modes.tip_slope**2,  # c_n^2
    ]
    if blocked:
        columns.append(modes.tip_value**2)  # Phi_n(L)^2, tip force -> tip deflection
    weights = np.stack(columns, axis=-1)
    if static_correction:
        weights = weights / lam4[:, None]
    return readonly(weights)
