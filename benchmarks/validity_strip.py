"""Where the strip theory and the UVLM part ways: the check of docs/validity.md's bounds.

Run as ``.venv/bin/python benchmarks/validity_strip.py [--part lines|convergence|aspect|box|all]``
(``all``: about 110 UVLM runs, about 10 CPU minutes on one core; ``lines`` about 70 runs and
4 minutes; ``aspect`` runs only PteraSoftware's steady solver, ``box`` no lattice at all).

- ``lines``: along lines that cross the ``hd/U`` bound, the strip theory's inviscid
  counterpart (``ipmc.physics.uvlm.strip_inviscid``, no stall: the UVLM has none) beside the
  UVLM (``uvlm_performance``, default discretisation), elastic kinematics against ``strip`` and
  rigid against ``section75``: the three species and two corners of the design box of
  ``config/config.yaml`` at decreasing speed with the motion in air (``coupling="aeroelastic"``),
  and Anax with the motion in vacuo (fixed, ``coupling="none"``). Per point: the UVLM/strip
  ratios of the mean lift, of the flapping thrust increment ``dT = T(v) - T(0 V)`` and of the
  input power, each beside its value in the theory's own limit at the same speed and wing (the
  reference: the steady lift ratio at 0 V; ``dT`` and power at a small amplitude,
  ``hd/U = REFERENCE_RATIO``, at zero pitch, where ``T(0 V) = 0`` exactly), the departure
  ``ratio / reference - 1``, and per line the ``hd/U`` at which the largest departure first
  passes ``ipmc.physics.validity.TOLERANCE`` (linear interpolation). Each point is three runs:
  the point, its 0 V state and its reference.
- ``convergence`` (runs ``lines`` first): each method's lowest-crossing line again with twice
  the steps per cycle (the refinement that moves the departures most) and its crossing there;
  the first point beyond it with 12 spanwise panels and with 3 cycles; the small-amplitude
  ratios at the highest reduced frequency of the lines with each refined.
- ``aspect``: the steady lift of PteraSoftware's steady ring-vortex solver on the UVLM tier's
  lattice over the strip theory's, against the aspect ratio (8 to 64 spanwise panels), and its
  departure from the limit ``AR -> inf``.
- ``box``: the coupled motion at a uniform sample of the design box and at its lower speed
  bound, and the fraction of points each bound excludes (``ipmc.physics.validity``).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core, set before numpy is imported

import argparse
import itertools
import math
import time
from pathlib import Path

import numpy as np
import yaml

from ipmc.physics import uvlm, uvlm_lattice, validity
from ipmc.physics.aero import AeroParams
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.wing import performance
from ipmc.seed import DRAGONFLIES, SPECIES

CONFIG = Path(__file__).resolve().parents[1] / "config" / "config.yaml"
PITCH = math.radians(6.5)  # the seed's cruise pitch
REFERENCE_RATIO = 0.05  # hd/U of the small-amplitude reference runs
NO_STALL = AeroParams(stall_angle_max=math.inf)  # attached flow throughout, as the UVLM
LOW_AR = "low AR, high k (20 x 15 x 0.2 mm)"
SLENDER = "slender, low k (80 x 4 x 0.2 mm)"
DESIGNS = {  # two corners of the design box (length, width, thickness [m]), with their voltage
    LOW_AR: (Wing(0.020, 0.015, 2e-4), 7.0),
    SLENDER: (Wing(0.080, 0.004, 2e-4), 1.0),
}
SPECIES_SPEEDS = (0.5, 0.25, 0.12)  # [m/s] hd/U from about 0.3 to 3.5 at 1 V in air
DESIGN_SPEEDS = {LOW_AR: (1.0, 0.5, 0.25), SLENDER: (1.0, 0.5, 0.35, 0.25)}  # [m/s]
RIGID_SPEEDS = (1.0, 0.5, 0.35, 0.25)  # [m/s] the slender design with rigid / section75
REFINEMENTS = {"steps_per_cycle": 64, "n_spanwise": 12, "n_cycles": 3}
ASPECT_RATIOS = (2.0, 2.67, 4.0, 6.0, 8.83, 15.0, 30.0, 53.3)  # the box: 2.67 to 53.3
AR_CHORD = 0.012  # [m]
AR_SPANWISE = (8, 16, 32, 64)  # the default and 2, 4, 8 times finer
BOX_POINTS = 4096

_CACHE: dict = {}


def _run(wing, speed, voltage, pitch, coupling, settings, kinematics):
    """(UVLM, strip) inviscid means of one point: lift, thrust, power; the strip's motion."""
    key = (id(wing), speed, voltage, pitch, coupling, tuple(sorted(settings.items())), kinematics)
    if key not in _CACHE:
        common = dict(pitch=pitch, speed=speed, voltage=voltage, kinematics=kinematics)
        u = uvlm.uvlm_performance(
            wing, IPMC(), aero=NO_STALL, coupling=coupling, **common, **settings
        )
        s = uvlm.strip_inviscid(wing, IPMC(), aero=NO_STALL, coupling=coupling, **common)
        _CACHE[key] = {
            "uvlm": (u.lift_inviscid, u.thrust_inviscid, u.power_inviscid),
            "strip": (float(s.lift), float(s.thrust), float(s.power)),
            "frequency": float(s.frequency),
            "tip": float(s.tip_deflection),
            "angle": math.degrees(float(s.flapping_angle)),
            "time": u.run_time,
        }
    return _CACHE[key]


