"""The fast large-amplitude model in air: the elastica's backbone on the coupled beam.

``docs/model.md`` sec. 9.8. A single-mode (backbone) reduction [choice]: the wing in air is the
coupled beam of :mod:`ipmc.physics.aeroelastic` (the Ritz basis, the strip impedance ``Z`` and
the describing function of the strip loads' remainder, the electrical feedback), whose first
mode's dynamic stiffness takes the amplitude dependence that the in-vacuo elastica
(:mod:`ipmc.physics.nonlinear`) measures on its backbone:

    Y I lambda_1^4 (1 + j eta)  ->  Y I lambda_1^4 (beta(a) + j eta zeta(a))
    beta(a) = Omega_b(a)^2 / Omega_b(a_0)^2                the hardening of the first mode
    zeta(a) = (kappa_b(a) / a) / (kappa_b(a_0) / a_0)      the quadrature drive per amplitude

with ``a = |W_1| / L_f`` the first harmonic of the tip deflection, ``Omega_b`` and ``kappa_b``
the backbone frequency and drive of :func:`ipmc.physics.nonlinear.response_table` and ``a_0 =
1e-3`` its first amplitude (linear there to 1e-6). It is applied as the beam of modulus
``beta Y`` and loss factor ``eta zeta / beta`` driven at the voltage that keeps the actuation
``|M_act L / EI|`` of the unhardened beam (the coupled balance is phase invariant): exactly the
first mode above, and the other shapes, quasi-static at the first resonance, stiffened by
``beta`` too (at most 4.4 % at the table's end, on a background of order ``eta`` of the tip
response). The electrical feedback ``e Theta`` is unchanged by it (``e`` scales with ``c11``,
the receptance with ``1 / c11``).

Operating point: the coupled first mode's phase resonance at its amplitude
(:func:`ipmc.physics.aeroelastic.coupled_operating_point`, model.md sec. 3.8.4, with ``f_1
sqrt(beta)``); in vacuo it is the elastica's backbone. The amplitude is the fixed point ``a =
|W_1(a)| / L_f`` by the secant method (the plain step where the secant is undefined), each
point stopping where its relative change falls below the tolerance (a point's result depends
on itself alone). The reported tip deflection is half the peak-to-peak ``z_tip``: the first
harmonic times the backbone's ratio of the two (the third harmonic enters), and the flapping
angle is ``atan(|W| / L_f)`` (model.md sec. 1.10).

Limits: at small amplitude (``beta, zeta -> 1``) the model is the coupled model itself; as the
air density vanishes it is the elastica at its phase resonance (its backbone).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ipmc.physics import checks as _checks
from ipmc.physics.aero import _NUMERIC_FIELDS, AeroParams, _replace_unchecked
from ipmc.physics.aeroelastic import BalanceSettings, coupled_operating_point
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.modes import DEFAULT_N_MODES
from ipmc.physics.nonlinear import AMPLITUDES, resonance, response_table
from ipmc.physics.structure import wing_mass
from ipmc.physics.units import STANDARD_GRAVITY
from ipmc.physics.wing import _cycle_means

__all__ = [
    "Backbone",
    "LargeAmplitudeResponse",
    "air_resonance",
    "duffing_backbone",
    "elastica_backbone",
    "large_amplitude_performance",
]

_WING_FIELDS = ("length", "clamp_length", "width", "thickness")
_MATERIAL_FIELDS = ("density", "youngs_modulus", "loss_factor", "strain_scale", "permittivity")


@dataclass(frozen=True)
class Backbone:
    """Amplitude dependence of the first mode (module docstring), on increasing amplitudes.

    Attributes
    ----------
    amplitudes : numpy.ndarray
        ``a = |W_1| / L_f`` [-], increasing, the first the linear limit.
    stiffness_ratio : numpy.ndarray
        ``beta(a)`` [-], 1 at the first amplitude.
    damping_ratio : numpy.ndarray
        ``zeta(a)`` [-], 1 at the first amplitude.
    deflection_ratio : numpy.ndarray
        Half the peak-to-peak tip deflection over its first harmonic [-].
    """

    amplitudes: np.ndarray
    stiffness_ratio: np.ndarray
    damping_ratio: np.ndarray
    deflection_ratio: np.ndarray

    def at(self, a):
        """``(beta, zeta, deflection ratio)`` at amplitudes ``a``: interpolated linearly in
        ``a^2`` (the ratios are even in the amplitude), 1 below the first amplitude."""
        x = np.asarray(a, dtype=float) ** 2
        grid = self.amplitudes**2
        return tuple(
            np.interp(x, grid, values, left=1.0)
            for values in (self.stiffness_ratio, self.damping_ratio, self.deflection_ratio)
        )

    @property
    def largest(self) -> float:
        """The largest tabulated amplitude [-]: beyond it the point is out of range."""
        return float(self.amplitudes[-1])


def elastica_backbone(loss_factor: float) -> Backbone:
    """The backbone of the elastica's table for one loss factor ``eta`` [-] in [1e-4, 0.5]."""
    table = response_table(float(loss_factor))
    c = table.detunings.size // 2
    a = table.amplitudes
    omega, drive = table.omega[:, c], table.drive[:, c]
    return Backbone(
        amplitudes=a,
        stiffness_ratio=(omega / omega[0]) ** 2,
        damping_ratio=(drive / a) / (drive[0] / a[0]),
        deflection_ratio=table.tip_deflection[:, c] / a,
    )


