"""Benchmark: CPU seconds of one UVLM run against its panels and steps (the cost estimate).

Run as ``.venv/bin/python benchmarks/bench_uvlm_cost.py [--repeat R]`` (numba's JIT cache
warm: one small run first). It times :func:`ipmc.physics.uvlm.uvlm_performance` (Anax, 1 V,
6.5 deg, 3 m/s, rigid, one thread, no time extrapolation) with ``time.process_time`` (CPU
time of this process), best of ``R``, over a set of discretisations, and fits by least
squares on relative errors the five constants of :data:`ipmc.study.cost.UVLM_COST_S`: a run
costs ``r + n (s + p P + q P^2) + w P W`` seconds, ``n`` the time steps, ``P = 2 n_chordwise
n_spanwise`` the bound panels of the pair, ``W = n_spanwise n (n - 1)`` the wake panels summed
over the steps (each step sheds one row of ``n_spanwise`` panels per wing), printed beside the
constants with each run's measured and modelled time.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from ipmc.physics import uvlm
from ipmc.physics.material import IPMC
from ipmc.seed import SPECIES
from ipmc.study.cost import UVLM_COST_S, uvlm_run_seconds

SETTINGS = (  # (n_chordwise, n_spanwise, steps): few and many panels, few and many steps
    (2, 2, 8),
    (2, 2, 32),
    (2, 2, 128),
    (2, 2, 256),
    (3, 8, 32),
    (3, 8, 64),
    (3, 8, 128),
    (6, 16, 16),
    (6, 16, 64),
    (8, 32, 8),
    (8, 32, 24),
    (16, 32, 8),
    (32, 32, 8),
)


def cpu_seconds(n_chordwise: int, n_spanwise: int, steps: int, repeat: int) -> float:
    """Best CPU seconds of one run (one cycle of ``steps`` steps) over ``repeat`` runs."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        uvlm.uvlm_performance(
            SPECIES["anax_parthenope_julius"],
            IPMC(),
            pitch=math.radians(6.5),
            speed=3.0,
            n_chordwise=n_chordwise,
            n_spanwise=n_spanwise,
            steps_per_cycle=steps,
            n_cycles=1,
            time_extrapolation=False,
            threads=1,
        )
        best = min(best, time.process_time() - t0)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2, help="repeats (best kept)")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}")
    cpu_seconds(2, 2, 8, 1)  # import PteraSoftware, load (or compile) the JIT cache
    rows, times = [], []
    for nc, ns, n in SETTINGS:
        p = 2 * nc * ns
        rows.append([1.0, n, n * p, n * p * p, p * ns * n * (n - 1)])
        times.append(cpu_seconds(nc, ns, n, args.repeat))
    a, y = np.asarray(rows), np.asarray(times)
    fit, *_ = np.linalg.lstsq(a / y[:, None], np.ones_like(y), rcond=None)
    names = ("per run", "per step", "per panel-step", "per panel^2-step", "per panel x wake panel")
    for name, got, kept in zip(names, fit, UVLM_COST_S, strict=True):
        print(f"  {name:24s} fit {got:.3g} s   cost.UVLM_COST_S {kept:.3g} s")
    for (nc, ns, n), t in zip(SETTINGS, y, strict=True):
        model = uvlm_run_seconds(nc, ns, n, 1, False)
        print(f"  {nc:2d} x {ns:2d} panels, {n:3d} steps: {t:7.3f} s, model {model:7.3f} s")


if __name__ == "__main__":
    main()
