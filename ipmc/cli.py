"""The ``ipmc`` command.

One function per subcommand, ``cmd_<name>(args) -> int``, registered in :data:`SUBCOMMANDS`
together with the function that adds its options; :func:`build_parser` builds every subparser
from that registry in one place. Text goes through :func:`emit`, which prints either the
human-readable lines or the JSON document (snake_case keys, the unit as suffix:
``operating_frequency_hz``, ``tip_deflection_m``) of a subcommand.

Inputs and results are checked, never passed on silently: every numeric option is parsed by
its :class:`~ipmc.study.domains.Domain` of :data:`ipmc.study.domains.DOMAINS` (the ranges and
caps the config schema and the pipeline use; a value outside is a usage error, exit status 2);
a non-finite number in a result is an error (:class:`NonFiniteResult`, exit status 1, nothing
printed), so ``--json`` is always valid JSON (RFC 8259 has no NaN; a quantity that is
undefined by definition, e.g. the efficiency without thrust, is ``null``). A closed pipe
(``ipmc reproduce --json | head -3``) ends the command quietly with status 1, the way the
Python documentation's "Note on SIGPIPE" does it.

To add a subcommand: write ``_add_<name>_arguments(parser)`` and ``cmd_<name>(args)``, and add
one :class:`Subcommand` entry to :data:`SUBCOMMANDS`.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass

from ipmc import __version__, cli_validity, cli_wing
from ipmc.cli_common import (
    NonFiniteResult,
    _add_json_flag,
    _finite_or_none,
    _option_help,
    _ranged,
    emit,
)
from ipmc.cli_limits import UVLM_CAP_S, Parser, uvlm_cost_or_refuse
from ipmc.physics import units
from ipmc.physics.aeroelastic import COUPLINGS
from ipmc.physics.material import IPMC
from ipmc.physics.structure import DEFAULT_N_MODES, natural_frequencies, operating_point, wing_mass
from ipmc.seed import SPECIES
from ipmc.study.domains import DOMAINS

# --------------------------------------------------------------------------------------------
# species


def _add_species_arguments(parser: argparse.ArgumentParser) -> None:
    _add_json_flag(parser)


def cmd_species(args: argparse.Namespace) -> int:
    """List the seed's wing geometries."""
    payload = {}
    lines = [f"{'name':<24} {'length_mm':>10} {'width_mm':>9} {'thickness_mm':>13} {'clamp_mm':>9}"]
    for name, wing in SPECIES.items():
        payload[name] = {
            "length_m": wing.length,
            "width_m": wing.width,
            "thickness_m": wing.thickness,
            "clamp_length_m": wing.clamp_length,
        }
        lines.append(
            f"{name:<24} {wing.length * 1e3:>10.3g} {wing.width * 1e3:>9.3g} "
            f"{wing.thickness * 1e3:>13.3g} {wing.clamp_length * 1e3:>9.3g}"
        )
    emit({"species": payload}, lines, args.json)
    return 0


# --------------------------------------------------------------------------------------------
# peak


def _add_voltage_and_modes(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--voltage",
        type=_ranged("voltage"),
        default=1.0,
        help=_option_help("voltage", "voltage amplitude"),
    )
    parser.add_argument(
        "--n-modes",
        type=_ranged("n_modes"),
        default=DEFAULT_N_MODES,
        help=_option_help("n_modes", "number of assumed modes"),
    )


STRUCTURES = ("linear", "nonlinear", "rod")
"""Structural models of ``ipmc peak --structure`` (docs/model.md sec. 9)."""


def _add_peak_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--species", required=True, choices=sorted(SPECIES), help="wing geometry")
    _add_voltage_and_modes(parser)
    parser.add_argument(
        "--structure",
        choices=STRUCTURES,
        default="linear",
        help="linear: the assumed-modes beam; nonlinear: the fast large-amplitude elastica "
        "(harmonic balance); rod: the PyElastica Cosserat rod (tens of seconds), at its "
        "resonance; both in vacuo, --n-modes applies to linear only (default: %(default)s)",
    )
    _add_json_flag(parser)


