"""The held-out 90 % coverage of the multi-fidelity surrogates' intervals, old calibration
against new, from a study's results.

Run as ``.venv/bin/python benchmarks/coverage.py [--results DIR] [--design-results DIR]
[--config FILE] [--out FILE]``
after the fidelity stage (``results/fidelity/{species}.nc``) and the multi-fidelity design
search (``results/design/mf/points.nc``, ``results/design/mf/uvlm/*.json``). Each surrogate is
refitted from those files exactly as its stage fits it, with the GP's own intervals
(``calibrate: false``), and its standardised exact leave-one-out residuals ``z``
(:func:`ipmc.analysis.fidelity.loo_residuals`) give the interval scale of each method:

- ``gp``: 1 (the GP's own intervals);
- ``old``: ``np.quantile(|z|, 0.9) / 1.645`` over every training point (the calibration before
  the conformal one);
- ``new``: :func:`ipmc.analysis.fidelity.interval_scale` (the jackknife conformal order
  statistic) over the training points that score: the space-filling initial runs of the design
  search, every training point of the fidelity stage (both of whose designs are space-filling).

Printed per surrogate: the number of held-out points, of scoring points, and per method the
scale and the held-out coverage ``k/n`` with its Clopper-Pearson 90 % interval (what the
coverage could be, given ``k`` of ``n``), beside the 5-95 % range of ``k/n`` that a correct
90 % interval gives on ``n`` points (binomial). The held-out points enter only the coverage.
``--out FILE`` also writes the output under the header of ``benchmarks/make_performance_md.py``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import yaml
from scipy.stats import binom, binomtest

from ipmc.analysis.design_search.mf import TARGETS as DESIGN_TARGETS
from ipmc.analysis.design_search.mf import Z90
from ipmc.analysis.fidelity import interval_scale, loo_residuals, predict
from ipmc.stages.design_mf import fit_on, runs_table, training_mask
from ipmc.stages.fidelity_fit import _columns, _masks, fit_target
from ipmc.study.config import check_config
from ipmc.study.io import load_netcdf, read_json

REPO = Path(__file__).resolve().parents[1]
METHODS = ("gp", "old", "new")


def scales(z: np.ndarray, scoring: np.ndarray) -> dict[str, float]:
    """The interval scale of each method of the module docstring."""
    return {
        "gp": 1.0,
        "old": float(np.quantile(np.abs(z), 0.9)) / Z90,
        "new": interval_scale(z[scoring]),
    }


def line(name: str, y, mean, std, z, scoring) -> str:
    """One surrogate's line: held-out coverage per method with its Clopper-Pearson 90 %
    interval, beside the binomial range of a correct 90 % interval."""
    r = np.abs(np.asarray(y, float) - mean) / std
    n = r.size
    lo, hi = binom.ppf([0.05, 0.95], n, 0.9) / n
    parts = [f"{name}: n_holdout {n} n_score {int(scoring.sum())} (correct: {lo:.2f}-{hi:.2f})"]
    for m, c in scales(z, scoring).items():
        k = int(np.sum(r <= Z90 * c))
        ci = binomtest(k, n).proportion_ci(confidence_level=0.9, method="exact")
        parts.append(f"{m} {c:.3f}: {k / n:.3f} [{ci.low:.2f}, {ci.high:.2f}]")
    return "  ".join(parts)


def fidelity_lines(root: Path, fid) -> list[str]:
    """The fidelity stage's surrogates, per species and target."""
    settings = {k: fid[k] for k in ("attached_min", "max_iterations", "gp")}
    out = []
    for cube_path in sorted((root / "fidelity").glob("*.nc")):
        if cube_path.stem.endswith("_sobol"):
            continue
        cube = load_netcdf(cube_path)
        for target in fid["targets"]:
            s, _ = fit_target(cube, target, {**settings, "calibrate": False})
            test = _masks(cube, target, float(settings["attached_min"]))["test"]
            p = predict(
                s,
                _columns(cube, test),
                low_fidelity=cube[f"strip_{target}"].values[test],
                out_of_bounds="flag",
            )
            e, sd = loo_residuals(s)
            y = cube[f"uvlm_{target}"].values[test]
            name = f"fidelity {cube_path.stem} {target}"
            out.append(line(name, y, p.mean, p.std, e / sd, np.ones(s.n_train, bool)))
    return out or [f"fidelity: no cube under {root / 'fidelity'}"]


