"""Benchmark: CPU seconds per design point of each study kind and method (the cost estimate).

Run as ``.venv/bin/python benchmarks/bench_point_cost.py [--points N] [--repeat R]``. It pins
numpy's BLAS to one thread (as a chunk job with ``threads: 1``), takes the default studies of
``config/config.yaml`` (defaults filled by :func:`ipmc.study.config.check_config`), restricts
each to one aerodynamic method, and times :func:`ipmc.study.cube.evaluate_chunk` on its first
``N`` points with ``time.process_time`` (CPU time of this process: on a shared machine the
other processes inflate it less than the wall time), best of ``R``, at two model settings,
``n_phase, n_strips = 180, 20`` (the default) and ``64, 8``. The line through the two gives
``(a, b)`` of :data:`ipmc.study.cost.POINT_COST_S` (seconds per point ``a + b work``, work =
``n_phase`` for section75, ``n_phase n_strips`` for strip), printed beside the constants.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from ipmc.study.config import check_config, load_config, study_spec  # noqa: E402
from ipmc.study.cost import POINT_COST_S  # noqa: E402
from ipmc.study.cube import evaluate_chunk  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SETTINGS = ((180, 20), (64, 8))  # (n_phase, n_strips)


def seconds_per_point(spec: dict, n: int, repeat: int) -> float:
    """Best CPU seconds per point over ``repeat`` evaluations of the first ``n`` points."""
    spec = {**spec, "chunk_size": n}
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        evaluate_chunk(spec, 0)
        best = min(best, time.process_time() - t0)
    return best / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=2000, help="points per timing")
    parser.add_argument("--repeat", type=int, default=3, help="repeats (best kept)")
    args = parser.parse_args()
    config = check_config(
        load_config(REPO / "config/config.yaml"), REPO / "workflow/schemas/config.schema.yaml"
    )
    print(f"load average {os.getloadavg()[0]:.2f}; CPU us per point (a [us], b [ns])")
    for name in config["studies"]:
        spec = study_spec(config, name)
        for method in spec.get("method", [None]):
            one = spec if method is None else {**spec, "method": [method]}
            work, cost = [], []
            for n_phase, n_strips in SETTINGS if method else SETTINGS[:1]:
                model = {**spec["model"], "n_phase": n_phase, "n_strips": n_strips}
                cost.append(seconds_per_point({**one, "model": model}, args.points, args.repeat))
                work.append(n_phase * (n_strips if method == "strip" else 1))
            b = (cost[0] - cost[1]) / (work[0] - work[1]) if method else 0.0
            a = cost[0] - b * work[0]
            a0, b0 = POINT_COST_S[spec["kind"], method]
            print(
                f"{spec['kind']:<20} {method or '-':<10} default {cost[0] * 1e6:8.2f}  "
                f"a {a * 1e6:6.2f} b {b * 1e9:6.2f}   POINT_COST_S a {a0 * 1e6:6.2f} "
                f"b {b0 * 1e9:6.2f}"
            )


if __name__ == "__main__":
    main()
