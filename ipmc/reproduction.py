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
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ipmc import structure, units
from ipmc.aero import AeroParams
from ipmc.geometry import SPECIES, Wing
from ipmc.material import IPMC
from ipmc.wing import performance

__all__ = [
    "NOTE_THRESHOLD",
    "SEED_VALUES",
    "SPECIES_NAMES",
    "SeedValue",
    "SweepSettings",
    "reproduce",
]

SPECIES_NAMES = ("aeshna_multicolor", "anax_parthenope_julius", "sympetrum_frequens")
NOTE_THRESHOLD = 0.10
"""Relative difference above which a row gets a note (the issue's 10 %)."""


@dataclass(frozen=True)
class SeedValue:
    """One number reported by the seed, with its provenance."""

    quantity: str
    species: str
    unit: str
    value: float
    source: str


def _seed_values():
    rows = []

    def add(quantity, unit, values, source):
        for species, value in zip((*SPECIES_NAMES, "validation_beam"), values, strict=False):
            if value is not None:
                rows.append(SeedValue(quantity, species, unit, float(value), source))

    add("wing length", "mm", (40, 53, 67), "seed Table 1")
    add("wing width", "mm", (10, 12, 6.6), "seed Table 1")
    add("wing mass", "mg", (240, 382, 265), "seed sec. 4, text before Fig. 7")
    add("peak tip deflection at 1 V", "mm", (1.12, 5.98, 12.54), "seed sec. 4, Fig. 8 text")
    add("frequency of the peak", "Hz", (21, 10.8, 8.4), "seed sec. 4, Fig. 8 text")
    add("flapping angle at 1 V", "deg", (2, 8, 12), "seed sec. 4, Fig. 10 text")
    add("pitch of max lift at 3 m/s", "deg", (7.5, 7.6, 7.7), "seed sec. 4, Fig. 11 text")
    add("max lift vs speed at 6.5 deg", "gf", (0.06, 0.99, 1.16), "seed sec. 4, Fig. 13 text")
    add("speed of max lift", "m/s", (7.1, 5.1, 4.0), "seed sec. 4, Figs 13-14 text")
    add("thrust at the max-lift speed", "N", (0.008, 0.01, 0.007), "seed sec. 4, Fig. 14 text")
    add("net lift of a pair", "gf", (None, 1.2, 1.8), "seed sec. 4, Fig. 15 text (1 V)")
    rows.append(
        SeedValue(
            "net lift of a pair at 5 V",
            "aeshna_multicolor",
            "gf",
            0.80,
            "seed sec. 4, Fig. 15(a) text (5 V, at 7.1 m/s)",
        )
    )
    rows.append(
        SeedValue(
            "frequency of the peak", "validation_beam", "Hz", 16.0, "seed sec. 4, Fig. 4 text"
        )
    )
    return tuple(rows)


SEED_VALUES = _seed_values()
"""Every number of model.md section 5, as :class:`SeedValue` records."""


@dataclass(frozen=True)
class SweepSettings:
    """The seed's sweeps (sec. 4) at the resolution used here (the seed gives none).

    Attributes
    ----------
    pitch_max_deg, pitch_step_deg : float
        Pitch sweep 0 .. ``pitch_max_deg`` [deg] in steps of ``pitch_step_deg``.
    pitch_sweep_speed : float
        Flight speed of the pitch sweep [m/s].
    speed_min, speed_max, speed_step : float
        Speed sweep [m/s].
    speed_sweep_pitch_deg : float
        Pitch of the speed sweep [deg].
    high_voltage : float
        The voltage of the seed's Aeshna net-lift figure [V].
    """

    pitch_max_deg: float = 15.0
    pitch_step_deg: float = 0.05
    pitch_sweep_speed: float = 3.0
    speed_min: float = 1.0
    speed_max: float = 10.0
    speed_step: float = 0.05
    speed_sweep_pitch_deg: float = 6.5
    high_voltage: float = 5.0


def _grid(low, high, step):
    return np.linspace(low, high, round((high - low) / step) + 1)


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


