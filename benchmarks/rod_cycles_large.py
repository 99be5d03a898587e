"""The rod's resonance at a large amplitude with 12 and 24 cycles per run (steady state check).

Run as ``.venv/bin/python benchmarks/rod_cycles_large.py [--angle 45]``: Anax at the voltage
where the linear flapping angle is ``--angle`` [deg]; prints the rod's resonance, flapping
angle and the largest per-run change of the last cycle against the extrapolated limit, for
``n_cycles`` = 12 (the default) and 24.
"""

from __future__ import annotations

import argparse
import dataclasses
import math

from ipmc.physics import rod
from ipmc.physics.material import IPMC
from ipmc.physics.structure import operating_point
from ipmc.seed import SPECIES


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--angle", type=float, default=45.0)
    args = parser.parse_args(argv)
    wing, material = SPECIES["anax_parthenope_julius"], IPMC()
    unit = operating_point(wing, material, 1.0)
    voltage = math.tan(math.radians(args.angle)) * wing.length / float(unit.tip_deflection)
    for cycles in (12, 24):
        settings = dataclasses.replace(rod.RodSettings(), n_cycles=cycles)
        r = rod.rod_resonance(wing, material, voltage, settings)
        change = max(run.convergence for run in r.runs)
        print(f"{cycles} cycles: resonance {r.frequency:.6g} Hz, flapping angle "
              f"{math.degrees(r.flapping_angle):.4f} deg, |W| {r.tip_deflection:.6e} m, "
              f"last cycle against the limit {change:.3f}", flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