def point(wing, speed, voltage, coupling, kinematics="elastic", settings=None):
    """Ratios, references and departures of one point (a dict)."""
    settings = settings or {}
    run = _run(wing, speed, voltage, PITCH, coupling, settings, kinematics)
    rest = _run(wing, speed, 0.0, PITCH, coupling, settings, kinematics)
    ratio0 = validity.plunge_ratio(run["frequency"], run["tip"], speed)
    # the coupled motion is linear in the voltage to O(amplitude^2): scale it to the reference
    small_voltage = voltage * REFERENCE_RATIO / ratio0
    small = _run(wing, speed, small_voltage, 0.0, coupling, settings, kinematics)
    (lu, tu, pu), (ls, ts, ps) = run["uvlm"], run["strip"]
    ratios = {
        "lift": lu / ls,
        "dT": (tu - rest["uvlm"][1]) / (ts - rest["strip"][1]),
        "power": pu / ps,
    }
    references = {
        "lift": rest["uvlm"][0] / rest["strip"][0],
        "dT": small["uvlm"][1] / small["strip"][1],
        "power": small["uvlm"][2] / small["strip"][2],
    }
    departures = {name: ratios[name] / references[name] - 1.0 for name in ratios}
    return {
        "speed": speed,
        "voltage": voltage,
        "ratio": float(ratio0),
        "k": float(validity.reduced_frequency(run["frequency"], wing.width, speed)),
        "aspect": float(validity.aspect_ratio(wing)),
        "angle": run["angle"],
        "ratios": ratios,
        "references": references,
        "departures": departures,
        "worst": max(abs(d) for d in departures.values()),
    }


def crossing(points):
    """``hd/U`` at which the largest departure first passes the tolerance (None: never)."""
    ordered = sorted(points, key=lambda p: p["ratio"])
    tol = validity.TOLERANCE
    for before, after in zip([None, *ordered], ordered, strict=False):
        if after["worst"] > tol:
            if before is None:
                return after["ratio"]
            x0, x1, y0, y1 = before["ratio"], after["ratio"], before["worst"], after["worst"]
            return x0 + (tol - y0) * (x1 - x0) / (y1 - y0)
    return None


def _lines():
    """(label, wing, voltage, speeds, coupling, kinematics) of every line."""
    anax = SPECIES["anax_parthenope_julius"]
    slender, slender_voltage = DESIGNS[SLENDER]
    out = [(name, SPECIES[name], 1.0, SPECIES_SPEEDS, "aeroelastic", "elastic")
           for name in DRAGONFLIES]  # fmt: skip
    out += [(label, w, v, DESIGN_SPEEDS[label], "aeroelastic", "elastic")
            for label, (w, v) in DESIGNS.items()]  # fmt: skip
    out.append((SLENDER, slender, slender_voltage, RIGID_SPEEDS, "aeroelastic", "rigid"))
    out.append(("anax_parthenope_julius", anax, 1.0, SPECIES_SPEEDS, "none", "elastic"))
    return out


HEADER = (
    f"{'U':>5s} {'hd/U':>6s} {'k':>6s} {'angle':>6s} | {'lift':>6s} {'ref':>6s} {'dep':>7s} | "
    f"{'dT':>6s} {'ref':>6s} {'dep':>7s} | {'power':>6s} {'ref':>6s} {'dep':>7s}"
)


