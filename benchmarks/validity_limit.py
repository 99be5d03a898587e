"""Measure where the linear beam stops: the linear and the fast model against the rod.

Run as ``.venv/bin/python benchmarks/validity_limit.py [--output PATH] [--angles A ...]``
(about 20-30 min on one core: three rod runs per point, docs/model.md sec. 9.4). For
the three species of :data:`ipmc.seed.SPECIES` and five designs spread over the design box of
``config/config.yaml`` (``design.bounds``: corners and centre of length x thickness, the
width alternating; the width does not enter the dimensionless beam), at drives whose linear
flapping angle is each of ``--angles`` [deg], it runs
:func:`ipmc.analysis.beam_validity.measure_wing` and writes a sealed JSON document
(:func:`ipmc.study.io.write_json`): every point, the figure's error curves and the limits
(:func:`ipmc.analysis.beam_validity.summary`), printed at the end.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from ipmc.analysis import beam_validity as validity
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.rod import RodSettings
from ipmc.seed import DRAGONFLIES, SPECIES
from ipmc.study.io import provenance, read_json, write_json

DESIGNS = {  # spread over design.bounds: length 20-80 mm, width 3-15 mm, thickness 0.1-0.5 mm
    "box_short_thick": Wing(length=0.020, width=0.015, thickness=5.0e-4),
    "box_short_thin": Wing(length=0.020, width=0.003, thickness=1.0e-4),
    "box_centre": Wing(length=0.050, width=0.009, thickness=3.0e-4),
    "box_long_thick": Wing(length=0.080, width=0.003, thickness=5.0e-4),
    "box_long_thin": Wing(length=0.080, width=0.015, thickness=1.0e-4),
}
ANGLES = (10.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0)


def _print_point(name, p):
    e = p["errors"]
    print(
        f"{name:24s} Gamma_lin {p['linear_angle_deg']:5.1f} deg  rod "
        f"{p['rod']['flapping_angle_deg']:6.2f} deg {p['rod']['frequency_hz']:8.4f} Hz"
        f"  linear err {100 * e['linear_flapping_angle_corrected']:+6.2f} % angle "
        f"{100 * e['linear_frequency_corrected']:+6.2f} % freq  fast err "
        f"{100 * e['fast_flapping_angle_corrected']:+6.2f} % "
        f"{100 * e['fast_frequency_corrected']:+6.2f} %  ({p['rod_seconds']:.0f} s)",
        flush=True,
    )


def _write(measured, settings, command, output):
    """The sealed document of the wings measured so far; returns its summary."""
    result = validity.summary(measured)
    write_json(
        {
            "title": "validity limit of the linear beam, measured against the PyElastica rod",
            "method": "docs/model.md sec. 9.4; benchmarks/validity_limit.py",
            "command": command,
            "provenance": provenance(command),
            "rod_settings": dataclasses.asdict(settings),
            "summary": result,
            "curves": validity.error_curves(measured),
            "wings": measured,
        },
        output,
    )
    return result


def _table(wings) -> None:
    """Per level, the range over the wings: rod angle, linear and fast errors (corrected, %)."""
    columns = [
        (lambda p: p["rod"]["flapping_angle_deg"], "%.2f"),
        (lambda p: 100 * p["errors"]["linear_flapping_angle_corrected"], "%+.2f"),
        (lambda p: 100 * p["errors"]["linear_frequency_corrected"], "%+.2f"),
        (lambda p: 100 * p["errors"]["fast_flapping_angle_corrected"], "%+.2f"),
        (lambda p: 100 * p["errors"]["fast_frequency_corrected"], "%+.2f"),
    ]
    print("| Gamma_lin | rod Gamma | linear angle % | linear resonance % | fast angle % | fast "
          "resonance % |")  # fmt: skip
    for level in sorted({p["linear_angle_deg"] for w in wings for p in w["points"]}):
        points = [p for w in wings for p in w["points"] if p["linear_angle_deg"] == level]
        cells = []
        for value, fmt in columns:
            lo, hi = (fmt % min(map(value, points))), (fmt % max(map(value, points)))
            cells.append(lo if lo == hi else f"{lo} to {hi}")
        print(f"| {level:g} | " + " | ".join(cells) + " |")


def _report(document) -> int:
    """Print a written document: every point, the rod's bias per wing, the limits."""
    for wing in document["wings"]:
        bias = wing["rod_bias"]
        ref = wing["reference"]["rod"]
        print(f"{wing['name']:24s} rod at Gamma_lin 1 deg against linear: flapping angle "
              f"{bias['flapping_angle_deg'] - 1:+.2e}, resonance {bias['frequency_hz'] - 1:+.2e}"
              f" ({ref['frequency_hz']:.5g} Hz)")  # fmt: skip
        for p in wing["points"]:
            _print_point(wing["name"], p)
    _table(document["wings"])
    s = validity.summary(document["wings"])
    print(f"rod's flapping angle at the linear limit: {s['rod_angle_at_linear_limit_deg']} deg")
    print(
        f"linear limit (5 % flapping-angle error): {s['linear_limit_deg']} deg (raw "
        f"{s['linear_limit_raw_deg']}); fast model agrees up to {s['fast_limit_deg']} deg "
        f"(raw {s['fast_limit_raw_deg']}); largest fast errors {s['largest_fast_errors']}"
    )
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="ipmc/data/validity_limit.json")
    parser.add_argument("--angles", type=float, nargs="+", default=list(ANGLES))
    parser.add_argument("--wings", nargs="+", default=None, help="a subset of the wing names")
    parser.add_argument("--order", nargs="+", default=None, help="measure these wings first")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="keep the wings already in --output and measure only the others (the document "
        "is rewritten after every wing, so an interrupted run loses at most one wing)",
    )
    parser.add_argument(
        "--report", action="store_true", help="print the document at --output, measure nothing"
    )
    args = parser.parse_args(argv)
    if args.report:
        return _report(read_json(args.output))
    material, settings = IPMC(), RodSettings()
    wings = {**{n: SPECIES[n] for n in DRAGONFLIES}, **DESIGNS}
    if args.order:
        wings = {n: wings[n] for n in args.order} | wings
    if args.wings:
        wings = {n: wings[n] for n in args.wings}
    start = time.perf_counter()
    measured = []
    if args.resume and Path(args.output).exists():
        measured = [w for w in read_json(args.output)["wings"] if w["name"] in wings]
    done = {w["name"] for w in measured}
    command = " ".join(["benchmarks/validity_limit.py", *(argv or sys.argv[1:])])
    for name, wing in wings.items():
        if name in done:
            continue
        measured.append(validity.measure_wing(name, wing, material, args.angles, settings))
        for p in measured[-1]["points"]:
            _print_point(name, p)
        _write(measured, settings, command, args.output)
    result = validity.summary(measured)
    print(f"linear limit (5 % flapping-angle error): {result['linear_limit_deg']} deg "
          f"(raw {result['linear_limit_raw_deg']}); fast model agrees up to "
          f"{result['fast_limit_deg']} deg (raw {result['fast_limit_raw_deg']}); largest fast "
          f"errors {result['largest_fast_errors']}; {time.perf_counter() - start:.0f} s; "
          f"written {args.output}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
