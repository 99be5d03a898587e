"""Benchmark: the fast large-amplitude model in vacuo and in air (designs/s), one rod run (s).

Run as ``.venv/bin/python benchmarks/bench_rod.py [--points N] [--air-points M] [--skip-rod]``.
It times
:func:`ipmc.physics.nonlinear.resonance` on ``N`` designs drawn uniformly from the design box
of ``config/config.yaml`` (``design.bounds``: length, width, thickness, voltage; seed 0), after
the one-off table of the default loss factor (timed apart), and one
:func:`ipmc.physics.rod.rod_response` (Anax at its linear resonance, 1 V, started on the linear
periodic orbit, default settings) and one :func:`ipmc.physics.rod.rod_resonance` (three runs),
with ``time.perf_counter`` (wall) and ``time.process_time`` (CPU) on one thread. Numba's JIT
cache is warmed by a short run first.

In air (docs/model.md sec. 9.8): ``M`` designs drawn uniformly (seed 0) from the design box of
``config/config.yaml`` (length, width, thickness, voltage 0.5-7 V, pitch 0-15 deg, speed 1-10
m/s, clamp length 0) evaluated by the design search (:func:`ipmc.analysis.design_search.space.
evaluate`, section75, the defaults) with ``structure="linear"`` and with
``structure="large_amplitude"`` at the config's small-slope threshold and reach
(:func:`ipmc.study.config.design_search.structure_limits`): the share of points re-evaluated, the
extra CPU time, and :func:`ipmc.physics.nonlinear_air.large_amplitude_performance` alone on the
re-evaluated points (designs/s, fixed-point iterations, converged share).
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


def _air(n: int) -> None:
    """The in-air fast model inside the design search's evaluation (module docstring)."""
    from ipmc.analysis.design_search import space as sp
    from ipmc.physics.nonlinear_air import large_amplitude_performance
    from ipmc.study.config.design_search import structure_limits

    limits = structure_limits()
    bounds = {"clamp_length": (0.0, 0.0)}
    linear = sp.design_space(bounds)
    large = sp.design_space(
        bounds,
        structure="large_amplitude",
        small_slope_limit=np.radians(limits["small_slope_deg"]),
        fast_limit=np.radians(limits["fast_limit_deg"]),
    )
    u = np.random.default_rng(0).random((n, len(linear.names)))
    values = linear.from_unit(u)
    large_amplitude_performance(SPECIES["anax_parthenope_julius"], IPMC(), pitch=0.1, speed=3.0)
    _, wall_l, cpu_l = _timed(sp.evaluate, linear, values)
    out, wall_n, cpu_n = _timed(sp.evaluate, large, values)
    code = out["structure"]
    redo, beyond = int(np.sum(code >= 1)), int(np.sum(code == 2))
    print(
        f"design search in air, {n} designs of the box: small-slope threshold "
        f"{limits['small_slope_deg']:.2f} deg, reach {limits['fast_limit_deg']:.0f} deg; "
        f"{redo} re-evaluated ({redo / n:.4f}), {beyond} of them beyond the reach or not "
        f"converged; structure linear {cpu_l:.2f} s CPU ({wall_l:.2f} s wall), "
        f"large_amplitude {cpu_n:.2f} s CPU ({wall_n:.2f} s wall): x{cpu_n / cpu_l:.2f}"
    )
    index = np.flatnonzero(code >= 1)
    wing = Wing(
        length=values["length"][index],
        width=values["width"][index],
        thickness=values["thickness"][index],
    )
    fast, wall, cpu = _timed(
        large_amplitude_performance,
        wing,
        IPMC(),
        pitch=values["pitch"][index],
        speed=values["speed"][index],
        voltage=values["voltage"][index],
    )  # started from its own coupled solve (the search starts it from the linear outputs)
    it = fast["iterations"]
    print(
        f"in-air fast model alone on those {index.size} designs: {wall:.2f} s wall "
        f"({index.size / wall:.3g} designs/s), {cpu:.2f} s CPU ({index.size / cpu:.3g} "
        f"designs per CPU s); fixed-point iterations mean {it.mean():.2f}, max {it.max()}; "
        f"converged {np.mean(fast['converged']):.4f}"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=2**18)
    parser.add_argument("--air-points", type=int, default=2**14)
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
    _air(args.air_points)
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
