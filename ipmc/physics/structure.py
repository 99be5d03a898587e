"""Assumed-modes electromechanical IPMC cantilever in the frequency domain (seed eqs 1-27).

Section 1 of ``docs/model.md``. The wing is an Euler-Bernoulli cantilever (free length
``L_f``, width ``b``, thickness ``h``) expanded in the clamped-free modes ``Phi_n`` (seed eq. 9),
driven by a voltage ``v`` over one electrode pair of length ``L_t`` (seed eq. 11). The modal
system of seed eq. 26 with free deflection (``f = 0``) reads

    [[K - w^2 M, Psi], [Psi^T, Cinv]] {A; q} = {0; v}

with diagonal ``M_nn = rho b h L_f``, ``K_nn = c11 b h^3 L_f beta_n^4 / 12``,
``Psi_n = -h13 h^2 Phi_n'(L_f) / (2 L_t)`` and ``Cinv = h / (eps33 b L_t)``.

Closed form used here (the coupling has rank one): eliminating ``q`` shows that the voltage
loads the beam like a tip moment ``M_eff = M_v / (1 - kappa G_Theta)``, with
``M_v = d c11 b h v / 2`` and ``kappa = d^2 c11^2 b h^3 / (4 eps33 L_t)``, where ``G_W`` and
``G_Theta`` are the beam's tip deflection and tip slope per unit tip moment. Then
``W = G_W M_eff``, ``Theta = G_Theta M_eff`` and ``q = C v + (d c11 b h / 2) Theta`` with
``C = eps33 b L_t / h``. With the plain modal sums this is exactly the seed's system solved by
Sherman-Morrison. By default ``G_W`` and ``G_Theta`` carry the residual static flexibility of
the truncated modes (model.md sec. 1, "Modal truncation"), and the same correction enters the
deflection shape; ``static_correction=False`` gives the seed's plain modal sum.

Size of the coupling with the defaults: ``kappa G_Theta -> 3 d(0)^2 c11 L_f / (eps33 L_t)``
= 0.55 % at DC (a softening: the static deflection is 0.56 % above ``3 d V L^2/h^2``). At the
first resonance ``|d|`` is 57-180 times smaller (docs/model.md sec. 1.4) and ``d(j w)`` nearly
imaginary, so the term is ~1e-7 and of the opposite sign (it moves ``f`` of the peak by +1e-7
to +5e-7 relative).

In dimensionless form, with ``Omega^2 = w^2 rho b h L_f^4 / EI`` (complex, ``EI = c11 b h^3/12``)
and ``r_n = 1 / (lambda_n^4 - Omega^2)``:

    G_W     = L_f^2/EI (1/2 + Omega^2 sum_n a_n r_n / lambda_n^4),  a_n = Phi_n(L_f) L_f Phi_n'(L_f)
    G_Theta = L_f/EI   (1   + Omega^2 sum_n c_n^2 r_n / lambda_n^4), c_n = L_f Phi_n'(L_f)

(static correction) or ``L_f^2/EI sum a_n r_n`` and ``L_f/EI sum c_n^2 r_n`` (plain sum).

Every field of :class:`~ipmc.physics.geometry.Wing` and :class:`~ipmc.physics.material.IPMC`, the
frequency and
the voltage broadcast together; the evaluation runs in cache-sized blocks over the broadcast
points (``numpy.nditer`` buffering), with no Python loop over points or frequencies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.modes import DEFAULT_N_MODES, cantilever_modes, readonly
from ipmc.physics.structure_kernels import (
    _BLOCK,  # noqa: F401 -- re-exported: the block size of the evaluation (tests)
    _blocked_kernel,
    _check_model,
    _free_kernel,
    _run,
    _validated,
)

SEARCH_BRACKET = (0.5, 1.5)
"""Bracket of the first-mode peak search, as multiples of ``f_1`` [choice].

