"""The seed's three-species comparison, reproduced with the project's model (model.md sec. 5).

:data:`SEED_VALUES` holds every number the seed reports for the comparison (Mukherjee &
Ganguli, sec. 4 and Table 1; collected in model.md section 5), each with the place in the seed
where it is stated. :func:`reproduce` runs the seed's procedure with the project's defaults and
returns one row per seed number: ``quantity, species, unit, seed, project, ratio, note,
source``. A row whose ratio is off by more than :data:`NOTE_THRESHOLD` carries a one-line note
saying, as far as the model lets one tell, why. Nothing here is tuned towards the seed.

The seed's procedure (sec. 4): every wing flaps at its first-mode resonance at 1 V; the pitch
of maximum mean lift is read from a pitch sweep 0-15 deg at 3 m/s; at a pitch of 6.5 deg a
speed sweep 1-10 m/s gives the maximum mean lift, the speed where it occurs and the thrust
there; the net lift of a pair, ``2 (L - m g)``, is quoted at that speed (for Aeshna at 5 V).
"""

from __future__ import annotations

import math

import numpy as np

from ipmc.physics import structure, units
from ipmc.physics.aero import AeroParams
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.wing import performance
from ipmc.seed import DRAGONFLIES, SEED_VALUES, SPECIES, VALIDATION_BEAM, SeedValue, SweepSettings
from ipmc.study.validity import valid_points

__all__ = ["IN_AIR_CONDITION", "NOTE_THRESHOLD", "ROW_KEYS", "format_table", "reproduce"]

ROW_KEYS = (
    "quantity",
    "species",
    "unit",
    "seed",
    "project",
    "ratio",
    "note",
    "source",
    "in_air",
    "in_air_ratio",
)
"""Keys of every row of :func:`reproduce`, in order: ``project`` is the seed's procedure (the
motion in vacuo), ``in_air`` the same procedure with the wing's motion in air (the two-way
coupling, model.md sec. 3.8; None where the quantity has no in-air counterpart)."""

IN_AIR_CONDITION = "at the seed's speed of maximum lift and 6.5 deg"
"""Where the in-air amplitudes and frequencies are taken: in air they depend on the flight
(model.md sec. 3.8), and the seed quotes them without one."""

NOTE_THRESHOLD = 0.10
"""Relative difference above which a row gets a note: a project value more than 10 % away from
the seed's is explained in its row."""


def _species_wing(names):
    wings = [SPECIES[name] for name in names]

    def column(field):
        return np.array([getattr(w, field) for w in wings])[:, None]

    return Wing(
        length=column("length"),
        width=column("width"),
        thickness=column("thickness"),
        clamp_length=column("clamp_length"),
    )


def _operating_points(wing, material, aero, sweeps, coupling, names):
    """Tip deflection [m], frequency [Hz] and flapping angle [rad] at 1 V, (species, 1): the
    in-vacuo peak (the seed's), or the motion in air at :data:`IN_AIR_CONDITION`."""
    if coupling == "none":
        op = structure.operating_point(wing, material, voltage=1.0)
        return op.tip_deflection, op.frequency, op.flapping_angle
    seed_speed = {v.species: v.value for v in SEED_VALUES if v.quantity == "speed of max lift"}
    r = performance(
        wing,
        material,
        pitch=units.deg_to_rad(sweeps.speed_sweep_pitch_deg),
        speed=np.array([seed_speed[name] for name in names])[:, None],
        voltage=1.0,
        aero=aero,
    )
    return r.tip_deflection, r.frequency, r.flapping_angle