def _large_amplitude_peak(args: argparse.Namespace) -> int:
    """``ipmc peak --structure nonlinear|rod``: the resonance of a large-amplitude model."""
    import time

    from ipmc.physics import nonlinear, rod

    wing, material = SPECIES[args.species], IPMC()
    start = time.perf_counter()
    if args.structure == "nonlinear":
        r = nonlinear.resonance(wing, material, args.voltage)
        if not bool(r.in_range):
            raise ValueError(
                f"--voltage {args.voltage:g}: the response exceeds the fast model's table "
                f"(|Z_1| / L_f > {nonlinear.AMPLITUDES[-1]:g}); choose a lower voltage"
            )
    else:
        r = rod.rod_resonance(wing, material, args.voltage)
    deflection = float(r.tip_deflection)
    payload = {
        "species": args.species,
        "voltage_v": args.voltage,
        "structure": args.structure,
        "operating_frequency_hz": float(r.frequency),
        "tip_deflection_m": deflection,
        "tip_deflection_mm": deflection * 1e3,
        "flapping_angle_deg": float(units.rad_to_deg(r.flapping_angle)),
        "tip_slope_angle_deg": float(units.rad_to_deg(r.tip_slope_angle)),
        "chord_angle_deg": float(units.rad_to_deg(r.chord_angle)),
        "wing_mass_kg": float(wing_mass(wing, material)),
        "run_time_s": time.perf_counter() - start,
    }
    lines = [
        f"species                 {args.species}",
        f"voltage                 {args.voltage:g} V",
        f"structure               {args.structure} (in vacuo; the frequency of largest |W|)",
        f"operating frequency     {payload['operating_frequency_hz']:.6g} Hz",
        f"tip deflection          {payload['tip_deflection_mm']:.6g} mm ({deflection:.6g} m)",
        f"flapping angle          {payload['flapping_angle_deg']:.4g} deg (atan(|W|/L_f))",
        f"tip slope angle         {payload['tip_slope_angle_deg']:.4g} deg (tip rotation)",
        f"chord angle             {payload['chord_angle_deg']:.4g} deg (atan2(z_tip, x_tip))",
        f"wing mass               {payload['wing_mass_kg'] * 1e6:.4g} mg",
        f"run time                {payload['run_time_s']:.3g} s",
    ]
    emit(payload, lines, args.json)
    return 0


def cmd_peak(args: argparse.Namespace) -> int:
    """First-mode resonance of a species' wing with the default material."""
    if args.structure != "linear":
        return _large_amplitude_peak(args)
    wing = SPECIES[args.species]
    material = IPMC()
    point = operating_point(wing, material, voltage=args.voltage, n_modes=args.n_modes)
    f_n = natural_frequencies(wing, material, n_modes=args.n_modes)
    deflection = float(point.tip_deflection)
    payload = {
        "species": args.species,
        "voltage_v": args.voltage,
        "n_modes": args.n_modes,
        "natural_frequencies_hz": f_n,
        "operating_frequency_hz": float(point.frequency),
        "tip_deflection_m": deflection,
        "tip_deflection_mm": deflection * 1e3,
        "flapping_angle_deg": float(units.rad_to_deg(point.flapping_angle)),
        "tip_slope_angle_deg": float(units.rad_to_deg(point.tip_slope_angle)),
        "wing_mass_kg": float(wing_mass(wing, material)),
        "peak_found": bool(point.peak_found),
    }
    lines = [
        f"species                 {args.species}",
        f"voltage                 {args.voltage:g} V",
        "natural frequencies     " + ", ".join(f"{f:.4g}" for f in f_n) + " Hz",
        f"operating frequency     {payload['operating_frequency_hz']:.6g} Hz",
        f"tip deflection          {payload['tip_deflection_mm']:.6g} mm ({deflection:.6g} m)",
        f"flapping angle          {payload['flapping_angle_deg']:.4g} deg (atan(|W|/L_f))",
        f"tip slope angle         {payload['tip_slope_angle_deg']:.4g} deg (atan(|W'(L_f)|))",
        f"wing mass               {payload['wing_mass_kg'] * 1e6:.4g} mg",
    ]
    if not payload["peak_found"]:
        lines.append("warning: no first-mode peak inside the search bracket")
    emit(payload, lines, args.json)
    return 0


