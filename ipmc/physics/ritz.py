"""The Ritz basis of the beam in air: the clamped-free modes and the static residual shape.

docs/model.md sec. 3.8.2. The in-vacuo beam of :mod:`ipmc.physics.structure` with the static
correction (model.md sec. 1.6) is exactly a Ritz model on ``N + 1`` shapes: the first ``N``
clamped-free modes ``phi_n`` and the residual static shape

    r(xi) = xi^2 / 2 - sum_{n<=N} phi_n(xi) c_n / lambda_n^4,      xi = y / L_f,

the static deflection under a tip moment minus its part in the retained modes, whose mass is
neglected (the truncated modes respond quasi-statically). ``r`` is orthogonal to every
retained mode in mass and in stiffness (``int phi_n r = 0``: ``int phi_n xi^2/2 = c_n /
lambda_n^4`` by parts; ``int phi_n'' r'' = 0``), so both matrices are diagonal:

    stiffness  kappa_n = lambda_n^4,    kappa_0 = int r''^2 = r'(1) = nu
    mass       m_n = 1,                 m_0 = 0 (quasi-static)
    air        a_n = 1,                 a_0 = mu = int r^2   (uniform strip load, sec. 3.8.3)
    actuation  g_n = c_n,               g_0 = nu             (tip slopes psi_k'(1))
    tip        phi_n(1) = 2 (-1)^(n+1), r(1) = 1/2 - sum_n phi_n(1) c_n / lambda_n^4

with ``nu = 1 - sum_n c_n^2 / lambda_n^4``.

With ``static_correction=False`` the basis is the modes alone (the seed's plain modal sum).
The deflection is ``w(y) = L_f sum_k psi_k(y / L_f) z_k`` with dimensionless coordinates ``z``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics.modes import cantilever_modes, readonly

__all__ = ["RitzBasis", "ritz_basis"]

_QUADRATURE_NODES = 96  # Gauss-Legendre nodes for int r^2 (r is entire: exact to rounding)


@dataclass(frozen=True)
class RitzBasis:
    """The ``N`` clamped-free modes (and, with the static correction, the residual shape).

    Index 0 is the residual shape when :attr:`residual` is True; the modes follow. All arrays
    have one entry per shape (last axis), dimensionless.

    Attributes
    ----------
    n_modes : int
        Number of retained modes ``N``.
    residual : bool
        Whether the residual static shape is part of the basis (the static correction).
    stiffness : numpy.ndarray
        ``int psi_k''^2 dxi`` [-]: ``lambda_n^4`` and ``nu``.
    structural_mass : numpy.ndarray
        ``int psi_k^2 dxi`` of the beam's own inertia [-]: 1 for the modes, 0 for the residual.
    air_mass : numpy.ndarray
        ``int psi_k^2 dxi`` [-]: 1 for the modes, ``mu`` for the residual (the uniform strip
        load of model.md sec. 3.8.3 acts on the whole deflection).
    tip_slope : numpy.ndarray
        ``psi_k'(1)`` [-]: the work of a uniform actuation moment on each shape.
    tip_value : numpy.ndarray
        ``psi_k(1)`` [-].
    """

    n_modes: int
    residual: bool
    stiffness: np.ndarray
    structural_mass: np.ndarray
    air_mass: np.ndarray
    tip_slope: np.ndarray
    tip_value: np.ndarray

    @property
    def size(self) -> int:
        """Number of shapes."""
        return int(self.stiffness.size)

    def shape(self, xi):
        """``psi_k(xi)`` [-] at ``xi = y / L_f`` in [0, 1]; the shape on a new last axis."""
        return self._evaluate(xi, derivative=False)

    def slope(self, xi):
        """``d psi_k / d xi`` [-] at ``xi``; the shape on a new last axis."""
        return self._evaluate(xi, derivative=True)

    def _evaluate(self, xi, derivative):
        modes = cantilever_modes(self.n_modes)
        xi = np.asarray(xi, dtype=float)
        phi = modes.slope(xi) if derivative else modes.shape(xi)
        if not self.residual:
            return phi
        static = modes.tip_slope / modes.eigenvalues**4  # c_n / lambda_n^4
        base = xi if derivative else 0.5 * xi * xi
        r = base - np.sum(phi * static, axis=-1)
        return np.concatenate([r[..., None], phi], axis=-1)


@lru_cache(maxsize=64)
def ritz_basis(n_modes: int, static_correction: bool = True) -> RitzBasis:
    """The Ritz basis of ``n_modes`` modes (plus the residual shape with the static correction).

    Parameters
    ----------
    n_modes : int
        Number of clamped-free modes, >= 1.
    static_correction : bool
        Include the residual static shape (the default of the structure, model.md sec. 1.6).
    """
    n_modes = _checks.check_int_at_least("n_modes", n_modes, 1)
    modes = cantilever_modes(n_modes)
    lam4 = modes.eigenvalues**4
    c = modes.tip_slope
    stiffness, structural, air = lam4, np.ones(n_modes), np.ones(n_modes)
    slope, tip = c, modes.tip_value
    if static_correction:
        nu = 1.0 - np.sum(c * c / lam4)
        r_tip = 0.5 - np.sum(modes.tip_value * c / lam4)
        nodes, weights = np.polynomial.legendre.leggauss(_QUADRATURE_NODES)
        xi = 0.5 * (1.0 + nodes)
        basis = RitzBasis(n_modes, True, *(np.zeros(n_modes + 1),) * 5)
        r = basis.shape(xi)[..., 0]
        mu = float(np.sum(0.5 * weights * r * r))
        stiffness = np.concatenate([[nu], lam4])
        structural = np.concatenate([[0.0], structural])
        air = np.concatenate([[mu], air])
        slope = np.concatenate([[nu], c])
        tip = np.concatenate([[r_tip], tip])
    return RitzBasis(
        n_modes=n_modes,
        residual=bool(static_correction),
        stiffness=readonly(stiffness),
        structural_mass=readonly(structural),
        air_mass=readonly(air),
        tip_slope=readonly(slope),
        tip_value=readonly(tip),
    )