def _row(p):
    cells = " | ".join(
        f"{p['ratios'][n]:6.3f} {p['references'][n]:6.3f} {100 * p['departures'][n]:+6.1f}%"
        for n in ("lift", "dT", "power")
    )
    return f"{p['speed']:5.2f} {p['ratio']:6.3f} {p['k']:6.3f} {p['angle']:6.2f} | {cells}"


def lines():
    """Print every line's table and crossing; return the lines with their points."""
    print(
        f"UVLM / strip theory (inviscid, no stall), pitch {math.degrees(PITCH):g} deg; ref: "
        f"steady lift ratio (0 V), dT and power at hd/U = {REFERENCE_RATIO} and 0 deg; "
        f"dep = ratio / ref - 1; tolerance {validity.TOLERANCE:.0%}; angle: flapping [deg]"
    )
    results = []
    for label, wing, voltage, speeds, coupling, kinematics in _lines():
        pts = [point(wing, u, voltage, coupling, kinematics) for u in speeds]
        motion = "in air" if coupling == "aeroelastic" else "in vacuo"
        method = "elastic / strip" if kinematics == "elastic" else "rigid / section75"
        cross = crossing(pts)
        print(f"\n{label}, AR {pts[0]['aspect']:.2f}, {voltage:g} V, motion {motion}, {method}:")
        print(HEADER)
        for p in pts:
            print(_row(p), flush=True)
        where = "(not within the line)" if cross is None else f"{cross:.3f}"
        print(f"  largest departure passes the tolerance at hd/U = {where}")
        results.append((label, wing, voltage, coupling, kinematics, pts, cross))
    for kinematics, method in (("elastic", "strip"), ("rigid", "section75")):
        mine = [r for r in results if r[4] == kinematics]
        found = min(r[-1] for r in mine if r[-1] is not None)
        inside = [p for r in mine for p in r[5] if p["ratio"] <= found]
        print(
            f"\n{method}: lowest crossing over its lines hd/U = {found:.3f}; the {len(inside)} "
            f"points below it depart by at most {100 * max(p['worst'] for p in inside):.1f} %"
        )
    print(f"highest k of any point: {max(p['k'] for r in results for p in r[5]):.3f}")
    return results


def _departures(q):
    return " ".join(f"{100 * q['departures'][n]:+7.2f}" for n in ("lift", "dT", "power"))


def convergence(results):
    """Each method's lowest-crossing line again with twice the steps per cycle (its crossing
    there), the point beyond it with the wake's age and the spanwise panels refined, and the
    small-amplitude ratios at the highest reduced frequency of the lines."""
    for kinematics in ("rigid", "elastic"):
        label, wing, voltage, coupling, _, pts, cross = min(
            (r for r in results if r[-1] is not None and r[4] == kinematics),
            key=lambda r: r[-1],
        )
        print(f"\nconvergence at the lowest crossing ({label}, {kinematics}): departure [%]")
        print(f"{'U':>5s} {'hd/U':>6s}  {'setting':22s} {'lift':>7s} {'dT':>7s} {'power':>7s}")
        fine = []
        for p in sorted(pts, key=lambda p: p["ratio"]):
            q = point(wing, p["speed"], voltage, coupling, kinematics, {"steps_per_cycle": 64})
            fine.append(q)
            rows = [("defaults", p), ("steps_per_cycle 64", q)]
            if p["ratio"] >= cross and len([f for f in fine if f["ratio"] >= cross]) == 1:
                for name in ("n_spanwise", "n_cycles"):  # the first point beyond the crossing
                    settings = {name: REFINEMENTS[name]}
                    rows.append(
                        (f"{name} {REFINEMENTS[name]}",
                         point(wing, p["speed"], voltage, coupling, kinematics, settings))
                    )  # fmt: skip
            for setting, r in rows:
                print(f"{p['speed']:5.2f} {p['ratio']:6.3f}  {setting:22s} {_departures(r)}")
        print(f"  crossing: hd/U = {cross:.3f} at the defaults, {crossing(fine):.3f} at 64 steps")
    top = max((r for r in results), key=lambda r: max(p["k"] for p in r[5]))
    p = max(top[5], key=lambda p: p["k"])
    print(f"\nsmall-amplitude ratios at the highest k ({top[0]}, k {p['k']:.3f})")
    print(f"{'setting':22s} {'dT':>7s} {'power':>7s}")
    for name in ("defaults", "steps_per_cycle", "n_cycles"):
        value = REFINEMENTS.get(name)
        q = p if value is None else point(
            top[1], p["speed"], top[2], top[3], top[4], {name: value}
        )  # fmt: skip
        setting = "defaults" if value is None else f"{name} {value}"
        refs = q["references"]
        print(f"{setting:22s} {refs['dT']:7.4f} {refs['power']:7.4f}")


