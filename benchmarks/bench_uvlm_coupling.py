"""The wing's motion in air with the UVLM's loads beside the coupled strip motion.

Run as ``.venv/bin/python benchmarks/bench_uvlm_coupling.py [--steps-per-cycle N]
[--relaxation aitken|none] [--tolerance T] [--species NAME ...] [--json FILE]`` (one process,
one thread; the wall times depend on the machine's load, which is printed).

At each species' operating points (seed wings, default material, 1 V, 6.5 deg; the seed's
speed of max lift, Aeshna 7.1, Anax 5.1, Sympetrum 4.0 m/s, and 3 m/s),
:func:`ipmc.physics.uvlm_coupling.uvlm_coupled_motion` iterates the modal equations with the
UVLM's loads (the UVLM discretisation of ``ipmc.physics.uvlm_lattice.DEFAULTS`` unless
``--steps-per-cycle`` is given) from the coupled strip motion
(``ipmc.physics.aeroelastic.coupled_operating_point``) to a fixed point, at the strip motion's
phase resonance. Tables:

- the fixed point beside the strip motion: tip amplitude and flapping angle of both, their
  ratio, the input powers (strip on its motion; UVLM on the strip motion, i.e. the first
  evaluation; UVLM at the fixed point), the energy budget's residual, the first mode's offset
  from quadrature, the UVLM evaluations and PteraSoftware runs, the wall time;
- per iteration: the tip amplitude the UVLM ran on, the lattice's input power, the change of
  the tip amplitude to the next iterate, the relaxation factor;
- the energy budget at the fixed point: actuator, material, the generalized forces' input
  power, and the lattice's own input power (they differ by the time stepping's error).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

from ipmc.physics import uvlm_lattice
from ipmc.physics.material import IPMC
from ipmc.physics.uvlm_coupling import RELAXATIONS, uvlm_coupled_motion
from ipmc.seed import DRAGONFLIES, SPECIES, SPECIES_LABELS, seed_value

PITCH = math.radians(6.5)
VOLTAGE = 1.0
SLOW = 3.0


def max_lift_speeds():
    """The seed's speed of max lift per species [m/s] (``ipmc.seed.SEED_VALUES``)."""
    return {species: seed_value("speed of max lift", species) for species in DRAGONFLIES}


def point(species, speed, settings):
    r = uvlm_coupled_motion(
        SPECIES[species], IPMC(), pitch=PITCH, speed=speed, voltage=VOLTAGE, **settings
    )
    strip = r.strip
    return {
        "species": species,
        "speed_m_s": speed,
        "frequency_hz": r.frequency,
        "strip_tip_m": abs(complex(strip.tip_deflection)),
        "strip_angle_deg": math.degrees(r.strip_flapping_angle),
        "uvlm_tip_m": abs(r.tip_deflection),
        "uvlm_angle_deg": math.degrees(r.flapping_angle),
        "strip_power_w": float(strip.power_aerodynamic),
        "strip_power_actuator_w": float(strip.power_actuator),
        "uvlm_power_on_strip_motion_w": r.iterations[0].power_uvlm,
        "uvlm_power_w": r.power_uvlm,
        "power_actuator_w": r.power_actuator,
        "power_structural_w": r.power_structural,
        "power_aerodynamic_w": r.power_aerodynamic,
        "budget_residual": r.budget_residual,
        "quadrature_offset_deg": math.degrees(r.quadrature_offset),
        "evaluations": len(r.iterations),
        "uvlm_runs": r.uvlm_runs,
        "converged": r.converged,
        "wall_s": r.run_time,
        "iterations": [
            {
                "tip_m": it.tip_amplitude,
                "power_uvlm_w": it.power_uvlm,
                "power_aerodynamic_w": it.power_aerodynamic,
                "change": it.change,
                "relaxation": [it.relaxation.real, it.relaxation.imag],
                "run_time_s": it.run_time,
            }
            for it in r.iterations
        ],
    }