def _project_values(material, aero, method, n_phase, sweeps: SweepSettings, coupling="none"):
    """The project's numbers for every seed quantity, plus diagnostics for the notes."""
    names = DRAGONFLIES
    wing = _species_wing(names)
    rows = {}
    diag = {}
    tip, frequency, angle = _operating_points(wing, material, aero, sweeps, coupling, names)
    mass = structure.wing_mass(wing, material)[:, 0]
    for i, name in enumerate(names):
        rows[("wing length", name)] = wing.length[i, 0] * 1e3
        rows[("wing width", name)] = wing.width[i, 0] * 1e3
        rows[("wing mass", name)] = mass[i] * 1e6
        rows[("peak tip deflection at 1 V", name)] = tip[i, 0] * 1e3
        rows[("frequency of the peak", name)] = frequency[i, 0]
        rows[("flapping angle at 1 V", name)] = units.rad_to_deg(angle[i, 0])
    if coupling == "none":
        beam = structure.operating_point(SPECIES[VALIDATION_BEAM], material)
        rows[("frequency of the peak", VALIDATION_BEAM)] = float(beam.frequency)

    # the seed's procedure with the motion in vacuo (one-way, the seed's) or in air
    common = dict(method=method, aero=aero, n_phase=n_phase, coupling=coupling)
    pitch_deg = sweeps.pitch_values()
    by_pitch = performance(
        wing,
        material,
        pitch=units.deg_to_rad(pitch_deg),
        speed=sweeps.pitch_sweep_speed,
        **common,
    )
    speed = sweeps.speed_values()
    voltage = np.array([1.0, sweeps.high_voltage])[:, None, None]
    by_speed = performance(
        wing,
        material,
        pitch=units.deg_to_rad(sweeps.speed_sweep_pitch_deg),
        speed=speed,
        voltage=voltage,
        **common,
    )  # (voltage, species, speed)
    # the same wings held still (0 V) at the seed's max-lift speeds, for the notes
    seed_speed = {v.species: v.value for v in SEED_VALUES if v.quantity == "speed of max lift"}
    steady = performance(
        wing,
        material,
        pitch=units.deg_to_rad(sweeps.speed_sweep_pitch_deg),
        speed=np.array([seed_speed[name] for name in names])[:, None],
        voltage=0.0,
        **common,
    )
    pitch_lift = _solved(by_pitch, "lift", wing, sweeps.pitch_sweep_speed, method)
    speed_lift = _solved(by_speed, "lift", wing, speed, method)
    speed_thrust = _solved(by_speed, "thrust", wing, speed, method)
    for i, name in enumerate(names):
        k = int(np.nanargmax(pitch_lift[i]))
        rows[("pitch of max lift at 3 m/s", name)] = pitch_deg[k]
        diag[("pitch", name)] = {
            "at_edge": k in (0, pitch_deg.size - 1),
            "attached_after": float(by_pitch.attached_fraction[i, min(k + 1, pitch_deg.size - 1)]),
            "attached_at": float(by_pitch.attached_fraction[i, k]),
        }
        for v_index, label in ((0, ""), (1, " at 5 V")):
            j = int(np.nanargmax(speed_lift[v_index, i]))
            at = (v_index, i, j)
            if v_index == 0:
                rows[("max lift vs speed at 6.5 deg", name)] = units.newton_to_gram_force(
                    by_speed.lift[at]
                )
                rows[("speed of max lift", name)] = speed[j]
                rows[("thrust at the max-lift speed", name)] = by_speed.thrust[at]
                diag[("speed", name)] = {
                    "at_edge": j in (0, speed.size - 1),
                    "max_thrust": float(np.nanmax(speed_thrust[0, i])),
                    "lift_at_seed_speed": float(
                        units.newton_to_gram_force(
                            np.interp(seed_speed[name], speed, by_speed.lift[0, i])
                        )
                    ),
                    "steady_lift_at_seed_speed": float(
                        units.newton_to_gram_force(steady.lift[i, 0])
                    ),
                }
            rows[("net lift of a pair" + label, name)] = units.newton_to_gram_force(
                by_speed.net_lift_pair[at]
            )
    if coupling != "none":
        return rows, diag, {}
    return rows, diag, {"implied_modulus": _implied_moduli(material, frequency, names)}


def _solved(result, field, wing, speed, method):
    """``field`` of a :class:`~ipmc.physics.wing.Performance`, NaN where its coupled solve
    did not converge (model.md sec. 3.8.3) or where the point lies outside the strip theory's
    validity domain (:func:`ipmc.study.validity.valid_points`): a sweep's maximum is taken over
    solved points inside the domain."""
    inside = valid_points(
        wing,
        frequency=result.frequency,
        tip_deflection=result.tip_deflection,
        speed=speed,
        method=method,
    ).mask
    return np.where(result.coupling_converged & inside, getattr(result, field), np.nan)


def _implied_moduli(material, frequency, names):
    """Storage modulus that would put each species' peak at the seed's frequency [Pa].

    The peak frequency scales as ``sqrt(Y)`` at fixed geometry and density (model.md sec. 1,
    ``f_n`` formula), so ``Y_seed = Y (f_seed / f_project)^2``.
    """
    seed_f = {v.species: v.value for v in SEED_VALUES if v.quantity == "frequency of the peak"}
    modulus = np.broadcast_to(material.youngs_modulus, frequency.shape)
    return {
        name: float(modulus[i, 0] * (seed_f[name] / frequency[i, 0]) ** 2)
        for i, name in enumerate(names)
    }


