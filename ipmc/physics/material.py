"""IPMC material laws: frequency-dependent strain coefficient, complex modulus, permittivity.

The model is section 1 of ``docs/model.md``:

- strain coefficient [seed eq. 42, scaled]: ``d(s) = k_d * d_raw(s)`` with
  ``d_raw(s) = -216 (s + 15) / ((s + 0.6)(s + 14)(s + 11000))``, ``s = j 2 pi f`` in rad/s;
  read literally in m/V the seed's ``d_raw`` gives metre-scale deflections, so the project
  scales it by ``k_d`` (``strain_scale``, default 1e-5: DC ``|d|`` = 3.5e-7 m/V);
- modulus [lit, choice]: ``c11 = Y (1 + j eta)`` (hysteretic loss factor ``eta``);
- permittivity [lit, choice]: ``eps33`` real;
- coupling [lit]: ``h13 = d c11 / eps33``.

Every field of :class:`IPMC` may be a numpy array; fields broadcast with each other and with
the frequency.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ipmc.physics import checks as _checks

SEED_STRAIN_GAIN = -216.0
"""Gain of the seed's strain-coefficient transfer function [m/V * rad/s] (seed eq. 42)."""

SEED_STRAIN_ZERO = 15.0
"""Zero of the seed's strain-coefficient transfer function [rad/s] (seed eq. 42)."""

SEED_STRAIN_POLES = (0.6, 14.0, 11000.0)
"""Poles of the seed's strain-coefficient transfer function [rad/s] (seed eq. 42)."""


def seed_strain_transfer(omega):
    """The seed's unscaled strain coefficient ``d_raw(j omega)`` (seed eq. 42).

    Parameters
    ----------
    omega : array_like
        Angular frequency [rad/s], >= 0 (not validated: internal helper).

    Returns
    -------
    numpy.ndarray
        Complex ``d_raw`` [m/V as printed in the seed; the model multiplies it by
        ``IPMC.strain_scale``].
    """
    s = 1j * np.asarray(omega, dtype=float)
    p1, p2, p3 = SEED_STRAIN_POLES
    # seed eq. 42: d(s) = -216 (s+15) / ((s+0.6)(s+14)(s+11000))
    return SEED_STRAIN_GAIN * (s + SEED_STRAIN_ZERO) / ((s + p1) * (s + p2) * (s + p3))


def seed_strain_dc():
    """The seed's unscaled DC strain coefficient ``d_raw(0)`` (seed eq. 42) [m/V, unscaled]."""
    p1, p2, p3 = SEED_STRAIN_POLES
    return SEED_STRAIN_GAIN * SEED_STRAIN_ZERO / (p1 * p2 * p3)


@dataclass(frozen=True)
class IPMC:
    """Material of an ionic polymer metal composite (IPMC) actuator.

    Every field may be a scalar or a numpy array; the arrays broadcast with each other (and
    with the wing's fields, the frequency and the voltage in :mod:`ipmc.physics.structure`). Scalars
    are stored as ``float``, arrays as read-only float arrays (copies of the input).

    Parameters
    ----------
    density : float or array_like
        Mass density ``rho`` [kg/m^3], > 0. Default 2000 [seed, sec. 4].
    youngs_modulus : float or array_like
        Storage modulus ``Y`` [Pa], > 0. Default 4.546e8, which puts the seed's
        38 x 3 x 0.3 mm validation beam at its reported 16 Hz resonance [choice].
    loss_factor : float or array_like
        Hysteretic loss factor ``eta`` [-], >= 0; ``c11 = Y (1 + j eta)``. Default 0.045
        [choice].
    strain_scale : float or array_like
        Scale ``k_d`` [-] applied to the seed's strain coefficient (seed eq. 42), > 0.
        Default 1e-5 (DC ``|d|`` = 3.5e-7 m/V, a typical IPMC value) [choice].
    permittivity : float or array_like
        Dielectric permittivity ``eps33`` [F/m], > 0. Default 3e-2 [choice].
    """

    density: float | np.ndarray = 2000.0
    youngs_modulus: float | np.ndarray = 4.546e8
    loss_factor: float | np.ndarray = 0.045
    strain_scale: float | np.ndarray = 1e-5
    permittivity: float | np.ndarray = 3e-2

    def __post_init__(self):
        checks = {
            "density": (_checks.check_positive, "kg/m^3"),
            "youngs_modulus": (_checks.check_positive, "Pa"),
            "loss_factor": (_checks.check_nonnegative, ""),
            "strain_scale": (_checks.check_positive, ""),
            "permittivity": (_checks.check_positive, "F/m"),
        }
        for name, (check, unit) in checks.items():
            value = check(f"IPMC.{name}", getattr(self, name), unit)
            object.__setattr__(self, name, _checks.frozen_value(value))
        _checks.check_broadcastable(
            {f"IPMC.{f.name}": np.shape(getattr(self, f.name)) for f in fields(self)}
        )

    @property
    def shape(self) -> tuple[int, ...]:
        """Broadcast shape of the fields."""
        return np.broadcast_shapes(*(np.shape(getattr(self, f.name)) for f in fields(self)))

    @property
    def complex_modulus(self):
        """Complex modulus ``c11 = Y (1 + j eta)`` [Pa] (model.md sec. 1)."""
        return np.asarray(self.youngs_modulus) * (1.0 + 1j * np.asarray(self.loss_factor))

    @property
    def static_strain_coefficient(self):
        """DC strain coefficient ``d(0) = k_d d_raw(0)`` [m/V] (real, negative for k_d > 0)."""
        return np.asarray(self.strain_scale) * seed_strain_dc()

    def strain_coefficient(self, frequency):
        """Complex strain coefficient ``d(j 2 pi f)`` [m/V] (seed eq. 42 times ``strain_scale``).

        Parameters
        ----------
        frequency : float or array_like
            Frequency ``f`` [Hz], finite and >= 0 (0 gives the DC value); broadcasts with the
            fields.

        Returns
        -------
        numpy.ndarray
            Complex ``d`` [m/V], shape ``broadcast(strain_scale, frequency)``.
        """
        f = _checks.check_nonnegative("frequency", frequency, "Hz")
        return np.asarray(self.strain_scale) * seed_strain_transfer(2.0 * np.pi * f)

    def coupling_coefficient(self, frequency):
        """Complex electromechanical coupling ``h13 = d c11 / eps33`` [V/m] (model.md sec. 1).

        Parameters
        ----------
        frequency : float or array_like
            Frequency ``f`` [Hz], finite and >= 0.
        """
        return self.strain_coefficient(frequency) * self.complex_modulus / self.permittivity