# --------------------------------------------------------------------------------------------
# performance (ipmc.physics.wing)


UVLM_OPTIONS = ("n_chordwise", "n_spanwise", "steps_per_cycle", "n_cycles")
"""Discretisation options of ``--method uvlm`` (``ipmc.physics.uvlm.DEFAULTS``)."""


def _add_uvlm_arguments(parser: argparse.ArgumentParser) -> None:
    from ipmc.physics.uvlm import DEFAULTS, KINEMATICS

    group = parser.add_argument_group("--method uvlm (PteraSoftware's unsteady vortex lattice)")
    group.add_argument(
        "--kinematics",
        choices=KINEMATICS,
        default=None,
        help="rigid: rotation about the root hinge, beside section75; elastic: the beam's "
        "deflection shape, beside strip (default: rigid)",
    )
    for name in UVLM_OPTIONS:
        group.add_argument(
            "--" + name.replace("_", "-"),
            type=_ranged(name),
            default=None,
            help=f"{DOMAINS[name].long_name}, {DOMAINS[name].allowed} (default: {DEFAULTS[name]})",
        )
    group.add_argument(
        "--no-time-extrapolation",
        action="store_true",
        help="one run, without the Richardson extrapolation from a second run at half the steps",
    )
    group.add_argument(
        "--force",
        action="store_true",
        help=f"run even when the estimated CPU time is above {UVLM_CAP_S:g} s "
        "(ipmc.study.cost.uvlm_run_seconds, the pipeline's UVLM cost model)",
    )


def _add_performance_arguments(parser: argparse.ArgumentParser) -> None:
    from ipmc.physics.wing import METHODS

    parser.add_argument(
        "--species", choices=sorted(SPECIES), help="wing geometry of a seed species (or below)"
    )
    _add_voltage_and_modes(parser)
    parser.add_argument(
        "--pitch",
        type=_ranged("pitch"),
        help=f"pitch angle of the flapping axis, {DOMAINS['pitch'].allowed} (required unless "
        "--design)",
    )
    parser.add_argument(
        "--speed",
        type=_ranged("speed"),
        help=f"flight speed, {DOMAINS['speed'].allowed} (required unless --design)",
    )
    cli_wing.add_wing_arguments(parser)
    parser.add_argument(
        "--method",
        choices=(*METHODS, "uvlm"),
        default="section75",
        help="span integration of the strip theory, or uvlm: one run of the unsteady vortex "
        "lattice (seconds), printed beside its strip counterpart (default: %(default)s)",
    )
    parser.add_argument(
        "--n-phase",
        type=_ranged("n_phase"),
        default=180,
        help=_option_help("n_phase", "phases per flapping cycle"),
    )
    parser.add_argument(
        "--n-strips",
        type=_ranged("n_strips"),
        default=20,
        help=_option_help("n_strips", "strips for --method strip"),
    )
    parser.add_argument(
        "--coupling",
        choices=COUPLINGS,
        default="aeroelastic",
        help="aeroelastic: the wing's motion in air, the beam carrying the strip loads "
        "(docs/model.md sec. 3.8); none: the motion in vacuo, the seed's one-way procedure "
        "(default: %(default)s)",
    )
    _add_uvlm_arguments(parser)
    _add_json_flag(parser)


def _coupled_or_refuse(result, coupling) -> None:
    """Refuse to print the numbers of a coupled solve that did not converge."""
    if coupling == "aeroelastic" and not bool(result.coupling_converged):
        raise ValueError(
            "the coupled solve of this operating point did not converge in "
            f"{int(result.coupling_iterations)} iterations (where the flow separates over "
            "part of the cycle, the stall switch's jump can leave the first-harmonic balance "
            "without a solution; docs/model.md sec. 3.8.3): change the pitch or the speed, or "
            "use --coupling none for the motion in vacuo"
        )