def duffing_backbone(cubic: float, largest: float = float(AMPLITUDES[-1])) -> Backbone:
    """A Duffing oscillator's backbone ``beta = 1 + (3/4) c a^2`` (``c`` = ``cubic`` [-],
    the cubic stiffness over the linear one per ``L_f^2``), constant damping and a pure first
    harmonic: the closed-form reference of the reduction (tests)."""
    cubic = float(_checks.check_finite("cubic", cubic, ""))
    a = np.linspace(0.0, float(largest), 4001)
    a[0] = 1e-3 * a[1]
    one = np.ones_like(a)
    return Backbone(a, 1.0 + 0.75 * cubic * a * a, one, one)


@dataclass(frozen=True)
class LargeAmplitudeResponse:
    """The in-air large-amplitude resonance per point (arrays of the broadcast shape).

    Attributes
    ----------
    frequency : numpy.ndarray
        Operating frequency [Hz]: the coupled first mode's phase resonance at its amplitude.
    tip_deflection : numpy.ndarray
        Half the peak-to-peak tip deflection ``|W|`` [m].
    flapping_angle : numpy.ndarray
        ``atan(|W| / L_f)`` [rad].
    first_harmonic : numpy.ndarray
        ``|W_1|`` [m], the tip deflection's first harmonic.
    stiffness_ratio, damping_ratio : numpy.ndarray
        ``beta(a)``, ``zeta(a)`` at the solution [-].
    in_range : numpy.ndarray
        False where the amplitude exceeds the backbone's table (outputs NaN).
    converged : numpy.ndarray
        The fixed point's relative change fell below the tolerance (outputs NaN otherwise).
    iterations : numpy.ndarray
        Fixed-point iterations of the point.
    change : numpy.ndarray
        The last relative change of the amplitude [-].
    """

    frequency: np.ndarray
    tip_deflection: np.ndarray
    flapping_angle: np.ndarray
    first_harmonic: np.ndarray
    stiffness_ratio: np.ndarray
    damping_ratio: np.ndarray
    in_range: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    change: np.ndarray = field(repr=False)


LOSS_GRID = tuple(0.045 * 2.0 ** np.arange(-5, 4))
"""Loss factors whose elastica backbones are tabulated [-] (one ``response_table`` each, built
when a point needs it): the nominal 0.045 and factors of 2 about it. A point's ratios are
interpolated linearly in ``log eta`` between the two about its loss factor (the end table
beyond the grid) [choice]: between 0.02 and 0.09 they change by at most 4e-3 (``zeta`` at ``a =
0.9``), smoothly (``benchmarks/large_air_checks.py``, ``docs/model.md`` sec. 9.8)."""


