"""Benchmark: Sobol analysis on the solver (N = 2^12), on GP surrogates (N = 2^15), and
posterior-sampled Sobol indices of one surrogate (N = 2^12, 100 realizations).

Issue #7's speed target: each of the first two analyses, all three species x all targets (lift,
thrust, net lift of a pair), under 2 minutes on this machine.

- Posterior: the sensitivity stage's local surrogate of one target (default Aeshna lift: 256
  Latin-hypercube solver points at the operating point, the inputs' [1e-6, 1 - 1e-6] quantile
  box, 4 starts), then :func:`ipmc.analysis.sensitivity.posterior_sobol` with ``--n-posterior``
  base samples, ``--n-realizations`` realizations (pathwise sampler, 2048 frequencies) and 100
  bootstrap resamples: CPU time and peak traced memory (``tracemalloc``: numpy's arrays).

- Inputs: the uncertain inputs of the ``monte_carlo`` study of ``config/config.yaml`` (D = 8,
  their marginals through :func:`ipmc.stages.sensitivity.study_problem`, i.e.
  :func:`ipmc.study.experiments.uncertain_inputs`), operating point 1 V, pitch 6.5 deg, each species
  at the seed's speed of maximum lift (docs/model.md sec. 5).
- Direct: ``N (D + 2)`` solver points per species in one batched
  :func:`ipmc.physics.wing.performance` call (:func:`ipmc.analysis.sensitivity.performance_model`,
  the aero parameters included).
- Surrogate: one GP per species and target (:func:`ipmc.analysis.surrogate.fit`) on ``--n-train``
  Latin-hypercube solver runs in the unit cube of the inputs' quantiles (so the surrogate's
  bounds contain every Sobol point); ``N (D + 2)`` GP predictions per species and target.
  The fitting time is reported separately and is not part of the surrogate-side Sobol time.

Run: ``.venv/bin/python benchmarks/bench_sensitivity.py [--quick] [--posterior-only]``. Prints
JSON and the total indices of both routes with the comparison flags.
"""

from __future__ import annotations

import argparse
import json
import time
import tracemalloc
from pathlib import Path

import numpy as np
import yaml
from scipy.stats import qmc
from threadpoolctl import threadpool_limits

from ipmc.analysis import surrogate
from ipmc.analysis.sensitivity import (
    PERFORMANCE_TARGETS,
    SurrogatePosterior,
    compare,
    make_problem,
    performance_model,
    posterior_sobol,
    sobol_indices,
    surrogate_model,
)
from ipmc.seed import SPECIES
from ipmc.stages.sensitivity import study_problem
from ipmc.study.config import check_config, study_spec
from ipmc.study.experiments import unit_design

ROOT = Path(__file__).resolve().parents[1]
SPEED = {"aeshna_multicolor": 7.1, "anax_parthenope_julius": 5.1, "sympetrum_frequens": 4.0}
PITCH = np.radians(6.5)


def _spec():
    config = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    config = check_config(config, ROOT / "workflow/schemas/config.schema.yaml")
    return study_spec(config, "monte_carlo")


def _solver(spec, species):
    problem, transform = study_problem(spec, species)
    model = performance_model(SPECIES[species], pitch=PITCH, speed=SPEED[species])
    return problem, transform, model


def _direct(spec, n_base):
    t0 = time.perf_counter()
    out = {}
    for s in SPEED:
        problem, transform, model = _solver(spec, s)
        out[s] = sobol_indices(model, problem, n_base, seed=0, transform=transform)
    return time.perf_counter() - t0, out


def _fit(spec, n_train):
    t0 = time.perf_counter()
    fitted = {}
    for s in SPEED:
        problem, transform, model = _solver(spec, s)
        names = problem["names"]
        u = qmc.LatinHypercube(d=len(names), rng=np.random.default_rng(1)).random(n_train)
        y = model(transform(u))
        x = {n: u[:, j] for j, n in enumerate(names)}
        unit = {n: (0.0, 1.0) for n in names}
        fitted[s] = {
            t: surrogate.fit(x, y[t], name=t, bounds=unit, n_starts=2) for t in PERFORMANCE_TARGETS
        }
    return time.perf_counter() - t0, fitted