def _steady_lift(chord, span, pitch, speed, n_spanwise):
    """Lift of one wing of the pair from PteraSoftware's steady ring-vortex solver on the
    UVLM tier's lattice (stations, root gap, chordwise panels), no wake history: the AR
    line must not depend on the flapping frequency's time step (as the 0 V UVLM run does).
    Built from the library's API as tests/validation/test_uvlm_limits.py does."""
    ps, _ = uvlm_lattice._pterasoftware()
    from pterasoftware import steady_ring_vortex_lattice_method as srvlm

    stations = uvlm_lattice.span_stations(span, n_spanwise)
    sections = [
        ps.geometry.wing_cross_section.WingCrossSection(
            airfoil=ps.geometry.airfoil.Airfoil(name="naca0012"),
            num_spanwise_panels=None if i == n_spanwise else 1,
            chord=chord,
            Lp_Wcsp_Lpp=(0.0, stations[i] - stations[i - 1] if i else 0.0, 0.0),
            spanwise_spacing=None if i == n_spanwise else "uniform",
            control_surface_symmetry_type="symmetric",
        )
        for i in range(n_spanwise + 1)
    ]
    wing = ps.geometry.wing.Wing(
        wing_cross_sections=sections,
        Ler_Gs_Cgs=(0.0, max(uvlm_lattice.ROOT_GAP * span, uvlm_lattice.ROOT_GAP_MIN), 0.0),
        symmetric=True,
        symmetryNormal_G=(0.0, 1.0, 0.0),
        symmetryPoint_G_Cg=(0.0, 0.0, 0.0),
        num_chordwise_panels=uvlm.DEFAULTS["n_chordwise"],
        chordwise_spacing="uniform",
    )
    airplane = ps.geometry.airplane.Airplane(wings=[wing])
    operating_point = ps.operating_point.OperatingPoint(
        rho=NO_STALL.air_density, vCg__E=speed, alpha=math.degrees(pitch), beta=0.0
    )
    problem = ps.problems.SteadyProblem(airplanes=[airplane], operating_point=operating_point)
    srvlm.SteadyRingVortexLatticeMethodSolver(problem).run()
    lifts = [-np.sum([p.forces_W for p in np.ravel(w.panels)], axis=0)[2] for w in airplane.wings]
    return 0.5 * sum(lifts)


def _two_d_limit(rows, column):
    """The ratio's limit AR -> inf: least squares of ``a + b / AR`` through the three largest
    aspect ratios (the lifting line's finite-span error is O(1/AR)); returns ``a``."""
    ar = np.array([r[0] for r in rows[-3:]])
    y = np.array([r[1][column] for r in rows[-3:]])
    return float(np.linalg.lstsq(np.stack([np.ones_like(ar), 1 / ar], 1), y, rcond=None)[0][0])


