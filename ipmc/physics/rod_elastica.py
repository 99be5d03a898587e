"""The PyElastica side of :mod:`ipmc.physics.rod`: the rod, its forcing, loss and state.

Everything here touches PyElastica objects; :mod:`ipmc.physics.rod` documents the model
(section, clamp, stiffness and inertia ratios, the induced curvature, the Kelvin-Voigt loss,
the frames of PyElastica's torques) and imports PyElastica through :func:`_import_elastica`
only, on the first run.
"""

from __future__ import annotations

import math

import numpy as np

SHEAR_CORRECTION = 27.0 / 28.0
"""Shear correction factor of PyElastica's factory [-] (Kaneko 1975, kept for the plate)."""


def _scales(sec, settings):
    """Factors on the plate's axial and shear stiffness and rotary inertia (RodSettings)."""
    slender = sec["h"] ** 2 / (12.0 * sec["L"] ** 2)  # B_22 / (Y A L^2)
    axial = 1.0 if settings.axial_ratio <= slender else slender / settings.axial_ratio
    shear_plate = slender * 3.0 / SHEAR_CORRECTION  # B_22 / (alpha G A L^2), G = Y / 3
    shear = 1.0 if settings.shear_ratio <= shear_plate else shear_plate / settings.shear_ratio
    rotary = max(1.0, settings.rotary_ratio / slender)
    return axial, shear, rotary


def _stable_step(sec, settings) -> float:
    """Largest stable explicit step [s] times the Courant factor (module docstring)."""
    n = settings.n_elements
    dl = sec["L"] / (n - 1)
    rho, Y, h = sec["rho"], sec["Y"], sec["h"]
    c = math.sqrt(Y / rho)
    axial, shear, rotary = _scales(sec, settings)
    g_shear = SHEAR_CORRECTION * Y / 3.0 * shear
    inertia = h * h / 12.0 * rotary  # I_2 / A with the scale
    omegas = (
        2.0 * c * math.sqrt(axial) / dl,  # axial node mode
        2.0 * math.sqrt(g_shear / rho) / dl,  # shear node mode
        math.sqrt(g_shear / (rho * inertia) + 4.0 * Y * h * h / 12.0 / (rho * inertia * dl * dl)),
        4.0 * c * h / math.sqrt(12.0) / (dl * dl),  # flexural (zigzag) mode
    )
    return settings.courant * 2.0 / max(omegas)


def _build_rod(ea, sec, settings):
    """The PyElastica rod with the wing's rectangular section (module docstring)."""
    n = settings.n_elements
    L, b, h, Y, rho = sec["L"], sec["b"], sec["h"], sec["Y"], sec["rho"]
    dl = L / (n - 1)
    area, i2 = b * h, b * h**3 / 12.0
    i1 = h * b**3 / 12.0
    shear = Y / 3.0
    rod = ea.CosseratRod.straight_rod(
        n,
        np.array([-0.5 * dl, 0.0, 0.0]),  # the clamp (centre of element 0) at the origin
        np.array([1.0, 0.0, 0.0]),
        np.array([0.0, 0.0, 1.0]),
        n * dl,
        L,  # a placeholder radius: every sectional array is overwritten below (a thin plate's
        # own radius would trip the factory's warning on its circular-section inertia)
        rho,
        youngs_modulus=Y,
        shear_modulus=shear,
    )
    axial, shear_scale, rotary = _scales(sec, settings)
    ga = SHEAR_CORRECTION * shear * area * shear_scale
    rod.shear_matrix[...] = 0.0
    rod.shear_matrix[0, 0, :] = ga
    rod.shear_matrix[1, 1, :] = ga
    rod.shear_matrix[2, 2, :] = Y * area * axial
    torsion = shear * b * h**3 / 3.0 * (1.0 - 0.63 * h / b)  # thin rectangle [lit: Roark]
    rod.bend_matrix[...] = 0.0
    rod.bend_matrix[0, 0, :] = Y * i2  # about d1 (in-plane): set to B_22 (docstring)
    rod.bend_matrix[1, 1, :] = Y * i2  # about d2: the flapping stiffness
    rod.bend_matrix[2, 2, :] = torsion
    inertia = rho * dl * np.array([i1, i2 * rotary, i1 + i2])
    rod.mass_second_moment_of_inertia[...] = 0.0
    rod.inv_mass_second_moment_of_inertia[...] = 0.0
    for axis in range(3):
        rod.mass_second_moment_of_inertia[axis, axis, :] = inertia[axis]
        rod.inv_mass_second_moment_of_inertia[axis, axis, :] = 1.0 / inertia[axis]
    rod.volume[:] = area * dl
    rod.radius[:] = math.sqrt(area / math.pi)  # recomputed from the volume at every step
    rod.mass[:] = rho * area * dl
    rod.mass[0] *= 0.5
    rod.mass[-1] = 0.25 * rho * area * dl  # the half element beyond the tip (docstring)
    rod.mass[-2] = 0.75 * rho * area * dl
    return rod