def print_tables(rows):
    print("\nThe fixed point beside the coupled strip motion (1 V, 6.5 deg)")
    print(
        "| species | speed [m/s] | f [Hz] | strip tip [mm] | strip angle [deg] | UVLM tip [mm] "
        "| UVLM angle [deg] | UVLM / strip tip | P strip [W] | P UVLM on strip motion [W] "
        "| ratio | P UVLM at fixed point [W] | budget residual | quadrature offset [deg] "
        "| evaluations / runs | wall [s] |"
    )
    print("|---" * 16 + "|")
    for r in rows:
        print(
            f"| {SPECIES_LABELS[r['species']]} | {r['speed_m_s']:.1f} | {r['frequency_hz']:.3f} "
            f"| {1e3 * r['strip_tip_m']:.4f} | {r['strip_angle_deg']:.3f} "
            f"| {1e3 * r['uvlm_tip_m']:.4f} | {r['uvlm_angle_deg']:.3f} "
            f"| {r['uvlm_tip_m'] / r['strip_tip_m']:.3f} | {r['strip_power_w']:.4e} "
            f"| {r['uvlm_power_on_strip_motion_w']:.4e} "
            f"| {r['uvlm_power_on_strip_motion_w'] / r['strip_power_w']:.3f} "
            f"| {r['uvlm_power_w']:.4e} | {r['budget_residual']:.1e} "
            f"| {r['quadrature_offset_deg']:.2f} | {r['evaluations']} / {r['uvlm_runs']} "
            f"| {r['wall_s']:.1f} |" + ("" if r["converged"] else " NOT CONVERGED")
        )
    print("\nPer iteration: the motion the UVLM ran on")
    print("| species | speed [m/s] | n | tip [mm] | P UVLM [W] | change to next | relaxation |")
    print("|---" * 7 + "|")
    for r in rows:
        for n, it in enumerate(r["iterations"]):
            relax = complex(*it["relaxation"])
            print(
                f"| {SPECIES_LABELS[r['species']]} | {r['speed_m_s']:.1f} | {n} "
                f"| {1e3 * it['tip_m']:.4f} | {it['power_uvlm_w']:.4e} | {it['change']:.2e} "
                f"| {relax.real:.3f}{relax.imag:+.3f}j |"
            )
    print("\nEnergy budget at the fixed point [W] (actuator = material + aerodynamic)")
    print(
        "| species | speed [m/s] | actuator | material | aerodynamic (generalized forces) "
        "| residual | UVLM lattice's own | lattice / generalized |"
    )
    print("|---" * 8 + "|")
    for r in rows:
        print(
            f"| {SPECIES_LABELS[r['species']]} | {r['speed_m_s']:.1f} "
            f"| {r['power_actuator_w']:.4e} | {r['power_structural_w']:.4e} "
            f"| {r['power_aerodynamic_w']:.4e} | {r['budget_residual']:.1e} "
            f"| {r['uvlm_power_w']:.4e} | {r['uvlm_power_w'] / r['power_aerodynamic_w']:.4f} |"
        )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps-per-cycle", type=int, default=None)
    parser.add_argument("--relaxation", choices=RELAXATIONS, default="aitken")
    parser.add_argument("--tolerance", type=float, default=0.01)
    parser.add_argument("--species", nargs="+", choices=DRAGONFLIES, default=list(DRAGONFLIES))
    parser.add_argument("--json", default=None, help="also write the rows to this file")
    args = parser.parse_args()
    settings = {"relaxation": args.relaxation, "tolerance": args.tolerance}
    if args.steps_per_cycle is not None:
        settings["steps_per_cycle"] = args.steps_per_cycle
    lattice = {
        **uvlm_lattice.DEFAULTS,
        **{k: v for k, v in settings.items() if k in uvlm_lattice.DEFAULTS},
    }
    print(
        f"UVLM discretisation: {lattice}; relaxation {args.relaxation}, tolerance {args.tolerance}"
    )
    print(f"load average at start: {os.getloadavg()}")
    speeds = max_lift_speeds()
    rows = []
    start = time.perf_counter()
    for species in args.species:
        for speed in (speeds[species], SLOW):
            rows.append(point(species, speed, settings))
            r = rows[-1]
            print(
                f"{species} {speed} m/s: {len(r['iterations'])} evaluations, {r['wall_s']:.1f} s",
                flush=True,
            )
    print(f"total wall time {time.perf_counter() - start:.1f} s; load average {os.getloadavg()}")
    print_tables(rows)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump({"settings": {**lattice, **settings}, "rows": rows}, handle, indent=1)


if __name__ == "__main__":
    main()