def aspect_line():
    """Steady lift ratio (lattice / strip) against the aspect ratio at a fixed chord."""
    chord, speed = AR_CHORD, 3.0
    print(
        f"\nsteady lift, lattice (steady solver, {uvlm.DEFAULTS['n_chordwise']} chordwise) / "
        f"strip theory, chord {chord * 1e3:g} mm, {speed:g} m/s, {math.degrees(PITCH):g} deg; "
        "dep: of the finest lattice, against its limit AR -> inf"
    )
    rows = []
    for ar in ASPECT_RATIOS:
        span = 0.5 * ar * chord
        strip = uvlm.strip_inviscid(
            Wing(span, chord, 3e-4), IPMC(), pitch=PITCH, speed=speed, voltage=0.0, aero=NO_STALL
        )
        ratios = [_steady_lift(chord, span, PITCH, speed, n) / float(strip.lift)
                  for n in AR_SPANWISE]  # fmt: skip
        rows.append((ar, ratios))
    limits = [_two_d_limit(rows, column) for column in range(len(AR_SPANWISE))]
    print(f"{'AR':>6s} " + " ".join(f"{'n_spanwise ' + str(n):>14s}" for n in AR_SPANWISE)
          + f" {'dep':>7s}")  # fmt: skip
    for ar, ratios in rows:
        cells = " ".join(f"{r:14.4f}" for r in ratios)
        print(f"{ar:6.2f} {cells} {100 * (ratios[-1] / limits[-1] - 1):+6.1f}%")
    print(f"{'inf':>6s} " + " ".join(f"{a:14.4f}" for a in limits) + "  (a + b / AR fit)")
    for column, n in enumerate(AR_SPANWISE):
        deps = [(ar, abs(ratios[column] / limits[column] - 1)) for ar, ratios in rows]
        for (a0, d0), (a1, d1) in itertools.pairwise(deps):
            if d0 > validity.TOLERANCE >= d1:
                where = a0 + (d0 - validity.TOLERANCE) * (a1 - a0) / (d0 - d1)
                print(f"  n_spanwise {n}: the departure passes the tolerance at AR = {where:.2f}")


def box(points=BOX_POINTS, seed=1):
    """Fractions of the design box outside the domain, with the coupled motion in air."""
    design = yaml.safe_load(CONFIG.read_text())["design"]
    limit = math.radians(design["constraints"]["max_flapping_angle"])
    bounds = design["bounds"]
    rng = np.random.default_rng(seed)

    def draw(name):
        return rng.uniform(bounds[name]["min"], bounds[name]["max"], points)

    wing = Wing(length=draw("length"), width=draw("width"), thickness=draw("thickness"))
    voltage, pitch, speed = draw("voltage"), np.radians(draw("pitch")), draw("speed")
    low, high = bounds["speed"]["min"], bounds["speed"]["max"]
    plunge = ", ".join(f"{m} {b:g}" for m, b in validity.MAX_PLUNGE_RATIO.items())
    print(
        f"\ndesign box of {CONFIG.name}: {points} uniform points (seed {seed}), the coupled "
        f"motion of each method; bounds hd/U <= ({plunge}), "
        f"k <= {validity.MAX_REDUCED_FREQUENCY:g}, AR >= {validity.MIN_ASPECT_RATIO:g}; "
        f"'angle ok': flapping angle <= {design['constraints']['max_flapping_angle']:g} deg"
    )
    names = " ".join(f"{n:>26s}" for n in validity.REASONS.values())
    print(f"{'method, speeds':34s} {'points':>6s} {names}")
    for method in validity.METHODS:
        for label, u in ((f"{low:g}-{high:g} m/s", speed), (f"{low:g} m/s", np.full(points, low))):
            perf = performance(wing, IPMC(), pitch=pitch, speed=u, voltage=voltage, method=method)
            v = validity.strip_validity(
                wing,
                frequency=perf.frequency,
                speed=u,
                tip_deflection=perf.tip_deflection,
                method=method,
            )
            ok = perf.flapping_angle <= limit
            for sub, mask in (("", np.ones(points, bool)), (", angle ok", ok)):
                counts = [np.count_nonzero(mask & (v.reason == c)) for c in validity.REASONS]
                n = int(mask.sum())
                cells = " ".join(f"{c:>16d} ({100 * c / n:5.1f} %)" for c in counts)
                print(f"{method + ', ' + label + sub:34s} {n:6d} {cells}")
            print(
                f"  hd/U median {np.median(v.plunge_ratio):.3g}, 99th percentile "
                f"{np.percentile(v.plunge_ratio, 99):.3g}; k median "
                f"{np.median(v.reduced_frequency):.3g}, max {v.reduced_frequency.max():.3g}"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parts = ("lines", "convergence", "aspect", "box", "all")
    parser.add_argument("--part", choices=parts, default="all")
    args = parser.parse_args()
    start = time.perf_counter()
    if args.part in ("lines", "convergence", "all"):
        results = lines()
        if args.part != "lines":
            convergence(results)
    if args.part in ("aspect", "all"):
        aspect_line()
    if args.part in ("box", "all"):
        box()
    runs, wall = len(_CACHE), time.perf_counter() - start
    print(f"\n{runs} UVLM runs (each beside its strip counterpart), {wall:.0f} s")


if __name__ == "__main__":
    main()