def _budget(result) -> dict:
    """The JSON keys of the energy budget of one wing [W] and the coupled solve's flags."""
    return {
        "tip_deflection_m": float(result.tip_deflection),
        "power_actuator_w": float(result.power_actuator),
        "power_structural_w": float(result.power_structural),
        "power_aeroelastic_w": float(result.power_aeroelastic),
        "coupling_iterations": int(result.coupling_iterations),
    }


def cmd_performance(args: argparse.Namespace) -> int:
    """Cycle-mean lift, thrust and power of one species' wing (default material and aero)."""
    from ipmc.physics.wing import performance

    choice = cli_wing.resolve_wing(args)  # the wing and the operating point, checked first
    if args.method == "uvlm":
        return _uvlm_performance(args, choice)
    given = [n for n in UVLM_OPTIONS if getattr(args, n) is not None]
    given += ["kinematics"] * (args.kinematics is not None)
    given += ["no_time_extrapolation"] * args.no_time_extrapolation
    given += ["force"] * args.force
    if given:
        raise ValueError(
            f"--{given[0].replace('_', '-')} applies to --method uvlm only, got --method "
            f"{args.method}"
        )

    result = performance(
        choice.wing,
        IPMC(),
        pitch=units.deg_to_rad(args.pitch),
        speed=args.speed,
        voltage=args.voltage,
        method=args.method,
        n_phase=args.n_phase,
        n_strips=args.n_strips,
        n_modes=args.n_modes,
        coupling=args.coupling,
    )
    # the domain first: far outside it (e.g. 1e-9 m/s) the coupled solve need not converge,
    # and the bound is the cause to name
    cli_validity.inside_or_refuse(args, choice.wing, result, args.method)
    _coupled_or_refuse(result, args.coupling)
    lift = float(result.lift)
    payload = {
        "species": args.species,
        **choice.payload(),
        "voltage_v": args.voltage,
        "pitch_deg": args.pitch,
        "speed_m_s": args.speed,
        "method": args.method,
        "coupling": args.coupling,
        "operating_frequency_hz": float(result.frequency),
        "flapping_angle_deg": float(units.rad_to_deg(result.flapping_angle)),
        "lift_n": lift,
        "lift_gf": float(units.newton_to_gram_force(lift)),
        "thrust_n": float(result.thrust),
        "power_w": float(result.power),
        "efficiency": _finite_or_none(result.efficiency),
        "wing_mass_kg": float(result.wing_mass),
        "net_lift_pair_gf": float(units.newton_to_gram_force(result.net_lift_pair)),
        "attached_fraction": float(result.attached_fraction),
        **_budget(result),
    }
    efficiency = payload["efficiency"]
    motion = "in air (two-way coupling)" if args.coupling == "aeroelastic" else "in vacuo (seed)"
    lines = [
        *choice.lines(),
        f"voltage, pitch, speed   {args.voltage:g} V, {args.pitch:g} deg, {args.speed:g} m/s",
        f"method                  {args.method}, motion {motion}",
        f"operating frequency     {payload['operating_frequency_hz']:.6g} Hz",
        f"flapping angle          {payload['flapping_angle_deg']:.4g} deg "
        f"(tip deflection {payload['tip_deflection_m'] * 1e3:.4g} mm)",
        f"mean lift (one wing)    {lift:.6g} N = {payload['lift_gf']:.4g} gf",
        f"mean thrust (one wing)  {payload['thrust_n']:.6g} N",
        f"mean power (one wing)   {payload['power_w']:.6g} W",
        "efficiency              "
        + ("n/a (thrust or power <= 0)" if efficiency is None else f"{efficiency:.4g}"),
        f"wing mass               {payload['wing_mass_kg'] * 1e6:.4g} mg",
        f"net lift of a pair      {payload['net_lift_pair_gf']:.4g} gf",
        f"attached flow           {100 * payload['attached_fraction']:.3g} % of the cycle",
        f"energy budget (one wing) actuator {payload['power_actuator_w']:.5g} W = material "
        f"{payload['power_structural_w']:.5g} W + air {payload['power_aeroelastic_w']:.5g} W",
    ]
    emit(payload, lines, args.json)
    return 0


