"""Two fronts of the design stage side by side: a polishing budget's effect on the answer.

Run as ``.venv/bin/python benchmarks/compare_fronts.py LABEL=FRONT.nc[:JOB.log] ...``: for each
front file (``results/design/fronts/{front}.nc`` of a run) its size, its largest net lift of a
pair, its power range and its hypervolume in (net lift of a pair, input power of a pair), with
one reference point for all (zero net lift, 1.05 times the largest power of any of them), and,
with the job's log (``results/logs/design_polish/design_{front}.log``), the job's CPU time
(``ipmc.stages.common.RESOURCES``, its last line). The polishing is stochastic: two budgets
differ by their noise too, so the comparison is of the hypervolumes' relative difference
against the size of the change.
"""

from __future__ import annotations

import argparse
import re

import numpy as np
import xarray as xr

from ipmc.analysis.design_search.front import hypervolume_2d


def _cpu(log: str | None) -> str:
    if not log:
        return ""
    text = open(log, encoding="utf-8").read()
    found = re.findall(r"job resources: cpu ([0-9.]+) s", text)
    return f", job CPU {float(found[-1]):.0f} s" if found else ""


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fronts", nargs="+", help="LABEL=FRONT.nc[:JOB.log]")
    args = parser.parse_args(argv)
    runs = []
    for item in args.fronts:
        label, _, rest = item.partition("=")
        path, _, log = rest.partition(":")
        with xr.open_dataset(path) as ds:
            runs.append((label, ds["net_lift_pair"].values, ds["power_pair"].values, log))
    power_max = max(float(np.max(p)) for _, _, p, _ in runs if p.size)
    reference = np.array([0.0, 1.05 * power_max])  # minimised: -net lift, power
    base = None
    for label, lift, power, log in runs:
        hv = hypervolume_2d(np.stack([-lift, power], axis=1), reference) if lift.size else 0.0
        base = hv if base is None else base
        print(
            f"{label}: {lift.size} designs, net lift of a pair up to {1e3 * lift.max():.4g} mN, "
            f"power {1e3 * power.min():.4g} to {1e3 * power.max():.4g} mW, hypervolume "
            f"{hv:.6g} N W ({hv / base - 1.0:+.2%} against the first){_cpu(log)}"
        )


if __name__ == "__main__":
    main()
