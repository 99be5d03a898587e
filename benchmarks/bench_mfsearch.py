"""Benchmark: UVLM runs needed by the multi-fidelity search (issue 23's comparison).

Run as ``.venv/bin/python benchmarks/bench_mfsearch.py [--budget N] [--json PATH]``.

One fixed problem [choice]: an analytic two-fidelity problem over [0, 1]^4 whose high fidelity
stands for the UVLM (net lift of a pair, power of a pair, thrust; a thrust constraint cuts the
front) and whose low fidelity for the strip model (a scale, an offset and a smooth discrepancy
per output, as the design-space fits measure: rho 0.4-0.9, beta a sizable share of the
values). The candidates are 4096 Sobol points, as the stage's. A UVLM-level benchmark would
cost the budget's UVLM runs three times per repetition (minutes each); the analytic problem
keeps the comparison about the search, which is what differs between (a), (b) and (c):

- (a) the project's search (:mod:`ipmc.analysis.design_search.mf`): the multi-fidelity
  surrogate with the strip regressor, the expected improvement of net lift at fixed power
  levels times P(thrust >= 0), batches of 4 after 12 initial Sobol runs;
- (b) the same search with a UVLM-only GP per output (no strip regressor);
- (c) the first N Sobol candidates, run in order (equal budget).

For each it prints the hypervolume of the verified front (direct values only: thrust >= 0,
net lift > 0; reference point the nadir of the true front over the candidates, its least net
lift and largest power, so that only the front's region counts) after every batch, and
the number of runs to reach 95 % of the true front's hypervolume over the candidates (the best
any search over them can verify); "> budget" when it is not reached.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from ipmc.analysis.design_search.mf import fit_targets, select_batch, verified_front  # noqa: E402
from ipmc.analysis.surrogate import fit as fit_gp  # noqa: E402
from ipmc.analysis.surrogate import predict as predict_gp  # noqa: E402
from ipmc.study.experiments import unit_design  # noqa: E402

TARGETS = ("thrust", "net_lift_pair", "power")
GP = {"n_starts": 2, "seed": 0}
N_INITIAL, BATCH = 12, 4


def problem(u: np.ndarray) -> tuple[dict, dict]:
    """High fidelity ("UVLM") and low fidelity ("strip") outputs at unit points (n, 4)."""
    x1, x2, x3, x4 = u.T
    high = {
        "power": 0.5 * (1.0 + x1 + 0.5 * (x2 - 0.5) ** 2 + 0.3 * x3),
        "net_lift_pair": 1.0 + x1 - 4.0 * (x2 - 0.5) ** 2 + 0.4 * np.sin(3.0 * x3) - x4**2,
        "thrust": 0.35 - x1 + 0.1 * np.sin(3.0 * x2) + 0.2 * (x4 - 0.6) - 0.1 * x3,
    }
    low = {
        "power": 1.3 * high["power"] + 0.05 + 0.02 * np.sin(4.0 * x2),
        "net_lift_pair": 0.8 * high["net_lift_pair"] + 0.1 + 0.05 * np.sin(5.0 * x1 + x4),
        "thrust": 1.5 * high["thrust"] + 0.1 + 0.03 * np.cos(4.0 * x2) + 0.02 * x3,
    }
    return high, low


def hypervolume(lift, power, thrust, ref) -> float:
    """Area dominated by the feasible (thrust >= 0, net lift > 0) points and bounded by the
    reference point ``ref = (net lift, power)`` (maximise net lift, minimise power)."""
    idx = verified_front(lift, power, thrust, np.ones(len(lift), bool))
    idx = idx[(lift[idx] > ref[0]) & (power[idx] < ref[1])]
    order = idx[np.argsort(power[idx])]
    edges = np.r_[power[order], ref[1]]
    area, best = 0.0, ref[0]
    for k, i in enumerate(order):
        best = max(best, lift[i])
        area += (best - ref[0]) * (edges[k + 1] - edges[k])
    return float(area)


def _gp_models(u, high, idx):
    names = [f"x{j}" for j in range(u.shape[1])]
    out = {}
    for t in TARGETS:
        gp = fit_gp(
            {n: u[idx, j] for j, n in enumerate(names)},
            high[t][idx],
            name=t,
            bounds={n: (0.0, 1.0) for n in names},
            log_target=False,
            **GP,
        )
        out[t] = gp
    return out, names


def search(u, high, low, budget: int, kind: str) -> list[int]:
    """Run order of the candidates by search ``kind`` ("mf" or "gp")."""
    run = list(range(N_INITIAL))
    names = [f"x{j}" for j in range(u.shape[1])]
    while len(run) < budget:
        idx = np.array(run)
        if kind == "mf":
            models = fit_targets(
                u[idx],
                names,
                {t: high[t][idx] for t in TARGETS},
                {t: low[t][idx] for t in TARGETS},
                targets=TARGETS,
                max_iterations=3,
                **GP,
            )
            pred = {t: models[t].predict(u, low[t]) for t in TARGETS}
        else:
            gps, names = _gp_models(u, high, idx)
            cols = {n: u[:, j] for j, n in enumerate(names)}
            pred = {}
            for t in TARGETS:
                p = predict_gp(gps[t], cols, out_of_bounds="flag")
                pred[t] = (np.asarray(p.mean), np.asarray(p.std))
        free = np.setdiff1d(np.arange(len(u)), idx)
        verified = {
            "thrust": high["thrust"][idx],
            "net_lift_pair": high["net_lift_pair"][idx],
            "power_pair": 2 * high["power"][idx],
            "feasible": np.ones(idx.size, bool),
        }
        pick, _ = select_batch(
            u[free], {t: (m[free], s[free]) for t, (m, s) in pred.items()}, verified, BATCH
        )
        run += free[pick].tolist()[: budget - len(run)]
    return run


def trajectory(run, high, ref) -> list[tuple[int, float]]:
    lift, power, thrust = high["net_lift_pair"], 2 * high["power"], high["thrust"]
    out = []
    for n in range(N_INITIAL, len(run) + 1, BATCH):
        idx = np.array(run[:n])
        out.append((n, hypervolume(lift[idx], power[idx], thrust[idx], ref)))
    return out


def runs_to(traj, target) -> int | None:
    return next((n for n, hv in traj if hv >= target), None)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=int, default=96)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    u = unit_design("sobol", 4096, 4, 7)
    high, low = problem(u)
    power = 2 * high["power"]
    lift, thrust = high["net_lift_pair"], high["thrust"]
    front = verified_front(lift, power, thrust, np.ones(len(u), bool))
    ref = (float(lift[front].min()), float(power[front].max()))  # the true front's nadir
    true_hv = hypervolume(lift, power, thrust, ref)
    print(
        f"problem: 4096 Sobol candidates in [0, 1]^4; true front {front.size} designs, "
        f"hypervolume {true_hv:.5g} (reference net lift {ref[0]:.4g}, power {ref[1]:.4g})"
    )
    print(f"feasible candidates (thrust >= 0, net lift > 0): "
          f"{int(np.sum((high['thrust'] >= 0) & (high['net_lift_pair'] > 0)))}")  # fmt: skip
    result = {"true_hypervolume": true_hv, "budget": args.budget}
    for label, kind in (("(a) multi-fidelity search", "mf"), ("(b) UVLM-only GP search", "gp"),
                        ("(c) Sobol sampling", "sobol")):  # fmt: skip
        start = time.perf_counter()
        run = (
            list(range(args.budget)) if kind == "sobol" else search(u, high, low, args.budget, kind)
        )
        traj = trajectory(run, high, ref)
        n95 = runs_to(traj, 0.95 * true_hv)
        wall = time.perf_counter() - start
        shown = n95 if n95 is not None else f"> {args.budget}"
        print(f"{label}: runs to 95 % of the true hypervolume {shown}; final share "
              f"{traj[-1][1] / true_hv:.3f} after {traj[-1][0]} runs ({wall:.1f} s)")  # fmt: skip
        print("    hypervolume share by runs: "
              + ", ".join(f"{n}: {hv / true_hv:.3f}" for n, hv in traj))  # fmt: skip
        result[kind] = {"runs_to_95": n95, "trajectory": traj, "wall_s": wall}
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=1)


if __name__ == "__main__":
    main()