def design_lines(root: Path, mf) -> list[str]:
    """The design-space surrogate of the multi-fidelity search, per target."""
    points = root / "design" / "mf" / "points.nc"
    blocks = sorted((root / "design" / "mf" / "uvlm").glob("*.json"))
    if not points.exists() or not blocks:
        return [f"design: no {points} or no UVLM records beside it"]
    ds = load_netcdf(points)
    names = [v.decode() for v in ds["input"].values.tolist()]
    records = sorted(
        (r for b in blocks for r in read_json(b)["points"]), key=lambda r: (r["round"], r["index"])
    )
    table = runs_table(records, names)
    train = training_mask(table)
    test = (table["split"] == 1) & (table["reason"] == 0)
    models = fit_on(table, train, names, {"mf": {**mf, "calibrate": False}})
    initial = table["split"][train] == 0
    out = [
        f"design: {int(train.sum())} training runs ({int(initial.sum())} space-filling initial, "
        f"{int((~initial).sum())} acquired), {int(test.sum())} held-out; points.nc of "
        f"config_sha256 {str(ds.attrs.get('config_sha256'))[:12]}, {ds.attrs.get('date_created')}"
    ]
    for t in DESIGN_TARGETS:
        m = models[t]
        mean, std = m.predict(table["u"][test], table[f"strip_{t}"][test])
        out.append(line(f"design {t}", table[f"uvlm_{t}"][test], mean, std, m.loo_z, initial))
    return out


def _commit() -> str:
    def git(*a):
        return subprocess.run(["git", *a], cwd=REPO, capture_output=True, text=True).stdout

    dirty = git("status", "--porcelain", "--untracked-files=no").strip()
    return git("rev-parse", "--short", "HEAD").strip() + ("+dirty" if dirty else "")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default="results")
    ap.add_argument(
        "--design-results", default=None, help="the design search's (default --results)"
    )
    ap.add_argument("--config", default=str(REPO / "config/config.yaml"))
    ap.add_argument("--out", default=None, help="also write the output here, under a header")
    args = ap.parse_args()
    load_before = " ".join(Path("/proc/loadavg").read_text().split()[:3])
    t0 = time.perf_counter()
    cfg = check_config(
        yaml.safe_load(Path(args.config).read_text()),
        REPO / "workflow/schemas/config.schema.yaml",
    )
    root = Path(args.results)
    lines = [
        "held-out 90 % coverage k/n [Clopper-Pearson 90 % interval] per interval scale: gp (the "
        "GP's own), old (np.quantile of all training points' |z|), new (conformal order "
        "statistic of the scoring points' |z|)"
    ]
    print(lines[0], flush=True)
    design_root = Path(args.design_results or args.results)
    for part in (
        fidelity_lines(root, cfg["fidelity"]),
        design_lines(design_root, cfg["design"]["mf"]),
    ):
        for text in part:
            print(text, flush=True)
            lines.append(text)
    if args.out:
        head = {
            "command": " ".join([".venv/bin/python", *sys.argv]),
            "commit": _commit(),
            "date": datetime.now(UTC).strftime("%Y-%m-%dT%H:%MZ"),
            "wall": f"{time.perf_counter() - t0:.0f} s",
            "load average before": load_before,
            "load average after": " ".join(Path("/proc/loadavg").read_text().split()[:3]),
        }
        text = "".join(f"# {k}: {v}\n" for k, v in head.items()) + "\n".join(lines) + "\n"
        Path(args.out).write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
