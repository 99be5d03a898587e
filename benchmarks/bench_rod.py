"""Benchmark: the fast large-amplitude model (designs/s) and one rod run (seconds).

Run as ``.venv/bin/python benchmarks/bench_rod.py [--points N] [--skip-rod]``. It times
:func:`ipmc.physics.nonlinear.resonance` on ``N`` designs drawn uniformly from the design box
of ``config/config.yaml`` (``design.bounds``: length, width, thickness, voltage; seed 0), after
the one-off table of the default loss factor (timed apart), and one
:func:`ipmc.physics.rod.rod_response` (Anax at its linear resonance, 1 V, started on the linear
periodic orbit, default settings) and one :func:`ipmc.physics.rod.rod_resonance` (three runs),
with ``time.perf_counter`` (wall) and ``time.process_time`` (CPU) on one thread. Numba's JIT
cache is warmed by a short run first.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from ipmc.physics import nonlinear, rod
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.structure import operating_point
from ipmc.seed import SPECIES

BOX = {"length": (0.020, 0.080), "width": (0.003, 0.015), "thickness": (1e-4, 5e-4),
       "voltage": (0.5, 7.0)}  # fmt: skip


def _timed(function, *args, **kwargs):
    wall, cpu = time.perf_counter(), time.process_time()
    out = function(*args, **kwargs)
    return out, time.perf_counter() - wall, time.process_time() - cpu


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=2**18)
    parser.add_argument("--skip-rod", action="store_true")
    args = parser.parse_args(argv)
    material = IPMC()
    _, wall, cpu = _timed(nonlinear.response_table, float(material.loss_factor))
    print(f"fast model table (eta = {float(material.loss_factor)}): {wall:.2f} s wall, "
          f"{cpu:.2f} s CPU (once per loss factor and process)")  # fmt: skip
    rng = np.random.default_rng(0)
    draw = {k: rng.uniform(lo, hi, args.points) for k, (lo, hi) in BOX.items()}
    wing = Wing(length=draw["length"], width=draw["width"], thickness=draw["thickness"])
    result, wall, cpu = _timed(nonlinear.resonance, wing, material, draw["voltage"])
    inside = np.count_nonzero(result.in_range)
    print(f"fast model: {args.points} designs in {wall:.2f} s wall ({args.points / wall:.3g} "
          f"designs/s), {cpu:.2f} s CPU; {inside} within its table (|Z_1|/L_f <= "
          f"{nonlinear.AMPLITUDES[-1]}), the others NaN")  # fmt: skip
    if args.skip_rod:
        return 0
    anax = SPECIES["anax_parthenope_julius"]
    lin = operating_point(anax, material, 1.0)
    settings = rod.RodSettings()

    def run(s):
        theta = lin.response.slope(rod.element_centres(anax, s))[None, :]
        return rod.rod_response(anax, material, float(lin.frequency), 1.0, settings=s,
                                initial=((1,), theta))  # fmt: skip

    run(dataclasses.replace(settings, n_cycles=4))  # numba's cache, PyElastica's import
    r, wall, cpu = _timed(run, settings)
    print(
        f"rod run (Anax, 1 V, {settings.n_elements} elements, {r.cycles} cycles of "
        f"{r.steps_per_cycle} steps, dt = {r.time_step:.3g} s): {wall:.2f} s wall, "
        f"{cpu:.2f} s CPU, {1e6 * r.run_time / (r.cycles * r.steps_per_cycle):.0f} us/step"
    )
    res, wall, cpu = _timed(rod.rod_resonance, anax, material, 1.0, settings)
    print(
        f"rod resonance (3 runs): {wall:.2f} s wall, {cpu:.2f} s CPU; f = "
        f"{res.frequency:.5g} Hz, |W| = {1e3 * res.tip_deflection:.4g} mm"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