def _set_state(rod, angle, rate, dl):
    """Place the rod on tangent angles ``angle`` [rad] and rates ``rate`` [rad/s] per element."""
    n = angle.size
    cos, sin = np.cos(angle), np.sin(angle)
    pos = np.zeros((3, n + 1))
    pos[0, 0] = -0.5 * dl
    pos[0, 1:] = pos[0, 0] + dl * np.cumsum(cos)
    pos[2, 1:] = dl * np.cumsum(sin)
    vel = np.zeros((3, n + 1))
    vel[0, 1:] = dl * np.cumsum(-sin * rate)
    vel[2, 1:] = dl * np.cumsum(cos * rate)
    directors = np.zeros((3, 3, n))
    directors[0, 0], directors[0, 2] = -sin, cos  # d1
    directors[1, 1] = -1.0  # d2 = -y
    directors[2, 0], directors[2, 2] = cos, sin  # d3
    rod.position_collection[...] = pos
    rod.velocity_collection[...] = vel
    rod.director_collection[...] = directors
    rod.omega_collection[...] = 0.0
    rod.omega_collection[1] = rate


def _tip(rod):
    """Tip ``(x, z)`` (centre of the last element) and tip rotation [rad]."""
    p = rod.position_collection
    d3 = rod.director_collection[2, :, -1]
    return 0.5 * (p[0, -1] + p[0, -2]), 0.5 * (p[2, -1] + p[2, -2]), math.atan2(d3[2], d3[0])


def _forcing_class(ea):
    class InducedCurvature(ea.NoForces):
        """The induced curvature as material-frame torques about d2 (module docstring)."""

        def __init__(self, bending, curvature, loss_time):
            super().__init__()
            self.bending = bending
            self.curvature = curvature  # callable t -> (kappa_e, d kappa_e / dt)
            self.loss_time = loss_time

        def apply_torques(self, system, time=0.0):
            kappa, rate = self.curvature(float(time))
            # uniform couple -B (kappa_e + tau d kappa_e/dt) at the interior nodes, Delta(couple)
            # over the elements: a follower moment on the tip element and its reaction
            couple = -self.bending * (kappa + self.loss_time * rate)
            torque = system.external_torques[1]
            torque[0] += couple
            torque[-1] -= couple

    return InducedCurvature


def _loss_matrix(sec, settings, loss_time: float, dt: float) -> np.ndarray:
    """Backward-Euler update of the free elements' rates about d2 under Kelvin-Voigt loss.

    The loss couple ``B tau d kappa_2/dt`` at the interior nodes, ``d kappa_2 / dt = (omega_{k+1}
    - omega_k) / D`` (planar), gives the element torques ``-D_mat omega`` with ``D_mat = B tau
    D G^T G``; one implicit step is ``omega <- J (J + dt D_mat)^-1 omega`` (unconditionally
    stable: an explicit loss torque on elements of so small a rotary inertia is not).
    """
    n = settings.n_elements
    dl = sec["L"] / (n - 1)
    bending = sec["Y"] * sec["b"] * sec["h"] ** 3 / 12.0
    inertia = sec["rho"] * dl * sec["b"] * sec["h"] ** 3 / 12.0 * _scales(sec, settings)[2]
    g = (np.eye(n - 1, n, 1) - np.eye(n - 1, n)) / dl
    damping = bending * loss_time * dl * (g.T @ g)
    free = damping[1:, 1:]  # element 0 is clamped
    return inertia * np.linalg.inv(inertia * np.eye(n - 1) + dt * free)


def _damper_class(ea):
    import numba

    @numba.njit(cache=True)
    def _apply(matrix, rates):  # rates[1:] <- matrix @ rates[1:] (element 0 is clamped)
        n = matrix.shape[0]
        new = np.zeros(n)
        for i in range(n):
            for j in range(n):
                new[i] += matrix[i, j] * rates[j + 1]
        rates[1:] = new

    class KelvinVoigtLoss(ea.DamperBase):
        """Kelvin-Voigt bending loss, one implicit step per time step (:func:`_loss_matrix`)."""

        def __init__(self, matrix, **kwargs):
            super().__init__(**kwargs)
            self.matrix = matrix

        def dampen_rates(self, system, time):
            _apply(self.matrix, system.omega_collection[1])

    return KelvinVoigtLoss


def _simulator(ea, sec, settings, curvature, loss_time, dt, static_damping=None):
    class Simulator(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
        pass

    sim = Simulator()
    rod = _build_rod(ea, sec, settings)
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    bending = sec["Y"] * sec["b"] * sec["h"] ** 3 / 12.0
    sim.add_forcing_to(rod).using(
        _forcing_class(ea), bending=bending, curvature=curvature, loss_time=loss_time
    )
    if loss_time > 0.0:
        sim.dampen(rod).using(_damper_class(ea), matrix=_loss_matrix(sec, settings, loss_time, dt))
    if static_damping is not None:
        sim.dampen(rod).using(
            ea.AnalyticalLinearDamper, uniform_damping_constant=static_damping, time_step=dt
        )
    return sim, rod


def _import_elastica():
    import elastica

    return elastica
