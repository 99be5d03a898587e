"""The held-out 90 % coverage of the multi-fidelity surrogates' intervals, old calibration
against new, from a study's results.

Run as ``.venv/bin/python benchmarks/coverage.py [--results DIR] [--config FILE]``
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
  search, every training point of the fidelity stage (both of whose designs are space-filling);
- ``cv8`` (design search only, a diagnostic of the leave-one-out at fixed hyperparameters):
  the same order statistic of cross-conformal scores (Vovk 2015, Ann. Math. Artif. Intell.
  74:9-28): the space-filling runs in 8 folds, each scored by a refit, hyperparameters and
  all, on every other training run (8 more fits per target).

Printed per surrogate: the number of held-out points, of scoring points, and per method the
scale and the held-out coverage ``k/n`` with its Clopper-Pearson 90 % interval (what the
coverage could be, given ``k`` of ``n``), beside the 5-95 % range of ``k/n`` that a correct
90 % interval gives on ``n`` points (binomial). The held-out points enter only the coverage.
Saved with its header by ``benchmarks/make_performance_md.py --run coverage`` (the registry's
command reads ``results/`` of the repository; the output names the folders it read, links
resolved).
"""

from __future__ import annotations

import argparse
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
FOLDS = 8
"""Folds of the cross-conformal diagnostic (8 refits of the design-space surrogate)."""


def scales(z: np.ndarray, scoring: np.ndarray, cv=None) -> dict[str, float]:
    """The interval scale of each method of the module docstring (``cv``: the cross-conformal
    scores, when computed)."""
    out = {
        "gp": 1.0,
        "old": float(np.quantile(np.abs(z), 0.9)) / Z90,
        "new": interval_scale(z[scoring]),
    }
    if cv is not None:
        out[f"cv{FOLDS}"] = interval_scale(cv)
    return out


def line(name: str, y, mean, std, z, scoring, cv=None) -> str:
    """One surrogate's line: held-out coverage per method with its Clopper-Pearson 90 %
    interval, beside the binomial range of a correct 90 % interval."""
    r = np.abs(np.asarray(y, float) - mean) / std
    n = r.size
    lo, hi = binom.ppf([0.05, 0.95], n, 0.9) / n
    parts = [f"{name}: n_holdout {n} n_score {int(scoring.sum())} (correct: {lo:.2f}-{hi:.2f})"]
    for m, c in scales(z, scoring, cv).items():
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


def design_lines(root: Path, mf, folds: bool = True) -> list[str]:
    """The design-space surrogate of the multi-fidelity search, per target (``folds``: with
    the cross-conformal diagnostic, :func:`cross_scores`)."""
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
    cv = cross_scores(table, train, names, mf) if folds else {}
    for t in DESIGN_TARGETS:
        m = models[t]
        mean, std = m.predict(table["u"][test], table[f"strip_{t}"][test])
        y = table[f"uvlm_{t}"][test]
        out.append(line(f"design {t}", y, mean, std, m.loo_z, initial, cv.get(t)))
    return out


def cross_scores(table, train, names, mf) -> dict[str, np.ndarray]:
    """Cross-conformal scores of the space-filling training runs, hyperparameters refitted
    (a diagnostic of the fixed-hyperparameter leave-one-out): run ``j`` of them in fold
    ``j % FOLDS``; each fold's runs scored by the surrogate fitted, hyperparameters and all, on
    every other training run (acquired ones included)."""
    idx = np.flatnonzero(train)
    initial = idx[table["split"][idx] == 0]
    scores: dict[str, list] = {t: [] for t in DESIGN_TARGETS}
    for f in range(FOLDS):
        fold = initial[f::FOLDS]
        keep = train.copy()
        keep[fold] = False
        models = fit_on(table, keep, names, {"mf": {**mf, "calibrate": False}})
        for t in DESIGN_TARGETS:
            mean, std = models[t].predict(table["u"][fold], table[f"strip_{t}"][fold])
            scores[t].append((table[f"uvlm_{t}"][fold] - mean) / std)
    return {t: np.concatenate(v) for t, v in scores.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default="results")
    ap.add_argument("--config", default=str(REPO / "config/config.yaml"))
    ap.add_argument("--no-cv", action="store_true", help="skip the cross-conformal diagnostic")
    args = ap.parse_args()
    cfg = check_config(
        yaml.safe_load(Path(args.config).read_text()),
        REPO / "workflow/schemas/config.schema.yaml",
    )
    root = Path(args.results)
    print(
        "held-out 90 % coverage k/n [Clopper-Pearson 90 % interval] per interval scale: gp (the "
        "GP's own), old (np.quantile of all training points' |z|), new (conformal order "
        f"statistic of the scoring points' |z|); read {(root / 'fidelity').resolve()} and "
        f"{(root / 'design').resolve()}",
        flush=True,
    )
    for text in fidelity_lines(root, cfg["fidelity"]):
        print(text, flush=True)
    for text in design_lines(root, cfg["design"]["mf"], folds=not args.no_cv):
        print(text, flush=True)


if __name__ == "__main__":
    main()