def _loads(result, lift_key="lift") -> dict:
    """The JSON keys of one fidelity's cycle means (per wing, SI)."""
    lift = float(getattr(result, lift_key))
    return {
        "lift_n": lift,
        "lift_gf": float(units.newton_to_gram_force(lift)),
        "thrust_n": float(result.thrust),
        "power_w": float(result.power),
        "efficiency": _finite_or_none(result.efficiency),
        "net_lift_pair_gf": float(units.newton_to_gram_force(result.net_lift_pair)),
    }


def _uvlm_performance(args: argparse.Namespace, choice: cli_wing.WingChoice) -> int:
    """``ipmc performance --method uvlm``: one UVLM run beside its strip counterpart."""
    import time

    from ipmc.physics import uvlm
    from ipmc.physics.wing import performance

    kinematics = args.kinematics or "rigid"
    settings = {n: getattr(args, n) or uvlm.DEFAULTS[n] for n in UVLM_OPTIONS}
    settings["time_extrapolation"] = not args.no_time_extrapolation
    estimate = uvlm_cost_or_refuse(settings, args.force)
    wing, pitch = choice.wing, units.deg_to_rad(args.pitch)
    start = time.perf_counter()
    method = "section75" if kinematics == "rigid" else "strip"
    strip = performance(
        wing, IPMC(), pitch=pitch, speed=args.speed, voltage=args.voltage, method=method,
        n_phase=args.n_phase, n_strips=args.n_strips, n_modes=args.n_modes,
        coupling=args.coupling,
    )  # fmt: skip
    cli_validity.inside_or_refuse(args, choice.wing, strip, method)  # before the UVLM
    _coupled_or_refuse(strip, args.coupling)
    r = uvlm.uvlm_performance(
        wing, IPMC(), pitch=pitch, speed=args.speed, voltage=args.voltage,
        kinematics=kinematics, n_modes=args.n_modes, coupling=args.coupling, **settings,
    )  # fmt: skip
    run_time = time.perf_counter() - start
    payload = {
        "species": args.species,
        **choice.payload(),
        "voltage_v": args.voltage,
        "pitch_deg": args.pitch,
        "speed_m_s": args.speed,
        "method": "uvlm",
        "coupling": args.coupling,
        "kinematics": kinematics,
        "uvlm_settings": settings,
        "operating_frequency_hz": float(r.frequency),
        "flapping_angle_deg": float(units.rad_to_deg(r.flapping_angle)),
        **_loads(r),
        "lift_inviscid_n": r.lift_inviscid,
        "thrust_inviscid_n": r.thrust_inviscid,
        "wing_mass_kg": r.wing_mass,
        "run_time_s": run_time,
        "estimated_run_time_s": estimate,
        "import_time_s": float(r.timings.get("import", 0.0)),
        "strip": {
            "method": method,
            **_loads(strip),
            "attached_fraction": float(strip.attached_fraction),
        },
    }
    rows = [("mean lift (one wing)", "lift_n", "N"), ("mean thrust (one wing)", "thrust_n", "N"),
            ("mean power (one wing)", "power_w", "W")]  # fmt: skip
    lines = [
        *choice.lines(),
        f"voltage, pitch, speed   {args.voltage:g} V, {args.pitch:g} deg, {args.speed:g} m/s",
        f"method                  uvlm, {kinematics} kinematics; beside strip theory ({method})",
        "discretisation          "
        f"{settings['n_chordwise']} x {settings['n_spanwise']} panels per wing, "
        f"{settings['steps_per_cycle']} steps per cycle, {settings['n_cycles']} cycles"
        + (", time-step extrapolation" if settings["time_extrapolation"] else ""),
        f"operating frequency     {payload['operating_frequency_hz']:.6g} Hz",
        f"flapping angle          {payload['flapping_angle_deg']:.4g} deg",
        f"{'':24s}{'UVLM':>13s} {'strip':>13s} {'UVLM/strip':>11s}",
        *(
            f"{label:24s}{payload[key]:13.5g} {payload['strip'][key]:13.5g} "
            f"{payload[key] / payload['strip'][key]:11.4g}  {unit}"
            for label, key, unit in rows
        ),
        f"{'net lift of a pair':24s}{payload['net_lift_pair_gf']:13.5g} "
        f"{payload['strip']['net_lift_pair_gf']:13.5g} {'':11s}  gf",
        f"strip flow attached     {100 * payload['strip']['attached_fraction']:.3g} % of the cycle"
        + ("" if payload["strip"]["attached_fraction"] >= 1 - 1e-9 else
           " (separated: the UVLM, attached flow, is a bound there)"),
        f"UVLM run time           {run_time:.2f} s (PteraSoftware's import: "
        f"{payload['import_time_s']:.2f} s of it; estimated {estimate:.3g} CPU s)",
    ]  # fmt: skip
    emit(payload, lines, args.json)
    return 0


