"""Benchmark: the design search (ipmc.analysis.design_search) at the default study's size.

Run as ``.venv/bin/python benchmarks/bench_design.py [--geometries G] [--conditions C]
[--json PATH]``. It pins numpy's BLAS to one thread (one core per job, as the pipeline runs)
and times, on the default box with the nominal model of ``config/config.yaml``:

- the nested sample (G geometries x C operating points) through the solver, in chunks of
  geometries as the stage's jobs would run them, and a flat sample of the same size per point
  for comparison (points/s);
- the exact extraction of the two fronts from the chunks' candidates, and of a front of 2^21
  random points (the O(n log n) sort);
- the polishing of both fronts (refinement, SLSQP, convergence), with the default budget;
- the robustness of the main front's designs (1024 draws of the Monte-Carlo study's inputs);
- the lowest voltage on a 7 x 5 x 5 geometry grid plus the three species;

and prints the front (a few numbers) and the machine's load average before and after, since
the timings are only comparable on an idle machine. The stage estimate assumes the sample's
chunks fan out over 2 cores and the rest runs on one core.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from ipmc.analysis.design_search.front import Constraints, nondominated  # noqa: E402
from ipmc.analysis.design_search.picks import pick_designs  # noqa: E402
from ipmc.analysis.design_search.robust import robustness  # noqa: E402
from ipmc.analysis.design_search.search import (  # noqa: E402
    chunk_candidates,
    front_dataset,
    merge_candidates,
    search_fronts,
)
from ipmc.analysis.design_search.space import design_space, evaluate, sample_unit  # noqa: E402
from ipmc.analysis.design_search.voltage import lowest_voltage  # noqa: E402
from ipmc.seed import DRAGONFLIES, SPECIES  # noqa: E402
from ipmc.study.adapters import nominal_model  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "config" / "config.yaml"


def timed(fn, *args, **kwargs):
    start = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--geometries", type=int, default=1 << 14)
    parser.add_argument("--conditions", type=int, default=1 << 7)
    parser.add_argument("--chunks", type=int, default=8)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    load_before = os.getloadavg()
    config = yaml.safe_load(CONFIG.read_text())
    material, aero = nominal_model(config["model"])
    space = design_space(material=material, aero=aero)
    constraints = Constraints()
    timings, result = {}, {}

    u_g, u_c = sample_unit(space, args.geometries, args.conditions, seed=args.seed)
    n_points = args.geometries * args.conditions
    parts, chunk_times = [], []
    for g, c in zip(
        np.array_split(u_g, args.chunks), np.array_split(u_c, args.chunks), strict=True
    ):
        part, seconds = timed(chunk_candidates, space, g, c, constraints=constraints)
        parts.append(part)
        chunk_times.append(seconds)
    timings["sample_s"] = sum(chunk_times)
    timings["sample_points_per_s"] = n_points / timings["sample_s"]
    flat = np.random.default_rng(0).random((1 << 17, len(space.names)))
    _, seconds = timed(evaluate, space, space.from_unit(flat))
    timings["flat_points_per_s"] = len(flat) / seconds

    candidates = merge_candidates(parts)
    _, timings["extract_s"] = timed(
        search_fronts, space, candidates, constraints=constraints, polish=False
    )
    F = np.random.default_rng(1).random((1 << 21, 2))
    _, timings["nondominated_2e21_s"] = timed(nondominated, F)
    fronts, seconds = timed(
        search_fronts, space, candidates, constraints=constraints, seed=args.seed + 3
    )
    timings["polish_s"] = seconds - timings["extract_s"]

    front = front_dataset(space, fronts, constraints)
    params = config["studies"]["monte_carlo"]["parameters"]
    designs = {n: front[n].values for n in space.names}
    designs["pitch"] = np.radians(designs["pitch"])
    robust, timings["robust_s"] = timed(robustness, space, designs, params, seed=5)
    chosen = pick_designs(space, front, robust)

    grid = np.meshgrid(
        np.linspace(0.02, 0.08, 7),
        np.linspace(0.003, 0.015, 5),
        np.linspace(1e-4, 5e-4, 5),
        indexing="ij",
    )
    geometries = {
        name: np.r_[g.ravel(), [getattr(SPECIES[s], name) for s in DRAGONFLIES]]
        for name, g in zip(("length", "width", "thickness"), grid, strict=True)
    }
    volts, timings["lowest_voltage_s"] = timed(lowest_voltage, space, geometries)

    timings["stage_estimate_2_cores_s"] = (
        timings["sample_s"] / 2
        + timings["extract_s"]
        + timings["polish_s"]
        + timings["robust_s"]
        + timings["lowest_voltage_s"]
    )
    result["counts"] = fronts.counts
    result["front"] = {
        name: {
            "n_designs": len(fronts.u[name]),
            "net_lift_pair_mN": [
                float(1e3 * fronts.outputs[name]["net_lift_pair"].min()),
                float(1e3 * fronts.outputs[name]["net_lift_pair"].max()),
            ],
            "power_pair_mW": [
                float(1e3 * fronts.outputs[name]["power_pair"].min()),
                float(1e3 * fronts.outputs[name]["power_pair"].max()),
            ],
            "origin_counts": np.bincount(fronts.origin[name], minlength=4).tolist(),
        }
        for name in fronts.u
    }
    keys = [
        "net_lift_pair",
        "power_pair",
        "length",
        "width",
        "thickness",
        "voltage",
        "pitch",
        "speed",
        "flapping_angle",
        "p_success",
    ]
    result["picks"] = {
        str(p): {
            **{k: float(chosen[k].sel(pick=p)) for k in keys},
            "bounds": str(chosen["bound_summary"].sel(pick=p).values),
        }
        for p in chosen["pick"].values
    }
    result["species_lowest_voltage_V"] = dict(
        zip(DRAGONFLIES, volts["lowest_voltage"].values[-3:].tolist(), strict=True)
    )
    result["robust_p_success_max"] = float(robust["p_success"].max())
    result["timings"] = timings
    result["sizes"] = {
        "geometries": args.geometries,
        "conditions": args.conditions,
        "points": n_points,
        "chunks": args.chunks,
    }
    result["load_average"] = {"before": load_before, "after": os.getloadavg()}
    text = json.dumps(result, indent=2, default=float)
    print(text)
    if args.json:
        args.json.write_text(text)


if __name__ == "__main__":
    main()
