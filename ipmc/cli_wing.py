"""The wing of ``ipmc performance``: a seed species, its geometry changed, any geometry, or a
design of the design search's front.

:func:`add_wing_arguments` adds ``--length``, ``--width``, ``--thickness``,
``--clamp-length`` (metres, the config's units) and ``--design FILE:INDEX``;
:func:`resolve_wing` turns them (and ``--species``) into the :class:`~ipmc.physics.geometry.Wing`
and the operating point before any work, and says where each dimension came from:

- ``--species`` alone: the seed's geometry of that species;
- ``--species`` with geometry options: the species' geometry, the options overriding it;
- geometry options without ``--species``: ``--length``, ``--width`` and ``--thickness`` are
  needed, the clamp length is :class:`~ipmc.physics.geometry.Wing`'s default (0);
- ``--design results/design/front.nc:INDEX``: the geometry and, unless given, the voltage,
  pitch and speed of design ``INDEX`` of the front file (the design stage's ``front.nc``).

The material and the aerodynamics are always the defaults (``IPMC()``, ``AeroParams()``), and
the output says so: a design found with another config's material is evaluated with these.
Every value passes the same domain check as the config (:data:`ipmc.study.domains.DOMAINS`),
before anything is computed; a bad value, path or index is a one-line refusal (exit status 2).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path

from ipmc.physics.geometry import Wing
from ipmc.seed import SPECIES
from ipmc.study.domains import DOMAINS

__all__ = ["GEOMETRY", "WingChoice", "add_wing_arguments", "read_design", "resolve_wing"]

GEOMETRY = ("length", "width", "thickness", "clamp_length")
"""The wing's dimensions, as fields of :class:`~ipmc.physics.geometry.Wing` and as options."""

CONDITIONS = ("voltage", "pitch", "speed")
"""The operating point a design carries (voltage [V], pitch [deg], speed [m/s])."""

DEFAULT_VOLTAGE = 1.0
"""``--voltage`` when neither the option nor a design gives one [V] (the seed's 1 V)."""

MATERIAL = "the default material and aerodynamics (ipmc.physics.material.IPMC(), AeroParams())"


def _option(name: str) -> str:
    return f"--{name.replace('_', '-')}"