def _ratios(eta, backbone):
    """``ratios(a, points) -> (beta, zeta, deflection ratio)`` for the points' loss factors
    ``eta`` (flat), and each point's largest tabulated amplitude."""
    if backbone is not None:

        def given(a, points):
            return backbone.at(a)

        return given, np.full(eta.shape, backbone.largest)
    log_grid = np.log(LOSS_GRID)
    x = np.clip(np.log(eta), log_grid[0], log_grid[-1])
    k = np.clip(np.searchsorted(log_grid, x, side="right") - 1, 0, len(LOSS_GRID) - 2)
    w = (x - log_grid[k]) / (log_grid[k + 1] - log_grid[k])
    pairs = np.unique(k)
    tables = {}
    for j in pairs:
        for i in (j, j + 1):
            if i == j + 1 and not np.any((k == j) & (w > 0.0)):
                continue  # the upper table is not needed (w = 0 on the grid: the nominal)
            tables.setdefault(int(i), elastica_backbone(LOSS_GRID[i]))
    largest = np.full(eta.shape, min(b.largest for b in tables.values()))

    def interpolated(a, points):
        out = [np.zeros(points.size) for _ in range(3)]
        kp, wp = k[points], w[points]
        for j in pairs:
            sel = kp == j
            if not sel.any():
                continue
            lo = tables[int(j)].at(a[sel])
            hi = tables[int(j) + 1].at(a[sel]) if int(j) + 1 in tables else lo
            for arr, r0, r1 in zip(out, lo, hi, strict=True):
                arr[sel] = (1.0 - wp[sel]) * r0 + wp[sel] * r1
        return out

    return interpolated, largest


def _flat(value, shape):
    return np.ascontiguousarray(np.broadcast_to(value, shape), dtype=float).reshape(-1)


def _sub(aero, index):
    """``aero`` with its per-point fields (flat) restricted to ``index``."""
    arrays = {n: getattr(aero, n)[index] for n in _NUMERIC_FIELDS if np.ndim(getattr(aero, n))}
    return _replace_unchecked(aero, arrays) if arrays else aero


def air_resonance(
    wing: Wing,
    material: IPMC,
    *,
    speed,
    pitch,
    voltage=1.0,
    aero: AeroParams = AeroParams(),  # noqa: B008 -- frozen, immutable default
    n_modes: int = DEFAULT_N_MODES,
    static_correction: bool = True,
    coupling: bool = True,
    nonlinear: bool = True,
    settings: BalanceSettings = BalanceSettings(),  # noqa: B008 -- frozen, immutable default
    backbone: Backbone | None = None,
    start=None,
    start_share=None,
    tolerance: float = 1e-8,
    max_iterations: int = 20,
) -> LargeAmplitudeResponse:
    """The in-air large-amplitude first-mode resonance at a voltage (module docstring).

    Parameters
    ----------
    wing, material : Wing, IPMC
        Model inputs (array fields broadcast).
    speed : array_like
        Flight speed [m/s], > 0.
    pitch : array_like
        Pitch of the wing (no torsion) [rad], finite.
    voltage : array_like
        Voltage amplitude [V], finite.
    aero : AeroParams
        Aerodynamic parameters (array fields broadcast).
    n_modes, static_correction, coupling, nonlinear, settings
        The coupled beam's Ritz basis, electrical feedback, the balance of the aerodynamic
        remainder and its settings (as :func:`ipmc.physics.aeroelastic.coupled_response`).
    backbone : Backbone, optional
        The first mode's amplitude dependence; default the elastica's of each point's loss
        factor (:func:`elastica_backbone` on :data:`LOSS_GRID`, interpolated).
    start : array_like, optional
        The coupled model's tip deflection ``|W|`` [m] at these inputs, > 0, when the caller
        has it (:func:`ipmc.physics.wing.performance`'s ``tip_deflection``): the map's value at
        zero amplitude, which saves one coupled solve; computed otherwise.
    start_share : array_like, optional
        With ``start``: that solve's ``power_structural / power_actuator`` [-] (the material's
        share of the damping, for the first iterate; 1 when not given).
    tolerance : float
        Relative change ``|g(x) - x| / x`` of the amplitude at which a point has converged, in
        [1e-14, 1e-3]; the secant converges superlinearly, so the value reported, ``g(x)``,
        is closer than that to the fixed point.
    max_iterations : int
        Fixed-point iterations a point may take, >= 1.
    """
    tolerance = float(_checks.check_in_range("tolerance", tolerance, 1e-14, 1e-3))
    max_iterations = _checks.check_int_at_least("max_iterations", max_iterations, 1)
    options = {
        "n_modes": _checks.check_int_at_least("n_modes", n_modes, 1),
        "static_correction": static_correction,
        "coupling": coupling,
        "nonlinear": nonlinear,
        "settings": settings,
    }
    problem, shape = _problem(wing, material, speed, pitch, voltage, aero, backbone, options)
    fields, largest, ratios = problem.fields, problem.largest, problem.ratios
    n, length = largest.size, fields["length"]
    everyone = np.arange(n)
    if start is None:  # the coupled model (beta = zeta = 1): the map's value at 0
        a, f, found, share = _step(problem, np.zeros(n), everyone)
    else:
        a = _flat(_checks.check_positive("start", start, "m"), shape) / length
        share = _flat(1.0 if start_share is None else start_share, shape)
        f, found = np.full(n, np.nan), np.ones(n, dtype=bool)
    state = _secant(problem, a, f, found, share, tolerance, max_iterations)
    a, f = state["a"], state["f"]
    good = state["converged"] & state["in_range"]
    beta, zeta, ratio = ratios(a, everyone)
    tip = np.where(good, a * ratio * length, np.nan)
    nan = np.where(good, 1.0, np.nan)

    def out(x):
        return np.asarray(x).reshape(shape)

    return LargeAmplitudeResponse(
        frequency=out(f * nan),
        tip_deflection=out(tip),
        flapping_angle=out(np.arctan(tip / length)),
        first_harmonic=out(a * length * nan),
        stiffness_ratio=out(beta * nan),
        damping_ratio=out(zeta * nan),
        in_range=out(state["in_range"]),
        converged=out(state["converged"]),
        iterations=out(state["iterations"]),
        change=out(state["change"]),
    )