def _surrogate(spec, fitted, n_base):
    t0 = time.perf_counter()
    out = {}
    for s in SPEED:
        names = _solver(spec, s)[0]["names"]
        unit = make_problem({n: (0.0, 1.0) for n in names})  # the GP's inputs are the u's
        out[s] = sobol_indices(surrogate_model(fitted[s]), unit, n_base, seed=0)
    return time.perf_counter() - t0, out


def _posterior(spec, species: str, target: str, n_base: int, n_realizations: int) -> dict:
    """Fit the stage's local surrogate of one target, then time posterior_sobol (one core)."""
    problem, transform, model = _solver(spec, species)
    q, d = 1e-6, problem["num_vars"]
    x = transform(q + (1.0 - 2.0 * q) * unit_design("lhs", 256, d, 5))
    edges = transform(np.array([[q] * d, [1.0 - q] * d]))
    bounds = {n: (float(edges[n][0]), float(edges[n][1])) for n in problem["names"]}
    with threadpool_limits(1):
        t0 = time.process_time()
        gp = surrogate.fit(x, model(x)[target], name=target, bounds=bounds, n_starts=4)
        t_fit = time.process_time() - t0
        tracemalloc.start()
        t0 = time.process_time()
        ds = posterior_sobol(
            SurrogatePosterior(gp), problem, n_base, n_realizations=n_realizations,
            n_bootstrap=100, seed=7, sample_seed=11, transform=transform,
        )  # fmt: skip
        t_post = time.process_time() - t0
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return {
        "species": species,
        "target": target,
        "n_base": n_base,
        "points": n_base * (d + 2),
        "n_realizations": n_realizations,
        "n_bootstrap": 100,
        "group_sizes": ds.attrs["group_sizes"],
        "fit_cpu_seconds": round(t_fit, 2),
        "posterior_cpu_seconds": round(t_post, 2),
        "peak_traced_MiB": round(peak / 2**20, 1),
        "max_sd_gp": float(np.sqrt(ds["var_gp"]).max()),
        "max_sd_mc": float(np.sqrt(ds["var_mc"]).max()),
    }


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-direct", type=int, default=2**12)
    parser.add_argument("--n-surrogate", type=int, default=2**15)
    parser.add_argument("--n-train", type=int, default=256)
    parser.add_argument("--n-posterior", type=int, default=2**12)
    parser.add_argument("--n-realizations", type=int, default=100)
    parser.add_argument("--species", default="aeshna_multicolor")
    parser.add_argument("--target", default="lift")
    parser.add_argument("--posterior-only", action="store_true")
    parser.add_argument("--quick", action="store_true", help="N = 2^8 / 2^10, 64 training pts")
    args = parser.parse_args(argv)
    if args.quick:
        args.n_direct, args.n_surrogate, args.n_train = 2**8, 2**10, 64
        args.n_posterior, args.n_realizations = 2**8, 10
    spec = _spec()
    post = _posterior(spec, args.species, args.target, args.n_posterior, args.n_realizations)
    if args.posterior_only:
        print(json.dumps({"posterior": post}, indent=2))
        return {"posterior": post}
    d = len(spec["parameters"])
    t_direct, direct = _direct(spec, args.n_direct)
    t_fit, fitted = _fit(spec, args.n_train)
    t_sur, sur = _surrogate(spec, fitted, args.n_surrogate)
    result = {
        "inputs": list(spec["parameters"]),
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
        "posterior": post,
    }
    print(json.dumps(result, indent=2))
    for s in SPEED:
        table = compare(direct[s], sur[s])
        print(f"\n{s}: ST direct, ST surrogate, disagreements per target")
        print(direct[s]["ST"].round(3).to_pandas().to_string())
        print(sur[s]["ST"].round(3).to_pandas().to_string())
        print(table["n_disagree"].to_pandas().to_string())
    return result


if __name__ == "__main__":
    main()
