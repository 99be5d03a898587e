"""The seed paper's numbers, species and sweeps, written once.

Mukherjee & Ganguli, *Ionic Polymer Metal Composite Flapping Actuator Mimicking Dragonflies*
(the seed): the wing geometries of its Table 1 (:data:`SPECIES`), every number it reports for
the three-species comparison (:data:`SEED_VALUES`, docs/model.md section 5, each with the place
in the seed where it is stated) and its sweep procedure (:class:`SweepSettings`). Everything
else in :mod:`ipmc` that needs one of these facts reads it from here.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from ipmc.physics.geometry import Wing

__all__ = [
    "DRAGONFLIES",
    "NET_LIFT_HIGH_VOLTAGE",
    "SEED_VALUES",
    "SPECIES",
    "SPECIES_LABELS",
    "VALIDATION_BEAM",
    "SeedValue",
    "SweepSettings",
    "net_lift_at_high_voltage",
    "seed_value",
]

_THICKNESS = 0.3e-3  # seed sec. 4, after Shahinpoor et al. (1998): 0.3 mm for every wing

VALIDATION_BEAM = "validation_beam"
"""Name of the seed's validation cantilever (Buechler and Leo 2007; seed sec. 4, Fig. 4)."""

NET_LIFT_HIGH_VOLTAGE = "net lift of a pair at 5 V"
"""The quantity of the seed's net lift for the wing it quotes at :attr:`SweepSettings.high_voltage`
(Aeshna multicolor, Fig. 15(a)) instead of 1 V."""


SPECIES = MappingProxyType(
    {
        "aeshna_multicolor": Wing(length=40e-3, width=10e-3, thickness=_THICKNESS),
        "anax_parthenope_julius": Wing(length=53e-3, width=12e-3, thickness=_THICKNESS),
        "sympetrum_frequens": Wing(length=67e-3, width=6.6e-3, thickness=_THICKNESS),
        VALIDATION_BEAM: Wing(length=38e-3, width=3e-3, thickness=_THICKNESS),
    }
)
"""The seed paper's wing geometries (read-only mapping name ->
:class:`~ipmc.physics.geometry.Wing`).

Lengths and widths are the seed's Table 1 (average dragonfly wings), which cites:

- ``aeshna_multicolor``: 40 x 10 mm, Combes and Daniel (2003);
- ``anax_parthenope_julius``: 53 x 12 mm, Sunada et al. (1998);
- ``sympetrum_frequens``: 67 x 6.6 mm, Azuma et al. (1985);
- ``validation_beam``: 38 x 3 mm, the cantilever of Buechler and Leo (2007) that the seed
  (sec. 4, Fig. 4) uses to validate its model (resonance at 16 Hz).

Thickness is 0.3 mm for all, the seed's choice after Shahinpoor et al. (1998); the seed gives
no clamp length, so ``clamp_length`` is 0 [choice].
"""

DRAGONFLIES = tuple(name for name in SPECIES if name != VALIDATION_BEAM)
"""The three dragonfly wings of the seed's comparison, in the seed's order."""

SPECIES_LABELS = MappingProxyType(
    {name: name.replace("_", " ").capitalize() for name in SPECIES}
    | {VALIDATION_BEAM: "validation beam"}
)
"""Display names: ``"Aeshna multicolor"``, ..., ``"validation beam"``."""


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
        for species, value in zip((*DRAGONFLIES, VALIDATION_BEAM), values, strict=False):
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
            NET_LIFT_HIGH_VOLTAGE,
            DRAGONFLIES[0],
            "gf",
            0.80,
            "seed sec. 4, Fig. 15(a) text (5 V, at 7.1 m/s)",
        )
    )
    rows.append(
        SeedValue("frequency of the peak", VALIDATION_BEAM, "Hz", 16.0, "seed sec. 4, Fig. 4 text")
    )
    return tuple(rows)


SEED_VALUES = _seed_values()
"""Every number of docs/model.md section 5, as :class:`SeedValue` records."""


def net_lift_at_high_voltage(species: str) -> bool:
    """Whether the seed quotes ``species``' net lift at its high voltage (5 V), not at 1 V."""
    return seed_value(NET_LIFT_HIGH_VOLTAGE, species) is not None


def seed_value(quantity: str, species: str) -> float | None:
    """The seed's number for ``quantity`` of ``species`` in its unit, None if it gives none."""
    for v in SEED_VALUES:
        if v.quantity == quantity and v.species == species:
            return v.value
    return None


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

    def pitch_values(self) -> np.ndarray:
        """Pitches of the pitch sweep [deg], 0 .. ``pitch_max_deg`` both ends included."""
        return _grid(0.0, self.pitch_max_deg, self.pitch_step_deg)

    def speed_values(self) -> np.ndarray:
        """Speeds of the speed sweep [m/s], ``speed_min`` .. ``speed_max`` both ends included."""
        return _grid(self.speed_min, self.speed_max, self.speed_step)


def _grid(low: float, high: float, step: float) -> np.ndarray:
    return np.linspace(low, high, round((high - low) / step) + 1)