@dataclass(frozen=True)
class _Problem:
    """The flat per-point inputs of :func:`air_resonance` and the coupled solve's options."""

    fields: dict
    aero: AeroParams
    ratios: object  # (a, points) -> (beta, zeta, deflection ratio)
    largest: np.ndarray
    options: dict


def _problem(wing, material, speed, pitch, voltage, aero, backbone, options):
    """The checked inputs of :func:`air_resonance` as a :class:`_Problem` and their shape."""
    if not isinstance(wing, Wing):
        raise TypeError(f"wing must be an ipmc.physics.geometry.Wing, got {type(wing).__name__}")
    if not isinstance(material, IPMC):
        raise TypeError(f"material must be an ipmc.physics.material.IPMC, got {type(material)}")
    if not isinstance(aero, AeroParams):
        raise TypeError(f"aero must be an ipmc.physics.aero.AeroParams, got {aero!r}")
    if backbone is not None and not isinstance(backbone, Backbone):
        raise TypeError(f"backbone must be a nonlinear_air.Backbone, got {backbone!r}")
    speed = _checks.check_positive("speed", speed, "m/s")
    pitch = _checks.check_finite("pitch", pitch, "rad")
    voltage = _checks.check_finite("voltage", voltage, "V")
    shape = _checks.check_broadcastable(
        {
            "wing": wing.shape,
            "material": material.shape,
            "speed": speed.shape,
            "pitch": pitch.shape,
            "voltage": voltage.shape,
            "aero": aero.shape,
        }
    )
    fields = {name: _flat(getattr(wing, name), shape) for name in _WING_FIELDS}
    fields.update({name: _flat(getattr(material, name), shape) for name in _MATERIAL_FIELDS})
    fields["speed"], fields["pitch"] = _flat(speed, shape), _flat(pitch, shape)
    fields["voltage"] = _flat(voltage, shape)
    aero_flat = {
        n: _flat(getattr(aero, n), shape) for n in _NUMERIC_FIELDS if np.ndim(getattr(aero, n))
    }
    ratios, largest = _ratios(fields["loss_factor"], backbone)
    problem = _Problem(
        fields=fields,
        aero=_replace_unchecked(aero, aero_flat) if aero_flat else aero,
        ratios=ratios,
        largest=largest,
        options=options,
    )
    return problem, shape


