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

``--stage`` measures the pipeline stage itself instead (the issue: "the stage runs in the
default study in under 3 minutes on 2 cores"): ``snakemake -j2`` (``--jobs``) of the design
stage's targets of ``config/config.yaml`` in a fresh temporary directory (never results/),
with the workflow profile, from the first chunk job to ``front.nc`` and the UVLM recheck of the
picks (``uvlm.nc``; its first job pays numba's compilation, 20-60 s, when the user's numba
cache is empty); ``--keep DIR`` runs it in DIR and keeps the files; it prints the wall time,
the CPU time of every job together (user + system of the finished child processes), each job's
wall time (Snakemake's ``benchmark:`` files), the load average before and after, and the
front sizes, picks and robustness read from ``front.nc``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import resource  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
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

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "config" / "config.yaml"
STAGE_TARGETS = ("front.nc", "sample.nc", "lowest_voltage.nc", "uvlm.nc")


def timed(fn, *args, **kwargs):
    start = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - start


def _front_summary(path: Path) -> dict:
    """Front sizes, picks (operating point, flags) and robustness of a front.nc."""
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    names = ds["pick_name"].values.astype(str)
    summary = {k: int(ds.attrs[k]) for k in ds.attrs if k.startswith("n_")}
    summary["picks"] = {}
    for f, front in enumerate(ds["front_name"].values.astype(str)):
        for p, pick in enumerate(names):
            d = int(ds["pick_design"].values[f, p])
            if d < 0:
                continue
            x = ds.isel(design=d)
            keys = ("length", "width", "thickness", "clamp_length", "voltage", "pitch", "speed")
            keys += ("net_lift_pair", "power_pair", "thrust", "flapping_angle", "p_success")
            summary["picks"][f"{front}/{pick}"] = {
                **{k: float(x[k]) for k in keys},
                "bounds": ds["pick_bounds"].values[f, p].decode(),
            }
    main = ds["design_front"].values == 0
    summary["p_success_max"] = float(np.nanmax(ds["p_success"].values[main]))
    return summary


def stage(jobs: int, keep: Path | None = None) -> dict:
    """Wall and CPU time of the design stage of the default config through Snakemake (in a
    fresh temporary folder, removed after; in ``keep`` when given, kept, e.g. for a report)."""
    workdir = Path(tempfile.mkdtemp(prefix="bench_design_stage.")) if keep is None else keep
    snakemake = str(Path(sys.executable).with_name("snakemake"))
    command = [
        *(snakemake, "--snakefile", str(REPO / "Snakefile"), "--directory", str(workdir)),
        *("--configfile", str(CONFIG), f"-j{jobs}", "--quiet"),
        *("--workflow-profile", str(REPO / "workflow" / "profiles" / "default")),
        *(f"results/design/{name}" for name in STAGE_TARGETS),
    ]
    env = {k: v for k, v in os.environ.items() if k != "IPMC_WORKFLOW_COMMAND"}
    load_before = os.getloadavg()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    try:
        subprocess.run(command, check=True, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        jobs_s = {}
        for tsv in sorted((workdir / "results" / "benchmarks").glob("design_*/*.tsv")):
            seconds = float(tsv.read_text().splitlines()[1].split("\t")[0])
            jobs_s[f"{tsv.parent.name}/{tsv.stem}"] = seconds
        front = _front_summary(workdir / "results" / "design" / "front.nc")
    finally:
        if keep is None:
            shutil.rmtree(workdir, ignore_errors=True)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {
        "stage_wall_s": wall,
        "stage_cpu_s": cpu,
        "jobs": jobs,
        "job_wall_s": jobs_s,
        "front": front,
        "load_average": {"before": load_before, "after": os.getloadavg()},
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--geometries", type=int, default=1 << 14)
    parser.add_argument("--conditions", type=int, default=1 << 7)
    parser.add_argument("--chunks", type=int, default=8)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--stage", action="store_true", help="time the pipeline stage")
    parser.add_argument("--jobs", type=int, default=2, help="snakemake -j of --stage")
    parser.add_argument(
        "--keep", type=Path, default=None, help="run --stage in this folder and keep its files"
    )
    args = parser.parse_args()
    if args.stage:
        text = json.dumps(stage(args.jobs, args.keep), indent=2, default=float)
        print(text)
        if args.json:
            args.json.write_text(text)
        return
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