# --------------------------------------------------------------------------------------------
# reproduce (ipmc.analysis.reproduction)


def _add_reproduce_arguments(parser: argparse.ArgumentParser) -> None:
    from ipmc.physics.wing import METHODS

    parser.add_argument(
        "--method",
        choices=METHODS,
        default="section75",
        help="span integration (default: %(default)s)",
    )
    _add_json_flag(parser)


def cmd_reproduce(args: argparse.Namespace) -> int:
    """The seed's three-species comparison: every seed number beside the project's."""
    from dataclasses import asdict

    from ipmc.analysis.reproduction import NOTE_THRESHOLD, format_table, reproduce
    from ipmc.seed import SweepSettings

    rows = reproduce(method=args.method)
    payload = {
        "method": args.method,
        "note_threshold": NOTE_THRESHOLD,
        "sweeps": asdict(SweepSettings()),
        "rows": [{**row, "ratio": _finite_or_none(row["ratio"])} for row in rows],
    }
    lines = [
        f"The seed's comparison (model.md sec. 5), method {args.method}, project defaults;",
        f"a note explains every row that differs by more than {100 * NOTE_THRESHOLD:.0f} %.",
        "",
        *format_table(rows),
    ]
    emit(payload, lines, args.json)
    return 0


# --------------------------------------------------------------------------------------------
# registry and entry point


@dataclass(frozen=True)
class Subcommand:
    """One ``ipmc`` subcommand: its name, one-line help, options and handler."""

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


SUBCOMMANDS: tuple[Subcommand, ...] = (
    Subcommand("species", "list the seed's wing geometries", _add_species_arguments, cmd_species),
    Subcommand(
        "peak",
        "first-mode resonance of a species' wing: frequency, tip deflection, flapping angle",
        _add_peak_arguments,
        cmd_peak,
    ),
    Subcommand(
        "performance",
        "cycle-mean lift, thrust, power and net lift of a species' wing: DeLaurier strip "
        "theory, or PteraSoftware's UVLM beside it (--method uvlm)",
        _add_performance_arguments,
        cmd_performance,
    ),
    Subcommand(
        "reproduce",
        "the seed's three-species comparison, every seed number beside the project's",
        _add_reproduce_arguments,
        cmd_reproduce,
    ),
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one subparser per entry of :data:`SUBCOMMANDS`."""
    parser = Parser(
        prog="ipmc", description="IPMC flapping-wing model (seed: Mukherjee & Ganguli)."
    )
    parser.add_argument("--version", action="version", version=f"ipmc {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in SUBCOMMANDS:
        child = sub.add_parser(command.name, help=command.help, description=command.help)
        command.add_arguments(child)
        child.set_defaults(handler=command.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``ipmc`` command; return the exit status.

    0 on success, 2 for invalid input (argparse's usage errors and a ValueError of the model),
    1 for a non-finite result (:class:`NonFiniteResult`) or a closed output pipe.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status = args.handler(args)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
    except BrokenPipeError:
        _discard_stdout()
        return 1
    except NonFiniteResult as exc:
        parser.exit(1, f"ipmc {args.command}: error: {exc}\n")
    except ValueError as exc:
        parser.exit(2, f"ipmc {args.command}: error: {exc}\n")
    return status


def _discard_stdout() -> None:
    """Point stdout at devnull after a BrokenPipeError, so that the interpreter's own flush at
    exit does not raise again (docs.python.org, library/signal, "Note on SIGPIPE")."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # not a real file (e.g. captured in tests)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