def _step(problem: _Problem, x, points):
    """The map ``x -> g(x) = |W_1| / L_f`` of ``points``: the coupled operating point of the
    beam whose first mode carries ``beta(x)``, ``zeta(x)`` (module docstring). Returns
    ``(g, frequency, ok, structural share of the damping)``."""
    fields = problem.fields
    beta, zeta, _ = problem.ratios(x, points)
    eta = fields["loss_factor"][points]
    hardened = {name: fields[name][points] for name in _MATERIAL_FIELDS}
    hardened["youngs_modulus"] = hardened["youngs_modulus"] * beta
    hardened["loss_factor"] = eta * zeta / beta
    # m_act = M_act L / EI is the same for Y and beta Y (M_act scales with c11): the voltage
    # keeps |m_act| of the unhardened beam (the balance is phase invariant)
    scale = np.abs(1.0 + 1j * eta) / (beta * np.abs(1.0 + 1j * hardened["loss_factor"]))
    response, found = coupled_operating_point(
        Wing(**{name: fields[name][points] for name in _WING_FIELDS}),
        IPMC(**hardened),
        speed=fields["speed"][points],
        pitch=fields["pitch"][points],
        voltage=fields["voltage"][points] * scale,
        aero=_sub(problem.aero, points),
        **problem.options,
    )
    ok = np.array(found & response.converged, dtype=bool)
    tip = np.abs(response.tip_deflection) / fields["length"][points]
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.asarray(response.power_structural / response.power_actuator)
    return tip, np.array(response.frequency, dtype=float), ok, share


def _secant(problem: _Problem, a, f, found, share, tolerance, max_iterations) -> dict:
    """The fixed point ``x = g(x)`` of every point from ``a = g(0)`` (module docstring);
    each point stops where its relative change is at most ``tolerance``."""
    n, largest = a.size, problem.largest
    # first iterate: the material's share of the damping grows by zeta, the air's not
    # (a ~ 1 / (share zeta + 1 - share) at the phase resonance; a few table look-ups)
    share = np.clip(np.nan_to_num(share, nan=1.0), 0.0, 1.0)
    x = a.copy()
    for _ in range(4):
        x = a / (1.0 + share * (problem.ratios(np.minimum(x, largest), np.arange(n))[1] - 1.0))
    x = np.minimum(x, largest)  # the iterate; a = g(x), the map's value (the reported state)
    x_prev, r_prev = np.zeros(n), a.copy()  # r(0) = g(0) - 0: the secant's first point
    state = {
        "a": a.copy(),
        "f": f.copy(),
        "converged": np.zeros(n, dtype=bool),
        "in_range": np.ones(n, dtype=bool),
        "change": np.full(n, np.inf),
        "iterations": np.zeros(n, dtype=np.int64),
    }
    active = found.copy()
    for _ in range(max_iterations):
        points = np.flatnonzero(active)
        if points.size == 0:
            break
        xp = x[points]
        new, f_new, ok, _ = _step(problem, xp, points)
        residual = new - xp
        rel = np.abs(residual) / xp
        state["iterations"][points] += 1
        state["change"][points] = rel
        state["a"][points], state["f"][points] = new, f_new
        out = (new > largest[points]) & (xp >= largest[points])  # beyond even at the end
        state["in_range"][points[out]] = False
        state["converged"][points] = (rel <= tolerance) & ok & ~out
        active[points[(rel <= tolerance) | out | ~ok]] = False
        # secant on r(x) = g(x) - x (the plain step where it is undefined or not contracting)
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = (residual - r_prev[points]) / (xp - x_prev[points])
            secant = xp - residual / slope
        use = np.isfinite(secant) & (slope < -0.1) & (secant > 0.0)
        x_prev[points], r_prev[points] = xp, residual
        x[points] = np.minimum(np.where(use, secant, new), largest[points])
    return state


