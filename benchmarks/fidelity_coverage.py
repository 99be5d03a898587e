"""The held-out 90 % coverage of the fidelity stage's multi-fidelity surrogates, with and
without the leave-one-out interval calibration (``fidelity.calibrate``).

Run as ``.venv/bin/python benchmarks/fidelity_coverage.py [--results DIR] [--config FILE]``
after the fidelity stage (``results/fidelity/{species}.nc`` and ``{species}/{target}.json``).
It prints, per species and target, the coverage the stage's audit recorded (calibrated), the
interval scale, and the coverage of the same fit without the calibration (a refit of the cube
with ``calibrate: false``; same GP settings and seeds).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml

from ipmc.stages.fidelity_fit import fit_target
from ipmc.study.config import check_config
from ipmc.study.io import load_netcdf, read_json

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default="results")
    ap.add_argument("--config", default=str(REPO / "config/config.yaml"))
    args = ap.parse_args()
    cfg = check_config(
        yaml.safe_load(Path(args.config).read_text()),
        REPO / "workflow/schemas/config.schema.yaml",
    )
    fid = cfg["fidelity"]
    settings = {k: fid[k] for k in ("attached_min", "max_iterations", "gp", "calibrate")}
    root = Path(args.results) / "fidelity"
    for cube_path in sorted(root.glob("*.nc")):
        if cube_path.stem.endswith("_sobol"):
            continue
        cube = load_netcdf(cube_path)
        for target in fid["targets"]:
            doc = read_json(root / cube_path.stem / f"{target}.json")
            rep = doc.get("audit", doc)
            cal = rep["multi_fidelity"]["coverage"]["0.9"]
            _, raw = fit_target(cube, target, {**settings, "calibrate": False})
            print(
                f"{cube_path.stem} {target}: {rep['n_test']} held-out points, coverage_90 "
                f"calibrated {cal:.3f} (scale {rep.get('interval_scale', float('nan')):.3f}), "
                f"uncalibrated {raw['multi_fidelity']['coverage']['0.9']:.3f}"
            )


if __name__ == "__main__":
    main()