def _parse(name: str):
    """The argparse ``type`` of an option checked by ``DOMAINS[name]``."""
    domain = DOMAINS[name]

    def parse(text: str):
        try:
            return domain.parse(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = name
    return parse


def add_wing_arguments(parser: argparse.ArgumentParser) -> None:
    """The geometry options and ``--design`` (``--species`` stays the caller's)."""
    group = parser.add_argument_group(
        "wing geometry (overrides --species' geometry; without --species: --length, --width "
        "and --thickness, the clamp length 0 by default)"
    )
    for name in GEOMETRY:
        d = DOMAINS[name]
        group.add_argument(
            f"--{name.replace('_', '-')}",
            type=_parse(name),
            default=None,
            metavar="M",
            help=f"{d.long_name}, {d.allowed}",
        )
    for action in parser._actions:  # the voltage: the option's, else the design's, else 1 V
        if action.dest == "voltage":
            action.default = None
            action.help = (
                f"voltage amplitude, {DOMAINS['voltage'].allowed} (default: the design's with "
                f"--design, else {DEFAULT_VOLTAGE:g})"
            )
    group.add_argument(
        "--design",
        default=None,
        metavar="FILE:INDEX",
        help="design INDEX (along `design`) of a front file of the design stage, e.g. "
        "results/design/front.nc:0: its geometry, and its voltage, pitch and speed unless given",
    )


@dataclass(frozen=True)
class WingChoice:
    """The wing to evaluate, where each dimension came from, and the design it is."""

    wing: Wing
    source: dict[str, str]
    design: dict = field(default_factory=dict)

    @property
    def description(self) -> str:
        """``"anax_parthenope_julius (length from --length)"``, ``"--length, --width, ..."``."""
        if self.design:
            d = self.design
            return f"design {d['index']} of {d['file']} ({d['front']} front)"
        species = {s for s in self.source.values() if s.startswith("species ")}
        given = [n for n, s in self.source.items() if s.startswith("--")]
        if species:
            base = next(iter(species)).removeprefix("species ")
            return base + (f" ({', '.join(given)} from the options)" if given else "")
        default = "" if "clamp_length" in given else "; clamp length: the default 0"
        return "the options " + ", ".join(_option(n) for n in given) + default

    def lines(self) -> list[str]:
        """The text lines that say which wing and material were evaluated."""
        dims = ", ".join(
            f"{n.replace('_', ' ')} {getattr(self.wing, n) * 1e3:.6g} mm" for n in GEOMETRY
        )
        return [
            f"wing                    {self.description}",
            f"geometry                {dims}",
            f"material, aerodynamics  {MATERIAL.removeprefix('the ')}",
        ]

    def payload(self) -> dict:
        """The JSON keys of the wing: its geometry [m], their sources and the design."""
        return {
            "geometry_m": {n: float(getattr(self.wing, n)) for n in GEOMETRY},
            "geometry_source": dict(self.source),
            "material": MATERIAL,
            **({"design": dict(self.design)} if self.design else {}),
        }


def _checked(name: str, value: float, where: str) -> float:
    """``value`` checked by ``DOMAINS[name]``; the refusal names where it came from."""
    try:
        return float(DOMAINS[name].check(name, float(value)))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None


def read_design(text: str) -> tuple[dict[str, float], dict]:
    """The geometry [m] and conditions (voltage [V], pitch [deg], speed [m/s]) of design
    ``INDEX`` of ``FILE`` (``text = "FILE:INDEX"``), each domain-checked, and what the design
    is (file, index, front); a ValueError in one line for a bad path, file or index."""
    import numpy as np
    import xarray as xr

    from ipmc.physics.units import rad_to_deg

    path, sep, index_text = str(text).rpartition(":")
    if not sep or not path:
        raise ValueError(f"--design {text!r}: give FILE:INDEX, e.g. results/design/front.nc:0")
    try:
        index = int(index_text)
    except ValueError:
        raise ValueError(f"--design {text!r}: INDEX {index_text!r} is not an integer") from None
    if not Path(path).is_file():
        raise ValueError(f"--design {text!r}: no file {path}")
    try:
        ds = xr.open_dataset(path)
    except (OSError, ValueError) as exc:
        raise ValueError(f"--design {text!r}: not a netCDF file ({exc})") from None
    with ds:
        missing = [n for n in (*GEOMETRY, *CONDITIONS) if n not in ds or ds[n].dims != ("design",)]
        if missing:
            raise ValueError(
                f"--design {text!r}: not a front file of the design stage (no "
                f"{', '.join(missing)} along `design`)"
            )
        n = ds.sizes["design"]
        if not 0 <= index < n:
            raise ValueError(
                f"--design {text!r}: INDEX {index} is out of range; allowed: 0..{n - 1}"
            )
        values = {name: float(ds[name].values[index]) for name in (*GEOMETRY, *CONDITIONS)}
        if str(ds["pitch"].attrs.get("units", "degree")) in ("rad", "radian", "radians"):
            values["pitch"] = float(rad_to_deg(values["pitch"]))
        front = "?"
        if "design_front" in ds and "front_name" in ds:
            names = [
                v.decode() if isinstance(v, bytes) else str(v) for v in ds["front_name"].values
            ]
            front = names[int(np.asarray(ds["design_front"].values)[index])].replace("_", "-")
    where = f"--design {text}"
    checked = {name: _checked(name, v, where) for name, v in values.items()}
    return checked, {"file": path, "index": index, "front": front}


def resolve_wing(args: argparse.Namespace) -> WingChoice:
    """The wing of ``args`` (``species`` and the options of :func:`add_wing_arguments`), with
    ``args.voltage``, ``args.pitch`` and ``args.speed`` filled from a design where not given;
    a ValueError naming the option for a missing or contradictory choice."""
    given = {n: getattr(args, n) for n in GEOMETRY if getattr(args, n, None) is not None}
    if args.design is not None:
        clash = ["--species"] * (args.species is not None)
        clash += [_option(n) for n in given]
        if clash:
            raise ValueError(
                f"--design gives the whole geometry: drop {', '.join(clash)} (or drop --design)"
            )
        values, design = read_design(args.design)
        for name in CONDITIONS:
            if getattr(args, name, None) is None:
                setattr(args, name, values[name])
        source = {n: "--design" for n in GEOMETRY}
        choice = WingChoice(Wing(**{n: values[n] for n in GEOMETRY}), source, design)
    elif args.species is not None:
        base = SPECIES[args.species]
        dims = {n: given.get(n, float(getattr(base, n))) for n in GEOMETRY}
        source = {n: (_option(n) if n in given else f"species {args.species}") for n in GEOMETRY}
        choice = WingChoice(Wing(**dims), source)
    else:
        missing = [_option(n) for n in ("length", "width", "thickness") if n not in given]
        if missing:
            raise ValueError(
                "give --species, --design FILE:INDEX, or the geometry --length, --width and "
                f"--thickness (missing: {', '.join(missing)})"
            )
        source = {n: _option(n) if n in given else "default 0" for n in GEOMETRY}
        choice = WingChoice(Wing(**given), source)
    for name in ("pitch", "speed"):
        if getattr(args, name, None) is None:
            raise ValueError(f"--{name} is required (or --design FILE:INDEX, which carries one)")
    if getattr(args, "voltage", None) is None:
        args.voltage = DEFAULT_VOLTAGE
    return choice