def large_amplitude_performance(
    wing: Wing,
    material: IPMC,
    *,
    pitch,
    speed,
    voltage=1.0,
    aero: AeroParams = AeroParams(),  # noqa: B008 -- frozen, immutable default
    n_phase: int = 180,
    n_modes: int = DEFAULT_N_MODES,
    settings: BalanceSettings = BalanceSettings(),  # noqa: B008 -- frozen, immutable default
    start=None,
    start_share=None,
    coupling: str = "aeroelastic",
) -> dict[str, np.ndarray]:
    """Cycle means of the wing on its large-amplitude motion (section75 kinematics).

    The motion (its frequency and flapping angle) drives the seed's representative-section
    strip theory exactly as :func:`ipmc.physics.wing.performance` does with
    ``method="section75"`` (rigid flapping at the flapping angle, the 3/4-span section). The
    motion is, as ``performance``'s ``coupling`` says, the in-air one of :func:`air_resonance`
    (``"aeroelastic"``; ``settings``, ``start``, ``start_share`` go to it) or the in-vacuo
    elastica's amplitude peak, :func:`ipmc.physics.nonlinear.resonance` (``"none"``, the
    seed's one-way procedure, where the air does not act on the beam).
    Returns a dict: ``frequency``, ``tip_deflection``, ``flapping_angle``, ``lift``,
    ``thrust``, ``power``, ``attached_fraction``, ``wing_mass``, ``net_lift_pair`` (SI, per
    wing but the pair's net lift), ``converged`` (bool: in range and converged) and
    ``iterations``; NaN outputs where not converged.
    """
    _checks.check_choice("coupling", coupling, {"aeroelastic", "none"})
    n_phase = _checks.check_int_at_least("n_phase", n_phase, 16)
    if coupling == "none":
        vacuo = resonance(wing, material, voltage)
        shape = np.broadcast_shapes(
            vacuo.frequency.shape, np.shape(pitch), np.shape(speed), aero.shape
        )
        motion = {
            "frequency": vacuo.frequency,
            "tip_deflection": vacuo.tip_deflection,
            "flapping_angle": vacuo.flapping_angle,
            "converged": vacuo.in_range,
            "iterations": np.zeros(vacuo.frequency.shape, dtype=np.int64),
        }
    else:
        air = air_resonance(
            wing,
            material,
            speed=speed,
            pitch=pitch,
            voltage=voltage,
            aero=aero,
            n_modes=n_modes,
            settings=settings,
            start=start,
            start_share=start_share,
        )
        shape = air.frequency.shape
        motion = {
            "frequency": air.frequency,
            "tip_deflection": air.tip_deflection,
            "flapping_angle": air.flapping_angle,
            "converged": air.converged & air.in_range,
            "iterations": air.iterations,
        }
    motion = {k: np.broadcast_to(v, shape) for k, v in motion.items()}
    ok = motion["converged"]
    length = np.broadcast_to(wing.length, shape)
    response = {
        "flat": {
            "frequency": np.where(ok, motion["frequency"], 1.0).reshape(-1),
            "length": np.ascontiguousarray(length, dtype=float).reshape(-1),
            "chord": _flat(wing.width, shape),
            "tip_deflection": np.where(ok, motion["tip_deflection"], 0.0).reshape(-1),
        }
    }
    pitch_b = np.broadcast_to(pitch, shape)
    speed_b = np.broadcast_to(speed, shape)
    lift, thrust, power, attached = _cycle_means(
        response, shape, shape, pitch_b, speed_b, np.ones(shape), aero, "section75", n_phase, 0
    )
    nan = np.where(ok, 1.0, np.nan)
    mass = np.broadcast_to(wing_mass(wing, material), shape)
    return {
        "frequency": motion["frequency"] * nan,
        "tip_deflection": motion["tip_deflection"] * nan,
        "flapping_angle": motion["flapping_angle"] * nan,
        "lift": lift * nan,
        "thrust": thrust * nan,
        "power": power * nan,
        "attached_fraction": attached * nan,
        "wing_mass": mass.copy(),
        "net_lift_pair": 2.0 * (lift - mass * STANDARD_GRAVITY) * nan,
        "converged": ok.copy(),
        "iterations": motion["iterations"].copy(),
    }