Wide enough for the peak of ``|W|``: for one mode and ``|d| ~ 1/f`` the peak sits at
``f_1 sqrt(2/3)`` or above for every loss factor at which it exists (eta < 1/sqrt(3)); and
below the tip-deflection antiresonance (2.81 ``f_1``).
"""

_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
_GRID_POINTS = 21


# --------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class FrequencyResponse:
    """Free (unloaded) response of the IPMC cantilever to a harmonic voltage.

    Complex amplitudes: a quantity ``X`` is ``Re[X exp(j 2 pi f t)]`` in time. All arrays have
    the broadcast shape of the inputs (:attr:`shape`), except :attr:`modal_amplitudes`.

    Attributes
    ----------
    frequency : numpy.ndarray
        Frequency ``f`` [Hz], as given.
    voltage : numpy.ndarray
        Voltage amplitude ``v`` [V], as given.
    tip_deflection : numpy.ndarray
        Tip deflection ``W = w(L_f)`` [m], complex.
    tip_slope : numpy.ndarray
        Tip slope ``Theta = w'(L_f)`` [rad], complex.
    charge : numpy.ndarray
        Electrode charge ``q`` [C], complex.
    current : numpy.ndarray
        Current ``i = j 2 pi f q`` [A], complex.
    actuation_moment : numpy.ndarray
        Effective actuation moment ``M_eff`` [N m], complex: the voltage's load on the beam,
        a uniform bending moment (equivalent to a tip moment), including the coupling.
    frequency_parameter : numpy.ndarray
        ``Omega^2 = w^2 rho b h L_f^4 / EI`` [-], complex (module docstring); the modal
        amplitudes are ``A_n = L_f Phi_n'(L_f) (M_eff L_f^2 / EI) / (lambda_n^4 - Omega^2)``.
    wing, material : Wing, IPMC
        The inputs (for the deflection shape).
    n_modes : int
        Number of assumed modes.
    static_correction : bool
        Whether the residual static flexibility of the truncated modes is included.
    coupling : bool
        Whether the electrical equation feels the beam (two-way coupling).
    """

    frequency: np.ndarray
    voltage: np.ndarray
    tip_deflection: np.ndarray
    tip_slope: np.ndarray
    charge: np.ndarray
    current: np.ndarray
    actuation_moment: np.ndarray
    frequency_parameter: np.ndarray = field(repr=False)
    wing: Wing = field(repr=False)
    material: IPMC = field(repr=False)
    n_modes: int = DEFAULT_N_MODES
    static_correction: bool = True
    coupling: bool = True

    @property
    def shape(self) -> tuple[int, ...]:
        """Broadcast shape of the response."""
        return np.shape(self.tip_deflection)

    def _reduced_moment(self):
        """``M_eff L_f^2 / EI`` [m], shape :attr:`shape`."""
        w = self.wing
        bending = self.material.complex_modulus * w.width * np.asarray(w.thickness) ** 3 / 12.0
        return self.actuation_moment * np.asarray(w.length) ** 2 / bending

    def _amplitudes(self, subtract_static: bool):
        modes = cantilever_modes(self.n_modes)
        lam4 = modes.eigenvalues**4
        om2 = self.frequency_parameter[..., None]
        factor = modes.tip_slope * self._reduced_moment()[..., None]
        if subtract_static:
            # A_n - A_n,static = c_n m (1/(lambda^4 - Omega^2) - 1/lambda^4)
            return factor * om2 / (lam4 * (lam4 - om2))
        return factor / (lam4 - om2)

    @property
    def modal_amplitudes(self):
        """Modal amplitudes ``A_n`` [m], complex, shape ``shape + (n_modes,)``.

        ``(K_nn - w^2 M_nn) A_n = Phi_n'(L_f) M_eff``; with ``static_correction=False`` these
        solve the seed's system (eq. 26) exactly. Computed on access.
        """
        return self._amplitudes(subtract_static=False)

    def _positions(self, x):
        x = _checks.check_finite("x", x, "m")
        length = np.asarray(self.wing.length)[..., None]
        xi = x / length
        bad = ~((xi >= 0.0) & (xi <= 1.0 + 1e-12))
        if bad.any():
            first = np.broadcast_to(x, bad.shape)[bad].ravel()[0]
            raise ValueError(
                f"x must lie in [0, Wing.length], got {float(first)!r} m "
                f"(one of {int(np.count_nonzero(bad))} bad entries); "
                "allowed range: [0, free length] of each wing"
            )
        return x, np.minimum(xi, 1.0), length

    def deflection(self, x):
        """Deflection shape ``w(x)`` [m], complex, at positions ``x`` [m] along the free length.

        Parameters
        ----------
        x : array_like
            Positions from the clamp [m], in ``[0, Wing.length]``; its last axis is the
            position axis, broadcast against ``shape + (1,)``.

        Returns
        -------
        numpy.ndarray
            ``w(x)``, shape ``broadcast(shape + (1,), x.shape)``. With the static correction,
            ``w = M_eff x^2 / (2 EI) + sum_n Phi_n(x) (A_n - A_n,static)`` (model.md sec. 1).
        """
        x, xi, _ = self._positions(x)
        modes = cantilever_modes(self.n_modes)
        phi = modes.shape(xi)
        amps = self._amplitudes(self.static_correction)[..., None, :]
        w = np.sum(phi * amps, axis=-1)
        if self.static_correction:
            reduced = self._reduced_moment()[..., None]
            w = w + reduced * 0.5 * xi * xi
        return w

    def slope(self, x):
        """Slope shape ``dw/dx`` [rad], complex, at positions ``x`` [m]; see :meth:`deflection`."""
        x, xi, length = self._positions(x)
        modes = cantilever_modes(self.n_modes)
        dphi = modes.slope(xi)
        amps = self._amplitudes(self.static_correction)[..., None, :]
        s = np.sum(dphi * amps, axis=-1)
        if self.static_correction:
            s = s + self._reduced_moment()[..., None] * xi
        return s / length


@dataclass(frozen=True)
class OperatingPoint:
    """First-mode resonance of the free IPMC cantilever (model.md sec. 1, "Operating point").

    All arrays have the broadcast shape of the wing, the material and the voltage.

    Attributes
    ----------
    frequency : numpy.ndarray
        Frequency of the first-mode peak of ``|W(f)|`` [Hz] (independent of the voltage).
    tip_deflection : numpy.ndarray
        Tip deflection amplitude ``|W|`` at that frequency [m].
    flapping_angle : numpy.ndarray
        ``atan(|W| / L_f)`` [rad] (model.md sec. 1 [choice]).
    tip_slope_angle : numpy.ndarray
        ``atan(|Theta|)`` [rad].
    peak_found : numpy.ndarray
        Boolean: True where ``|W|`` has a local maximum inside the search bracket
        :data:`SEARCH_BRACKET` (False at very high loss factors, where ``|W|`` only falls
        with frequency and the result sits on the bracket's edge).
    response : FrequencyResponse
        The complex response at ``frequency`` (phase, charge, current, shape).
    """

    frequency: np.ndarray
    tip_deflection: np.ndarray
    flapping_angle: np.ndarray
    tip_slope_angle: np.ndarray
    peak_found: np.ndarray
    response: FrequencyResponse = field(repr=False)


# --------------------------------------------------------------------------------------------
# Public functions


def natural_frequencies(wing: Wing, material: IPMC, n_modes: int = DEFAULT_N_MODES):
    """Natural frequencies of the uncoupled cantilever [Hz] (storage modulus ``Y``).

    ``f_n = lambda_n^2 / (2 pi L_f^2) sqrt(Y h^2 / (12 rho))`` (model.md sec. 1).

    Parameters
    ----------
    wing : Wing
        Geometry.
    material : IPMC
        Material.
    n_modes : int
        Number of modes, >= 1.

    Returns
    -------
    numpy.ndarray
        Shape ``broadcast(wing, material) + (n_modes,)``, last axis = mode.
    """
    n_modes, inputs, _, _ = _validated(wing, material, n_modes)
    lam = cantilever_modes(n_modes).eigenvalues
    length = inputs["Wing.length"][..., None]
    speed = np.sqrt(
        inputs["IPMC.youngs_modulus"]
        * inputs["Wing.thickness"] ** 2
        / (12.0 * inputs["IPMC.density"])
    )[..., None]
    return lam**2 / (2.0 * np.pi * length**2) * speed


def frequency_response(
    wing: Wing,
    material: IPMC,
    frequency,
    voltage=1.0,
    n_modes: int = DEFAULT_N_MODES,
    *,
    static_correction: bool = True,
    coupling: bool = True,
) -> FrequencyResponse:
    """Free response of the electromechanical IPMC cantilever to a harmonic voltage.

    Parameters
    ----------
    wing : Wing
        Geometry (array fields broadcast).
    material : IPMC
        Material (array fields broadcast).
    frequency : float or array_like
        Frequency ``f`` [Hz], finite and > 0.
    voltage : float or array_like
        Voltage amplitude ``v`` [V], finite.
    n_modes : int
        Number of assumed modes, >= 1 (default 6; use at least 4).
    static_correction : bool
        Add the residual static flexibility of the truncated modes (default, model.md sec. 1);
        False gives the seed's plain modal sum.
    coupling : bool
        Two-way electromechanical coupling (default, seed eq. 26). False drops ``Psi^T A``
        from the electrical equation: the beam feels ``M_v`` and ``q = C v``.

    Returns
    -------
    FrequencyResponse
        Arrays of shape ``broadcast(wing, material, frequency, voltage)``.
    """
    n_modes, inputs, checked, _ = _validated(
        wing, material, n_modes, frequency=frequency, voltage=voltage
    )
    f, v = checked["frequency"], checked["voltage"]
    outputs = _run(
        _free_kernel,
        [*inputs.values(), f, v],
        6,
        n_modes=n_modes,
        static_correction=bool(static_correction),
        coupling=bool(coupling),
    )
    for arr in outputs:
        arr.setflags(write=False)
    w, theta, q, i, moment, omega2 = outputs
    return FrequencyResponse(
        frequency=readonly(f),
        voltage=readonly(v),
        tip_deflection=w,
        tip_slope=theta,
        charge=q,
        current=i,
        actuation_moment=moment,
        wing=wing,
        material=material,
        n_modes=n_modes,
        static_correction=bool(static_correction),
        coupling=bool(coupling),
        frequency_parameter=omega2,
    )


def _peak_frequency(inputs, f1, n_modes, static_correction, coupling, rtol):
    """Vectorized bounded search of the first-mode peak of |W(f)| at unit voltage."""
    options = dict(n_modes=n_modes, static_correction=static_correction, coupling=coupling)
    values = list(inputs.values())

    def magnitude(ratio, expand=False):
        fields_ = [a[..., None] for a in values] if expand else values
        freq = (f1[..., None] if expand else f1) * ratio
        return np.abs(_run(_free_kernel, [*fields_, freq, 1.0], 6, **options)[0])

    lo, hi = SEARCH_BRACKET
    grid = np.linspace(lo, hi, _GRID_POINTS)
    mag = magnitude(grid, expand=True)  # (..., K)
    inner = (mag[..., 1:-1] >= mag[..., :-2]) & (mag[..., 1:-1] >= mag[..., 2:])
    found = inner.any(axis=-1)
    masked = np.where(inner, mag[..., 1:-1], -np.inf)
    k = np.where(found, np.argmax(masked, axis=-1) + 1, np.argmax(mag, axis=-1))
    k = np.clip(k, 1, _GRID_POINTS - 2)
    a = grid[k - 1]
    b = grid[k + 1]
    # golden-section search for the maximum on [a, b] (ratios f / f1)
    c = b - _GOLDEN * (b - a)
    d = a + _GOLDEN * (b - a)
    fc, fd = magnitude(c), magnitude(d)
    n_iter = math.ceil(math.log(rtol / (2.0 * (grid[1] - grid[0]))) / math.log(_GOLDEN))
    for _ in range(max(n_iter, 0)):
        left = fc > fd  # the maximum lies in [a, d]
        a = np.where(left, a, c)
        b = np.where(left, d, b)
        c_new = np.where(left, b - _GOLDEN * (b - a), d)
        d_new = np.where(left, c, a + _GOLDEN * (b - a))
        probe = np.where(left, c_new, d_new)
        fp = magnitude(probe)
        fc, fd = np.where(left, fp, fd), np.where(left, fc, fp)
        c, d = c_new, d_new
    ratio = np.where(fc > fd, c, d)
    edge = (ratio <= lo * (1.0 + rtol)) | (ratio >= hi * (1.0 - rtol))
    return f1 * ratio, found & ~edge


def operating_point(
    wing: Wing,
    material: IPMC,
    voltage=1.0,
    n_modes: int = DEFAULT_N_MODES,
    *,
    static_correction: bool = True,
    coupling: bool = True,
    rtol: float = 1e-8,
) -> OperatingPoint:
    """First-mode resonance: the peak of ``|W(f)|`` near ``f_1`` (model.md sec. 1).

    A bounded local search on all points at once: ``|W|`` on a grid of ratios ``f / f_1`` over
    :data:`SEARCH_BRACKET` picks the highest interior local maximum, then a golden-section
    search narrows it to ``rtol`` (relative to ``f_1``). The response is linear in the
    voltage, so the search runs once at 1 V on the broadcast shape of wing and material.

    Parameters
    ----------
    wing, material : Wing, IPMC
        Model inputs (array fields broadcast).
    voltage : float or array_like
        Voltage amplitude ``v`` [V], finite; broadcasts with wing and material.
    n_modes : int
        Number of assumed modes, >= 1.
    static_correction, coupling : bool
        As in :func:`frequency_response`.
    rtol : float
        Width of the final golden-section bracket relative to ``f_1`` [-], in [1e-12, 1e-3].

    Returns
    -------
    OperatingPoint
    """
    n_modes, inputs, checked, shape = _validated(wing, material, n_modes, voltage=voltage)
    rtol = float(_checks.check_in_range("rtol", rtol, 1e-12, 1e-3))
    f1 = natural_frequencies(wing, material, 1)[..., 0]
    f_peak, found = _peak_frequency(
        inputs, f1, n_modes, bool(static_correction), bool(coupling), rtol
    )
    response = frequency_response(
        wing,
        material,
        f_peak,
        checked["voltage"],
        n_modes,
        static_correction=static_correction,
        coupling=coupling,
    )
    amplitude = np.abs(response.tip_deflection)
    length = np.asarray(wing.length)
    return OperatingPoint(
        frequency=np.broadcast_to(f_peak, shape),
        tip_deflection=amplitude,
        flapping_angle=np.arctan(amplitude / length),
        tip_slope_angle=np.arctan(np.abs(response.tip_slope)),
        peak_found=np.broadcast_to(found, shape),
        response=response,
    )


def blocked_force(
    wing: Wing,
    material: IPMC,
    frequency=None,
    voltage=1.0,
    n_modes: int = DEFAULT_N_MODES,
    *,
    static_correction: bool = True,
    coupling: bool = True,
):
    """Blocked tip force [N], complex: the force on a rigid support that holds ``W = 0``.

    Static (``frequency=None``): the ``f -> 0`` limit of the model,
    ``3 d(0) c11 b h v / (4 L_f)`` divided by the coupling factor
    ``1 - 3 d(0)^2 c11 L_f / (4 eps33 L_t)`` (model.md sec. 1 closed form; real when the
    loss factor is 0). With a frequency, the same balance with the modal tip-force compliance
    ``H_WW``: ``F = G_W M_eff / H_WW``.

    Parameters
    ----------
    wing, material : Wing, IPMC
        Model inputs (array fields broadcast).
    frequency : None, float or array_like
        None for the static value, else ``f`` [Hz], finite and > 0.
    voltage : float or array_like
        Voltage amplitude ``v`` [V], finite.
    n_modes : int
        Number of assumed modes, >= 1 (the static value does not depend on it with the
        static correction).
    static_correction, coupling : bool
        As in :func:`frequency_response`.

    Returns
    -------
    numpy.ndarray
        Complex force amplitude, positive in the direction of the free deflection.
    """
    arrays = (
        {"voltage": voltage} if frequency is None else {"frequency": frequency, "voltage": voltage}
    )
    n_modes, inputs, checked, _ = _validated(wing, material, n_modes, **arrays)
    f = checked.get("frequency", np.zeros(()))
    (force,) = _run(
        _blocked_kernel,
        [*inputs.values(), f, checked["voltage"]],
        1,
        n_modes=n_modes,
        static_correction=bool(static_correction),
        coupling=bool(coupling),
    )
    return force


def wing_mass(wing: Wing, material: IPMC):
    """Wing mass ``rho b h L_t`` [kg] (model.md sec. 3), over the electroded total length."""
    _check_model(wing, material)
    return (
        np.asarray(material.density)
        * np.asarray(wing.width)
        * np.asarray(wing.thickness)
        * wing.total_length
    )


def capacitance(wing: Wing, material: IPMC):
    """Electrode capacitance ``C = eps33 b L_t / h`` [F] (inverse of seed's ``C^-1``)."""
    _check_model(wing, material)
    return (
        np.asarray(material.permittivity)
        * np.asarray(wing.width)
        * wing.total_length
        / np.asarray(wing.thickness)
    )
