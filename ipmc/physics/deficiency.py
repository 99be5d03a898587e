"""Lift-deficiency functions of the strip theory (docs/model.md sec. 2.2).

Scherer's rational form with Jones' finite-span modification (DeLaurier 1993, eqs 4-6), and the
exact Theodorsen function ``C(k) = H1(k) / (H1(k) + i H0(k))`` (Hankel functions of the second
kind) with its limits set explicitly.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import hankel2

from ipmc.physics import checks as _checks

__all__ = ["lift_deficiency"]


def _scherer_coefficients(aspect_ratio):
    """``C1, C2`` of Scherer's form with Jones' aspect-ratio modification (DeLaurier eq. 4)."""
    ar = np.asarray(aspect_ratio, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        c1 = np.where(np.isinf(ar), 0.5, 0.5 * ar / (2.32 + ar))
        c2 = 0.181 + np.where(np.isinf(ar), 0.0, 0.772 / ar)
    return c1, c2


def _theodorsen(k):
    """Exact Theodorsen ``C(k) = H1(k) / (H1(k) + i H0(k))`` with Hankel functions of the 2nd
    kind; the limits ``C(0) = 1`` and ``C(inf) = 1/2`` are set explicitly (the Hankel functions
    over- or underflow there)."""
    k = np.asarray(k, dtype=float)
    out = np.empty(k.shape, dtype=complex)
    zero = k == 0.0
    big = k > 1e12
    mid = ~(zero | big)
    km = k[mid]
    h1 = hankel2(1, km)
    h0 = hankel2(0, km)
    out[mid] = h1 / (h1 + 1j * h0)
    out[zero] = 1.0
    out[big] = 0.5
    return out


def _deficiency_parts(k, aspect_ratio, exact):
    """``F`` and ``G/k`` without cancellation at small ``k`` (model.md section 2)."""
    if exact:
        c = _theodorsen(k)
        with np.errstate(divide="ignore", invalid="ignore"):
            g_over_k = np.where(k > 0, c.imag / np.where(k > 0, k, 1.0), -np.inf)
        return c.real, g_over_k
    c1, c2 = _scherer_coefficients(aspect_ratio)
    den = k * k + c2 * c2
    f = 1.0 - c1 * k * k / den  # DeLaurier eq. (5)
    g_over_k = -c1 * c2 / den  # DeLaurier eq. (6), divided by k in closed form
    return f, g_over_k


def lift_deficiency(k, aspect_ratio=math.inf, exact=False):
    """Lift-deficiency function ``C(k) = F(k) + i G(k)`` (no Jones factor).

    Parameters
    ----------
    k : array_like
        Reduced frequency ``c omega / (2 U)`` [-], >= 0 (``inf`` allowed).
    aspect_ratio : array_like
        Aspect ratio ``AR`` [-], > 0 (``inf`` for the 2-D section); used by Scherer's form only:
        ``C1 = 0.5 AR/(2.32 + AR)``, ``C2 = 0.181 + 0.772/AR`` (DeLaurier 1993, eqs 4-6).
    exact : bool
        ``True``: the exact Theodorsen function (Hankel functions of the second kind);
        ``False``: Scherer's rational form ``1 - C1 k^2/(k^2+C2^2) - i C1 C2 k/(k^2+C2^2)``.

    Returns
    -------
    complex ndarray
        ``F + i G`` of the broadcast shape of ``k`` and ``aspect_ratio`` (a numpy complex scalar
        for scalar inputs).
    """
    k = _checks.check_lower_bound("k", k, strict=False)
    aspect_ratio = _checks.check_lower_bound("aspect_ratio", aspect_ratio, strict=True)
    k, aspect_ratio = np.broadcast_arrays(k, aspect_ratio)
    if exact:
        return _theodorsen(k)[()]
    c1, c2 = _scherer_coefficients(aspect_ratio)
    with np.errstate(invalid="ignore"):
        den = k * k + c2 * c2
        f = np.where(np.isinf(k), 1.0 - c1, 1.0 - c1 * k * k / den)
        g = np.where(np.isinf(k), 0.0, -c1 * c2 * k / den)
    return (f + 1j * g)[()]