def _project_values(material, aero, method, n_phase, sweeps: SweepSettings):
    """The project's numbers for every seed quantity, plus diagnostics for the notes."""
    names = SPECIES_NAMES
    wing = _species_wing(names)
    rows = {}
    diag = {}
    op = structure.operating_point(wing, material, voltage=1.0)
    mass = structure.wing_mass(wing, material)[:, 0]
    for i, name in enumerate(names):
        rows[("wing length", name)] = wing.length[i, 0] * 1e3
        rows[("wing width", name)] = wing.width[i, 0] * 1e3
        rows[("wing mass", name)] = mass[i] * 1e6
        rows[("peak tip deflection at 1 V", name)] = op.tip_deflection[i, 0] * 1e3
        rows[("frequency of the peak", name)] = op.frequency[i, 0]
        rows[("flapping angle at 1 V", name)] = units.rad_to_deg(op.flapping_angle[i, 0])
    beam = structure.operating_point(SPECIES["validation_beam"], material)
    rows[("frequency of the peak", "validation_beam")] = float(beam.frequency)

    common = dict(method=method, aero=aero, n_phase=n_phase)
    pitch_deg = _grid(0.0, sweeps.pitch_max_deg, sweeps.pitch_step_deg)
    by_pitch = performance(
        wing,
        material,
        pitch=units.deg_to_rad(pitch_deg),
        speed=sweeps.pitch_sweep_speed,
        **common,
    )
    speed = _grid(sweeps.speed_min, sweeps.speed_max, sweeps.speed_step)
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
    for i, name in enumerate(names):
        k = int(np.argmax(by_pitch.lift[i]))
        rows[("pitch of max lift at 3 m/s", name)] = pitch_deg[k]
        diag[("pitch", name)] = {
            "at_edge": k in (0, pitch_deg.size - 1),
            "attached_after": float(by_pitch.attached_fraction[i, min(k + 1, pitch_deg.size - 1)]),
            "attached_at": float(by_pitch.attached_fraction[i, k]),
        }
        for v_index, label in ((0, ""), (1, " at 5 V")):
            j = int(np.argmax(by_speed.lift[v_index, i]))
            at = (v_index, i, j)
            if v_index == 0:
                rows[("max lift vs speed at 6.5 deg", name)] = units.newton_to_gram_force(
                    by_speed.lift[at]
                )
                rows[("speed of max lift", name)] = speed[j]
                rows[("thrust at the max-lift speed", name)] = by_speed.thrust[at]
                diag[("speed", name)] = {
                    "at_edge": j in (0, speed.size - 1),
                    "max_thrust": float(np.max(by_speed.thrust[0, i])),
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
    return rows, diag, {"implied_modulus": _implied_moduli(material, op, names)}


def _implied_moduli(material, op, names):
    """Storage modulus that would put each species' peak at the seed's frequency [Pa].

    The peak frequency scales as ``sqrt(Y)`` at fixed geometry and density (model.md sec. 1,
    ``f_n`` formula), so ``Y_seed = Y (f_seed / f_project)^2``.
    """
    seed_f = {v.species: v.value for v in SEED_VALUES if v.quantity == "frequency of the peak"}
    modulus = np.broadcast_to(material.youngs_modulus, op.frequency.shape)
    return {
        name: float(modulus[i, 0] * (seed_f[name] / op.frequency[i, 0]) ** 2)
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
                "thrust is negative: at 1 V the flapping-induced suction does not overcome "
                "induced drag and skin friction (largest thrust over the sweep "
                f"{d['max_thrust']:.2g} N)"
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
    sweeps: SweepSettings = SweepSettings(),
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
        :data:`NOTE_THRESHOLD`) and ``source`` (where the seed states the number).
    """
    material = IPMC() if material is None else material
    project, diag, extra = _project_values(material, aero, method, n_phase, sweeps)
    rows = []
    for seed in SEED_VALUES:
        value = float(project[(seed.quantity, seed.species)])
        rows.append(
            {
                "quantity": seed.quantity,
                "species": seed.species,
                "unit": seed.unit,
                "seed": seed.value,
                "project": value,
                "ratio": value / seed.value if seed.value else math.nan,
                "note": _note(seed, value, diag, extra, material),
                "source": seed.source,
            }
        )
    return rows


def reproduce_study(model_config: Mapping, *, method: str = "section75") -> dict:
    """The seed comparison for the pipeline's ``model`` config section, JSON-ready.

    Returns ``{"rows": reproduce(...), "material": ..., "method": ...}`` with the nominal
    material and aerodynamic parameters of ``model_config`` (see :func:`ipmc.cube.nominal_model`).
    """
    from ipmc.cube import nominal_model

    material, aero = nominal_model(model_config)
    rows = reproduce(material, aero=aero, method=method, n_phase=int(model_config["n_phase"]))
    return {"rows": rows, "method": method, "model": dict(model_config)}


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
