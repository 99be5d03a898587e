"""Benchmark and convergence study of the UVLM tier, ``ipmc.physics.uvlm`` (PteraSoftware).

Run as ``.venv/bin/python benchmarks/bench_uvlm.py [--part timing|split|convergence|ratios|all]
[--threads N] [--json FILE]`` on an idle machine (the times are wall times of one process).

- ``timing``: one run at the defaults (Anax, 1 V, 6.5 deg, 3 m/s, rigid): in a fresh process
  with an empty numba cache (JIT compilation included), in a fresh process with a warm cache,
  and warm in this process; the issue's reference case (12 x 6 panels, 40 steps, 3 cycles)
  warm; the import of PteraSoftware.
- ``split``: where the time of one run goes: building the geometry and movement of every step,
  the solver's steps (a fixed cost per step plus a cost growing with the wake), the loads; and
  the run time against the wake length kept (``wake_chords``) and the numba threads.
- ``convergence``: at the species' operating points (Anax 53 x 12, Aeshna 40 x 10, Sympetrum
  67 x 6.6 mm; 1 V, 6.5 deg, 3 and 5 m/s; rigid kinematics) each discretisation parameter is
  refined one at a time from a baseline (the defaults, then the cheapest settings found), and
  the table gives the relative change of the lift, of the net thrust and of the flapping thrust
  increment ``dT = T(1 V) - T(0 V)`` (all inviscid) to the next refinement. Criteria: lift
  within 1 %, thrust within 3 %.
- ``ratios``: UVLM / strip-model ratios of the inviscid lift and of ``dT`` at the defaults, both
  kinematics (rigid vs section75, elastic vs strip), with the strip model's stall on (as its
  defaults) and off, and the strip model's attached fraction.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

from ipmc.physics import uvlm, uvlm_lattice
from ipmc.physics.aero import AeroParams
from ipmc.physics.material import IPMC
from ipmc.seed import DRAGONFLIES, SPECIES

PITCH = math.radians(6.5)
SPEEDS = (3.0, 5.0)
LADDER = {
    "n_chordwise": (3, 4, 6, 8, 12),
    "n_spanwise": (4, 6, 8, 12, 16),
    "steps_per_cycle": (16, 24, 32, 48, 64, 96),
    "n_cycles": (1, 2, 3, 4),
}
CRITERIA = {"lift": 0.01, "thrust": 0.03}
REFERENCE_CASE = {
    "n_chordwise": 12,
    "n_spanwise": 6,
    "steps_per_cycle": 40,
    "n_cycles": 3,
    "time_extrapolation": False,
}
CHEAP_CANDIDATES = ({"n_chordwise": 3, "n_spanwise": 6, "steps_per_cycle": 24, "n_cycles": 2},)

_CACHE: dict = {}


def run(species, speed, voltage, settings, kinematics="rigid", threads=1):
    """Inviscid UVLM means (lift, thrust, power, wall time), memoised per configuration."""
    key = (species, speed, voltage, kinematics, tuple(sorted(settings.items())), threads)
    if key not in _CACHE:
        start = time.perf_counter()
        r = uvlm.uvlm_performance(
            SPECIES[species],
            IPMC(),
            pitch=PITCH,
            speed=speed,
            voltage=voltage,
            kinematics=kinematics,
            threads=threads,
            **settings,
        )
        _CACHE[key] = {
            "lift": r.lift_inviscid,
            "thrust": r.thrust_inviscid,
            "power": r.power_inviscid,
            "time": time.perf_counter() - start,
            "timings": r.timings,
        }
    return _CACHE[key]


def settings_of(**changes):
    return {**uvlm.DEFAULTS, **changes}


def refine(settings, name):
    """``settings`` with ``name`` at the next value of its ladder (None at the ladder's end)."""
    ladder = LADDER[name]
    larger = [v for v in ladder if v > settings[name]]
    return {**settings, name: larger[0]} if larger else None


# --------------------------------------------------------------------------------------------
# timing


_CHILD = """
import json, math, sys, time
t0 = time.perf_counter()
from ipmc.physics import uvlm, uvlm_lattice
from ipmc.physics.material import IPMC
from ipmc.seed import SPECIES
r = uvlm.uvlm_performance(SPECIES["anax_parthenope_julius"], IPMC(), pitch=math.radians(6.5),
                          speed=3.0, threads=int(sys.argv[1]))
print(json.dumps({"total": time.perf_counter() - t0, "timings": r.timings}))
"""


def _child(cache_dir, threads):
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, str(threads)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def part_timing(threads):
    print("== timing (Anax 53 x 12 mm, 1 V, 6.5 deg, 3 m/s, rigid) ==")
    print(f"defaults {uvlm.DEFAULTS}, threads {threads}")
    with tempfile.TemporaryDirectory() as cache:
        cold = _child(cache, threads)
        warm = _child(cache, threads)
    for label, r in (("fresh process, empty numba cache", cold), ("fresh process, warm", warm)):
        t = r["timings"]
        print(
            f"  {label:34s} total {r['total']:6.2f} s  (import ipmc.physics.uvlm + "
            f"PteraSoftware {t['import']:.2f}, build {t['build']:.2f}, solve {t['solve']:.2f}, "
            f"loads {t['loads']:.2f})"
        )
    timed = {}
    for label, settings in (
        ("defaults", settings_of()),
        ("cheapest", settings_of(**CHEAP_CANDIDATES[0])),
        ("reference", settings_of(**REFERENCE_CASE)),
    ):
        best = math.inf
        for _ in range(2):  # best of two warm runs in this process
            _CACHE.clear()
            best = min(
                best, run("anax_parthenope_julius", 3.0, 1.0, settings, threads=threads)["time"]
            )
        timed[label] = best
        print(f"  warm, in-process, best of 2: {label:9s} {best:6.2f} s  {settings}")
    return {"cold": cold, "warm": warm, **timed}


# --------------------------------------------------------------------------------------------
# split


def _step_times(settings, threads):
    """Per-step wall times of the solver (timing wrappers around two of its methods)."""
    cls = uvlm_lattice._pterasoftware()[0].unsteady_ring_vortex_lattice_method
    solver_cls = cls.UnsteadyRingVortexLatticeMethodSolver
    originals = {
        name: getattr(solver_cls, name)
        for name in ("_evaluate_step_aerodynamics", "_populate_next_airplanes_wake")
    }
    times = {name: [] for name in originals}

    def wrap(name):
        def timed(self, *args, **kwargs):
            start = time.perf_counter()
            out = originals[name](self, *args, **kwargs)
            times[name].append(time.perf_counter() - start)
            return out

        return timed

    try:
        for name in originals:
            setattr(solver_cls, name, wrap(name))
        _CACHE.clear()
        r = run("anax_parthenope_julius", 3.0, 1.0, settings, threads=threads)
    finally:
        for name, fn in originals.items():
            setattr(solver_cls, name, fn)
    return r, times


def part_split(threads):
    print("\n== time split of one run (Anax, 3 m/s, rigid) ==")
    out = {}
    for label, settings in (
        ("defaults", settings_of()),
        ("reference", settings_of(**REFERENCE_CASE)),
    ):
        r, times = _step_times(settings, threads)
        steps = times["_evaluate_step_aerodynamics"]
        n = len(steps)
        first, last = sum(steps[: n // 4]) / (n // 4), sum(steps[-(n // 4) :]) / (n // 4)
        t = r["timings"]
        print(
            f"  {label}: {settings}\n    build (geometry + movement of {n} steps) "
            f"{t['build']:.2f} s,"
            f" solve {t['solve']:.2f} s = steps {sum(steps):.2f} s + wake shedding "
            f"{sum(times['_populate_next_airplanes_wake']):.2f} s, loads {t['loads']:.3f} s\n"
            f"    mean step time: first quarter {1e3 * first:.1f} ms, last quarter "
            f"{1e3 * last:.1f} ms (the growth is the wake's share)"
        )
        out[label] = {"timings": t, "first_quarter_step": first, "last_quarter_step": last}
    for wake in (None, 30.0, 15.0):
        _CACHE.clear()
        r = run("anax_parthenope_julius", 3.0, 1.0, settings_of(wake_chords=wake), threads=threads)
        print(
            f"  wake_chords={wake}: {r['time']:.2f} s, lift {r['lift']:.5e}, "
            f"thrust {r['thrust']:.4e}"
        )
        out[f"wake_{wake}"] = r["time"]
    for n in sorted({1, min(2, os.cpu_count() or 1)}):
        _CACHE.clear()
        r = run("anax_parthenope_julius", 3.0, 1.0, settings_of(**REFERENCE_CASE), threads=n)
        print(f"  threads={n} (reference case): {r['time']:.2f} s")
        out[f"threads_{n}"] = r["time"]
    return out


# --------------------------------------------------------------------------------------------
# convergence


def _increment(species, speed, settings):
    flap = run(species, speed, 1.0, settings)
    static = run(species, speed, 0.0, settings)
    return flap["lift"], flap["thrust"], flap["thrust"] - static["thrust"], flap["time"]


def convergence_table(baseline):
    """Rows (point, parameter, base -> next, relative changes) and whether all pass."""
    rows, ok = [], True
    for species in DRAGONFLIES:
        for speed in SPEEDS:
            base = _increment(species, speed, baseline)
            for name in LADDER:
                finer = refine(baseline, name)
                if finer is None:
                    continue
                new = _increment(species, speed, finer)
                rel = [abs(new[i] / base[i] - 1.0) for i in range(3)]
                passed = rel[0] <= CRITERIA["lift"] and rel[2] <= CRITERIA["thrust"]
                if name != "n_chordwise":  # its lift drift is the library's core: core_check
                    ok &= passed
                rows.append(
                    {
                        "species": species,
                        "speed": speed,
                        "parameter": name,
                        "from": baseline[name],
                        "to": finer[name],
                        "lift": base[0],
                        "thrust": base[1],
                        "thrust_increment": base[2],
                        "d_lift": rel[0],
                        "d_thrust": rel[1],
                        "d_increment": rel[2],
                        "time": base[3],
                        "pass": passed,
                    }
                )
    return rows, ok


def print_table(rows):
    print(
        f"  {'species':24s} {'U':>4s} {'parameter':16s} {'step':>8s} {'lift [N]':>10s} "
        f"{'dT [N]':>10s} {'d lift':>7s} {'d T':>7s} {'d dT':>7s} {'run s':>6s}"
    )
    for r in rows:
        print(
            f"  {r['species']:24s} {r['speed']:4.1f} {r['parameter']:16s} "
            f"{r['from']:>3d}->{r['to']:<4d} {r['lift']:10.4e} {r['thrust_increment']:10.3e} "
            f"{100 * r['d_lift']:6.2f}% {100 * r['d_thrust']:6.2f}% {100 * r['d_increment']:6.2f}%"
            f" {r['time']:6.2f}{'' if r['pass'] else '  FAIL'}"
            f"{' (core)' if not r['pass'] and r['parameter'] == 'n_chordwise' else ''}"
        )


def core_check():
    """Steady lift of the unsteady solver (0 V) over PteraSoftware's steady ring solver (no
    vortex core) on the same lattice, against the chordwise panels: the unsteady solver's bound
    vortices carry a fixed core of 3 % of the chord, which grows relative to the panels."""
    ps, _ = uvlm_lattice._pterasoftware()
    from pterasoftware import steady_ring_vortex_lattice_method as srvlm

    wing = SPECIES["anax_parthenope_julius"]
    print("\n== chordwise panels: unsteady (0 V) / steady solver lift, Anax, 3 m/s ==")
    out = {}
    for n_chordwise in LADDER["n_chordwise"][:4]:
        stations = uvlm_lattice.span_stations(wing.length, uvlm.DEFAULTS["n_spanwise"])
        airplane = uvlm_lattice._airplane(ps, wing.width, stations, n_chordwise)
        op = ps.operating_point.OperatingPoint(vCg__E=3.0, alpha=math.degrees(PITCH), beta=0.0)
        problem = ps.problems.SteadyProblem(airplanes=[airplane], operating_point=op)
        srvlm.SteadyRingVortexLatticeMethodSolver(problem).run()
        forces = [sum(p.forces_W for p in w.panels.ravel()) for w in airplane.wings]
        steady = -0.5 * (forces[0][2] + forces[1][2])
        unsteady = run("anax_parthenope_julius", 3.0, 0.0, settings_of(n_chordwise=n_chordwise))
        out[n_chordwise] = {"steady": steady, "unsteady": unsteady["lift"]}
        print(
            f"  n_chordwise {n_chordwise:2d}: steady solver {steady:.5e} N, unsteady "
            f"{unsteady['lift']:.5e} N, ratio {unsteady['lift'] / steady:.4f}"
        )
    return out


def part_convergence():
    out = {"core_check": core_check()}
    for label, baseline in [("defaults", settings_of())] + [
        (f"candidate {i}", settings_of(**c)) for i, c in enumerate(CHEAP_CANDIDATES)
    ]:
        print(f"\n== convergence from {label}: {baseline} ==")
        rows, ok = convergence_table(baseline)
        print_table(rows)
        times = [r["time"] for r in rows if r["parameter"] == "n_chordwise"]
        print(
            f"  criteria (lift {100 * CRITERIA['lift']:.0f} %, thrust increment "
            f"{100 * CRITERIA['thrust']:.0f} %) for n_spanwise, steps_per_cycle, n_cycles: "
            f"{'met' if ok else 'NOT met'}; run time at the 6 points "
            f"{min(times):.2f}-{max(times):.2f} s"
        )
        out[label] = {"settings": baseline, "rows": rows, "criteria_met": ok}
    return out


# --------------------------------------------------------------------------------------------
# ratios


def part_ratios():
    print("\n== UVLM / strip model at the defaults (inviscid; dT = T(1 V) - T(0 V)) ==")
    print(
        f"  {'species':24s} {'U':>4s} {'kinematics':10s} {'L ratio':>8s} {'dT ratio':>9s} "
        f"{'strip attached':>14s} {'dT ratio, no stall':>18s}"
    )
    out = []
    for species in DRAGONFLIES:
        for speed in SPEEDS:
            for kinematics in uvlm.KINEMATICS:
                flap = run(species, speed, 1.0, settings_of(), kinematics)
                static = run(species, speed, 0.0, settings_of(), kinematics)
                row = {"species": species, "speed": speed, "kinematics": kinematics}
                for label, aero in (
                    ("stall", AeroParams()),
                    ("no_stall", AeroParams(stall_angle_max=math.inf)),
                ):
                    strip = {
                        v: uvlm.strip_inviscid(
                            SPECIES[species], IPMC(), pitch=PITCH, speed=speed, voltage=v,
                            kinematics=kinematics, aero=aero,
                        )
                        for v in (1.0, 0.0)
                    }  # fmt: skip
                    d_strip = float(strip[1.0].thrust - strip[0.0].thrust)
                    row[label] = {
                        "lift_ratio": flap["lift"] / float(strip[1.0].lift),
                        "increment_ratio": (flap["thrust"] - static["thrust"]) / d_strip,
                        "attached": float(strip[1.0].attached_fraction),
                    }
                print(
                    f"  {species:24s} {speed:4.1f} {kinematics:10s} "
                    f"{row['stall']['lift_ratio']:8.3f} {row['stall']['increment_ratio']:9.3f} "
                    f"{row['stall']['attached']:14.3f} {row['no_stall']['increment_ratio']:18.3f}"
                )
                out.append(row)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--part", choices=("timing", "split", "convergence", "ratios", "all"), default="all"
    )
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--json", help="write the numbers to this file")
    args = parser.parse_args(argv)
    print(f"load average at start: {os.getloadavg()}")
    results = {}
    parts = ("timing", "split", "convergence", "ratios") if args.part == "all" else (args.part,)
    for part in parts:
        if part == "timing":
            results[part] = part_timing(args.threads)
        elif part == "split":
            results[part] = part_split(args.threads)
        elif part == "convergence":
            results[part] = part_convergence()
        else:
            results[part] = part_ratios()
    print(f"load average at end: {os.getloadavg()}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1, default=str)


if __name__ == "__main__":
    main()
