"""Benchmark: batched ``frequency_response`` against a plain per-point loop.

Run as ``.venv/bin/python benchmarks/bench_structure.py [--points P] [--frequencies F]``. It pins
numpy's BLAS to one thread (set before numpy is imported), evaluates ``frequency_response``
on P design points x F frequencies (default 10,000 x 100 = 1e6 evaluations) in one call, and
a loop that, per (point, frequency), assembles the seed's (n_modes + 1) complex system
(eq. 26) and calls ``numpy.linalg.solve``, timed on a subset and extrapolated. Targets
(issue #3): >= 2e6 evaluations/s on one core, ratio >= 100.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from ipmc.physics.geometry import Wing  # noqa: E402
from ipmc.physics.material import IPMC  # noqa: E402
from ipmc.physics.structure import cantilever_modes, frequency_response  # noqa: E402


def design(points: int, seed: int = 0):
    """Random wings and materials around the seed's species, shape (points, 1)."""
    rng = np.random.default_rng(seed)
    column = (points, 1)
    wing = Wing(
        length=rng.uniform(30e-3, 70e-3, column),
        width=rng.uniform(3e-3, 12e-3, column),
        thickness=rng.uniform(0.2e-3, 0.4e-3, column),
    )
    material = IPMC(
        youngs_modulus=rng.uniform(3e8, 6e8, column), loss_factor=rng.uniform(0.02, 0.1, column)
    )
    return wing, material


def loop_tip_deflection(length, width, thickness, modulus, loss, frequency, n_modes=6):
    """One point, the plain way: assemble seed eq. 26 and call numpy.linalg.solve.

    Kept lean (no dataclasses or validation per point) so that the ratio measures the
    batching, not overhead: the defaults of IPMC for density, strain scale and permittivity.
    """
    modes = cantilever_modes(n_modes)
    s = 2j * np.pi * frequency
    d = 1e-5 * (-216.0 * (s + 15.0) / ((s + 0.6) * (s + 14.0) * (s + 11000.0)))  # seed eq. 42
    c11 = modulus * (1 + 1j * loss)
    eps = 3e-2
    h13 = d * c11 / eps
    diag = c11 * width * thickness**3 * length * (modes.eigenvalues / length) ** 4 / 12
    psi = -h13 * thickness**2 / (2 * length) * modes.tip_slope / length
    a = np.empty((n_modes + 1, n_modes + 1), dtype=complex)
    a[:n_modes, :n_modes] = np.diag(
        diag - (2 * np.pi * frequency) ** 2 * 2000.0 * width * thickness * length
    )
    a[:n_modes, n_modes] = psi
    a[n_modes, :n_modes] = psi
    a[n_modes, n_modes] = thickness / (eps * width * length)
    rhs = np.zeros(n_modes + 1, dtype=complex)
    rhs[n_modes] = 1.0
    x = np.linalg.solve(a, rhs)
    return x[:n_modes] @ modes.tip_value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=10_000)
    parser.add_argument("--frequencies", type=int, default=100)
    parser.add_argument("--loop-evaluations", type=int, default=2_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # pragma: no cover - the environment variables already pin BLAS
        pass

    wing, material = design(args.points)
    frequency = np.linspace(0.5, 40.0, args.frequencies)
    evaluations = args.points * args.frequencies
    frequency_response(wing, material, frequency[:2])  # warm caches (modes, weights)

    # Wall-clock best of `repeat`; the process CPU time is printed too, because colleagues
    # share the two cores and the wall clock then includes their time slices.
    rates = {}
    for label, correction in (("default (static correction)", True), ("plain modal sum", False)):
        wall, cpu = np.inf, np.inf
        for _ in range(args.repeat):
            start, start_cpu = time.perf_counter(), time.process_time()
            frequency_response(wing, material, frequency, static_correction=correction)
            wall = min(wall, time.perf_counter() - start)
            cpu = min(cpu, time.process_time() - start_cpu)
        rates[label] = evaluations / wall
        print(
            f"batched {label:<28} {evaluations:.3g} evaluations in {wall:.3f} s: "
            f"{rates[label]:.3g} evaluations/s (CPU time {cpu:.3f} s: {evaluations / cpu:.3g}/s)"
        )

    # the per-point loop on a subset, extrapolated
    n_loop = min(args.loop_evaluations, evaluations)
    idx = np.arange(n_loop)
    p, k = idx // args.frequencies, idx % args.frequencies
    fields = [np.ravel(a) for a in (wing.length, wing.width, wing.thickness)]
    mats = [np.ravel(a) for a in (material.youngs_modulus, material.loss_factor)]
    start = time.perf_counter()
    looped = np.array(
        [
            loop_tip_deflection(
                fields[0][i], fields[1][i], fields[2][i], mats[0][i], mats[1][i], frequency[j]
            )
            for i, j in zip(p, k, strict=True)
        ]
    )
    loop_time = time.perf_counter() - start
    loop_rate = n_loop / loop_time
    plain = frequency_response(wing, material, frequency, static_correction=False)
    check = np.max(np.abs(plain.tip_deflection[p, k] / looped - 1))
    print(
        f"per-point loop (numpy.linalg.solve)   {n_loop} evaluations in {loop_time:.3f} s: "
        f"{loop_rate:.3g} evaluations/s (max relative difference to batched {check:.1e})"
    )
    for label, rate in rates.items():
        print(f"ratio batched {label} / loop: {rate / loop_rate:.0f}")


if __name__ == "__main__":
    main()