def _note(seed: SeedValue, project, diag, extra, material) -> str:
    """One line on why a row differs by more than NOTE_THRESHOLD ('' otherwise)."""
    if seed.value != 0 and abs(project / seed.value - 1.0) <= NOTE_THRESHOLD:
        return ""
    q, name = seed.quantity, seed.species
    y_gpa = float(np.max(material.youngs_modulus)) / 1e9
    if q == "frequency of the peak":
        implied = extra["implied_modulus"].get(name)
        if implied is None:
            return "validation beam frequency differs: check the default modulus calibration"
        seed_moduli = "/".join(f"{m / 1e9:.2f}" for m in extra["implied_modulus"].values())
        return (
            f"peak frequency differs: the seed's frequencies imply moduli {seed_moduli} GPa "
            f"(f ~ sqrt(Y)) vs the project's {y_gpa:.2f} GPa, calibrated to the 16 Hz beam"
        )
    if q == "peak tip deflection at 1 V":
        return (
            "resonant amplitude is set by strain scale k_d and loss factor eta, which the seed "
            "does not give (project choices 1e-5, 0.045), and by the lower peak frequency"
        )
    if q == "flapping angle at 1 V":
        return "follows the tip deflection (atan(|W|/L_f)); the seed's Fig. 9 rule is not given"
    if q == "pitch of max lift at 3 m/s":
        d = diag[("pitch", name)]
        if d["at_edge"]:
            return "lift still rises at the end of the 0-15 deg sweep (no stall-limited maximum)"
        if d["attached_after"] < 1.0 or d["attached_at"] < 1.0:
            return (
                "the maximum is where the dynamic-stall switch (alpha_LE > 13 deg) starts to "
                "cut in over the cycle; the seed's earlier maximum implies stronger plunge or "
                "earlier stall"
            )
        return "maximum of attached-flow lift; the seed's earlier maximum is not reproduced"
    if q in ("max lift vs speed at 6.5 deg", "speed of max lift"):
        d = diag[("speed", name)]
        if d["at_edge"]:
            return (
                "lift grows ~U^2 over the whole 1-10 m/s sweep (maximum at its end); at the "
                f"seed's speed the project gives {d['lift_at_seed_speed']:.2g} gf, a wing held "
                f"still {d['steady_lift_at_seed_speed']:.2g} gf"
            )
        return "lift maximum at a different speed (flapping amplitude and frequency differ)"
    if q == "thrust at the max-lift speed":
        d = diag[("speed", name)]
        if project <= 0:
            return (
                "thrust is negative at the max-lift speed: at 1 V the flapping-induced "
                "suction does not overcome induced drag and skin friction there (largest "
                "thrust over the 6.5 deg speed sweep inside the strip theory's validity domain "
                f"{d['max_thrust'] * 1e3:.2g} mN)"
            )
        return "thrust differs with the flapping amplitude and frequency"
    if q.startswith("net lift of a pair"):
        return "follows the maximum lift (2 (L - m g)); see the lift rows"
    if q in ("wing mass", "wing length", "wing width"):
        return "geometry or density differ from the seed's"
    return "differs"


def reproduce(
    material: IPMC | None = None,
    *,
    aero: AeroParams = AeroParams(),  # noqa: B008 -- frozen, immutable default
    method: str = "section75",
    n_phase: int = 180,
    sweeps: SweepSettings = SweepSettings(),  # noqa: B008 -- frozen, immutable default
) -> list[dict]:
    """Run the seed's procedure (module docstring) and compare with every seed number.

    Parameters
    ----------
    material : IPMC, optional
        The IPMC material (default: the project's defaults, ``IPMC()``).
    aero : AeroParams
        Aerodynamic parameters (default: the project's defaults).
    method : {"section75", "strip"}
        Span integration; the seed's is ``"section75"``.
    n_phase : int
        Phases per cycle.
    sweeps : SweepSettings
        Sweep ranges and resolution.

    Returns
    -------
    list of dict
        One row per :data:`SEED_VALUES` entry with keys ``quantity``, ``species``, ``unit``,
        ``seed``, ``project``, ``ratio`` (project / seed), ``note`` ('' within
        :data:`NOTE_THRESHOLD`), ``source`` (where the seed states the number), ``in_air``
        and ``in_air_ratio`` (the same procedure with the motion in air; the amplitudes and
        frequencies :data:`IN_AIR_CONDITION`; None for the validation beam).
    """
    material = IPMC() if material is None else material
    project, diag, extra = _project_values(material, aero, method, n_phase, sweeps)
    air, _, _ = _project_values(material, aero, method, n_phase, sweeps, "aeroelastic")
    rows = []
    for seed in SEED_VALUES:
        value = float(project[(seed.quantity, seed.species)])
        in_air = air.get((seed.quantity, seed.species))
        in_air = None if in_air is None else float(in_air)
        values = (
            seed.quantity,
            seed.species,
            seed.unit,
            seed.value,
            value,
            value / seed.value if seed.value else math.nan,
            _note(seed, value, diag, extra, material),
            seed.source,
            in_air,
            None if in_air is None or not seed.value else in_air / seed.value,
        )
        rows.append(dict(zip(ROW_KEYS, values, strict=True)))
    return rows


def format_table(rows: list[dict]) -> list[str]:
    """Text lines of the comparison table (for ``ipmc reproduce``)."""
    head = f"{'quantity':<30} {'species':<23} {'unit':<4} {'seed':>8} {'project':>10} {'ratio':>7}"
    lines = [head, "-" * len(head)]
    for row in rows:
        lines.append(
            f"{row['quantity']:<30} {row['species']:<23} {row['unit']:<4} {row['seed']:>8.4g} "
            f"{row['project']:>10.4g} {row['ratio']:>7.3g}"
        )
        if row["note"]:
            lines.append(f"{'':<4}note: {row['note']}")
    return lines
