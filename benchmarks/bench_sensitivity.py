"""Benchmark: Sobol analysis on the solver (N = 2^12) and on GP surrogates (N = 2^15).

Issue #7's speed target: each of the two analyses, all three species x all targets, under
2 minutes on this machine. The direct analysis evaluates ``N (D + 2)`` solver points per
species in one batched :func:`ipmc.wing.performance` call (``calc_second_order=False``); the
surrogate analysis evaluates ``N (D + 2)`` GP predictions per species and target. The GPs are
fitted here on a small Latin-hypercube training set of solver runs (``--n-train``); their
fitting time is reported separately and is not part of the surrogate-side Sobol time.

Inputs (D = 6, uniform, +-20 % about the model defaults, clamp length 0-2 mm): Young's modulus,
loss factor, strain scale, density, thickness, clamp length; operating point: 1 V, pitch
6.5 deg, each species at the seed's speed of maximum lift (model.md sec. 5).

Run: ``.venv/bin/python benchmarks/bench_sensitivity.py [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from scipy.stats import qmc

from ipmc import surrogate
from ipmc.geometry import SPECIES
from ipmc.sensitivity import (
    PERFORMANCE_TARGETS,
    make_problem,
    performance_model,
    sobol_indices,
    surrogate_model,
)

SPEED = {"aeshna_multicolor": 7.1, "anax_parthenope_julius": 5.1, "sympetrum_frequens": 4.0}
PITCH = np.radians(6.5)
BOUNDS = {
    "youngs_modulus": (0.8 * 4.546e8, 1.2 * 4.546e8),
    "loss_factor": (0.8 * 0.045, 1.2 * 0.045),
    "strain_scale": (0.8e-5, 1.2e-5),
    "density": (1600.0, 2400.0),
    "thickness": (0.24e-3, 0.36e-3),
    "clamp_length": (0.0, 2e-3),
}


def _direct(n_base: int) -> tuple[float, dict]:
    problem = make_problem(BOUNDS)
    t0 = time.perf_counter()
    out = {}
    for s, speed in SPEED.items():
        model = performance_model(SPECIES[s], pitch=PITCH, speed=speed)
        out[s] = sobol_indices(model, problem, n_base, seed=0)
    return time.perf_counter() - t0, out


def _fit_surrogates(n_train: int) -> tuple[float, dict]:
    t0 = time.perf_counter()
    names = list(BOUNDS)
    lo = np.array([BOUNDS[n][0] for n in names])
    hi = np.array([BOUNDS[n][1] for n in names])
    x = lo + qmc.LatinHypercube(d=len(names), seed=1).random(n_train) * (hi - lo)
    inputs = {n: x[:, j] for j, n in enumerate(names)}
    fitted = {}
    for s, speed in SPEED.items():
        y = performance_model(SPECIES[s], pitch=PITCH, speed=speed)(inputs)
        fitted[s] = {
            t: surrogate.fit(inputs, y[t], name=t, bounds=BOUNDS, n_restarts=1)
            for t in PERFORMANCE_TARGETS
        }
    return time.perf_counter() - t0, fitted


def _surrogate(fitted: dict, n_base: int) -> tuple[float, dict]:
    problem = make_problem(BOUNDS)
    t0 = time.perf_counter()
    out = {s: sobol_indices(surrogate_model(fitted[s]), problem, n_base, seed=0) for s in fitted}
    return time.perf_counter() - t0, out


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-direct", type=int, default=2**12)
    parser.add_argument("--n-surrogate", type=int, default=2**15)
    parser.add_argument("--n-train", type=int, default=256)
    parser.add_argument("--quick", action="store_true", help="N = 2^8 / 2^10, 64 training pts")
    args = parser.parse_args(argv)
    if args.quick:
        args.n_direct, args.n_surrogate, args.n_train = 2**8, 2**10, 64
    d = len(BOUNDS)
    t_direct, direct = _direct(args.n_direct)
    t_fit, fitted = _fit_surrogates(args.n_train)
    t_sur, sur = _surrogate(fitted, args.n_surrogate)
    result = {
        "direct": {
            "n_base": args.n_direct,
            "evaluations_per_species": args.n_direct * (d + 2),
            "seconds": round(t_direct, 2),
        },
        "surrogate": {
            "n_base": args.n_surrogate,
            "predictions_per_species_and_target": args.n_surrogate * (d + 2),
            "seconds": round(t_sur, 2),
            "fit_seconds": round(t_fit, 2),
            "n_train": args.n_train,
        },
        "target_seconds": 120,
    }
    print(json.dumps(result, indent=2))
    for s in SPEED:
        print(f"\n{s}: ST direct | surrogate")
        print(direct[s]["ST"].round(3).to_pandas().to_string())
        print(sur[s]["ST"].round(3).to_pandas().to_string())
    return result


if __name__ == "__main__":
    main()
