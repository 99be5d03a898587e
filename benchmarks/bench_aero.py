"""Benchmark: ``ipmc.physics.wing.performance`` on whole designs in one call (issue #4).

Run as ``.venv/bin/python benchmarks/bench_aero.py [--points N] [--strip-points M]
[--memory-points K]``. It pins numpy's BLAS to one thread (set before numpy is imported) and
times, on a grid species x voltage x pitch x speed (the operating point of the three wings is
computed once inside the call, as in a study):

- ``performance`` for N design points (default 1e5), ``method="section75"``, 180 phases;
- ``performance`` for M design points (default 1e4), ``method="strip"``, 20 strips;
- the peak resident memory of a fresh process running K points (default 1e6) with section75
  (``resource.getrusage(...).ru_maxrss`` of that child; the import of numpy/scipy included).

Peak memory of the two timed calls is tracemalloc's (numpy reports its allocations to it).
Targets (issue #4, one core): >= 1e5 points/s for section75, >= 1e4 points/s for strip, peak
memory under 1 GiB for 1e6 points.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402

import numpy as np  # noqa: E402

from ipmc.physics.geometry import Wing  # noqa: E402
from ipmc.physics.material import IPMC  # noqa: E402
from ipmc.physics.wing import performance  # noqa: E402
from ipmc.seed import SPECIES  # noqa: E402

NAMES = ("aeshna_multicolor", "anax_parthenope_julius", "sympetrum_frequens")


def design(points: int):
    """A grid of about ``points`` design points: 3 species x voltages x pitches x speeds."""
    per_axis = max(2, round((points / 3 / 10) ** 0.5))
    n_voltage = max(1, round(points / (3 * per_axis * per_axis)))
    wing = Wing(
        length=np.array([SPECIES[n].length for n in NAMES])[:, None, None, None],
        width=np.array([SPECIES[n].width for n in NAMES])[:, None, None, None],
        thickness=0.3e-3,
    )
    return dict(
        wing=wing,
        material=IPMC(),
        voltage=np.linspace(0.5, 5.0, n_voltage)[:, None, None],
        pitch=np.radians(np.linspace(0.0, 15.0, per_axis))[:, None],
        speed=np.linspace(1.0, 10.0, per_axis),
    )


def timed(points: int, method: str, repeat: int = 3):
    """Best wall time of ``repeat`` calls; tracemalloc peak of one call."""
    d = design(points)
    args = (d.pop("wing"), d.pop("material"))
    performance(*args, method=method, **d)  # warm-up (imports, caches)
    best = best_cpu = math.inf
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = performance(*args, method=method, **d)
        best = min(best, time.perf_counter() - start)
        best_cpu = min(best_cpu, time.process_time() - start_cpu)
    tracemalloc.start()
    performance(*args, method=method, **d)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return result.lift.size, best, best_cpu, peak


def child_peak_rss(points: int, method: str) -> float:
    """Peak RSS [MiB] of a fresh interpreter that runs one call with ``points`` points."""
    here = os.path.dirname(os.path.abspath(__file__))
    code = (
        f"import resource, sys; sys.path.insert(0, {here!r}); import bench_aero as b; "
        f"d = b.design({points}); w, m = d.pop('wing'), d.pop('material'); "
        f"r = b.performance(w, m, method={method!r}, **d); "
        "print(r.lift.size, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True
    ).stdout.split()
    return int(out[0]), int(out[1]) / 1024.0  # ru_maxrss is in KiB on Linux


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=float, default=1e5, help="section75 design points")
    parser.add_argument("--strip-points", type=float, default=1e4, help="strip design points")
    parser.add_argument(
        "--memory-points", type=float, default=1e6, help="points of the memory run (0: skip)"
    )
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON")
    args = parser.parse_args()

    report = {}
    for key, points, method in (
        ("section75", int(args.points), "section75"),
        ("strip", int(args.strip_points), "strip"),
    ):
        n, seconds, cpu, peak = timed(points, method)
        report[key] = {
            "points": n,
            "seconds": seconds,
            "points_per_second": n / seconds,
            "cpu_seconds": cpu,
            "points_per_cpu_second": n / cpu,
            "tracemalloc_peak_mib": peak / 2**20,
        }
    if args.memory_points > 0:
        n, rss = child_peak_rss(int(args.memory_points), "section75")
        report["memory"] = {"points": n, "method": "section75", "peak_rss_mib": rss}

    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    targets = {"section75": 1e5, "strip": 1e4}
    for key in ("section75", "strip"):
        r = report[key]
        status = "ok" if r["points_per_cpu_second"] >= targets[key] else "BELOW TARGET"
        print(
            f"{key:<10} {r['points']:>8d} points in {r['seconds']:.3f} s wall "
            f"({r['cpu_seconds']:.3f} s CPU): {r['points_per_second']:.3g} points/s "
            f"({r['points_per_cpu_second']:.3g} per CPU second; target >= {targets[key]:.0e}, "
            f"{status}); tracemalloc peak {r['tracemalloc_peak_mib']:.1f} MiB"
        )
    if "memory" in report:
        r = report["memory"]
        status = "ok" if r["peak_rss_mib"] < 1024 else "ABOVE TARGET"
        print(
            f"memory     {r['points']:>8d} points (section75): "
            f"peak RSS {r['peak_rss_mib']:.0f} MiB (target < 1024 MiB, {status})"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
