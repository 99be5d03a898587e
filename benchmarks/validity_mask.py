"""What the design search's strip-validity mask excludes, by flight speed (docs/validity.md sec. 7).

Run as ``.venv/bin/python benchmarks/validity_mask.py [--n-geometries 1024]`` (about 20 s on
one core). The design box of ``config/config.yaml`` (``design.bounds``, ``design.method``),
the design search's own nested Sobol sample (``sample_unit``, seed 1, 16 conditions per
geometry) evaluated by ``ipmc.analysis.design_search.space.evaluate_sample`` with its mask
(``ipmc.study.validity.valid_points``; the output ``strip_validity``), and per speed band the
fraction of points it excludes, by the bound they break.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from ipmc.analysis.design_search.space import design_space, evaluate_sample, sample_unit

CONFIG = Path(__file__).resolve().parents[1] / "config" / "config.yaml"
BANDS = ((1.0, 10.0), (1.0, 1.5), (1.5, 2.0), (2.0, 3.0), (3.0, 10.0))  # [m/s]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-geometries", type=int, default=1024)
    args = parser.parse_args()
    design = yaml.safe_load(CONFIG.read_text())["design"]
    bounds = {k: (v["min"], v["max"]) for k, v in design["bounds"].items()}
    space = design_space(bounds, method=design["method"])
    u_g, u_c = sample_unit(space, args.n_geometries, 16, seed=1)
    values, out = evaluate_sample(space, u_g, u_c)
    code = out["strip_validity"]
    speed = np.broadcast_to(values["speed"], code.shape)
    print(
        f"design box of config.yaml, method {design['method']}: {code.size} points "
        f"({args.n_geometries} geometries x 16 conditions, seed 1); excluded by the mask:"
    )
    for lo, hi in BANDS:
        at = (speed >= lo) & (speed <= hi)
        print(
            f"  speed {lo:g}-{hi:g} m/s: {int(at.sum()):6d} points, "
            f"{(code[at] != 0).mean():6.1%} outside ({(code[at] == 1).mean():6.1%} hd/U, "
            f"{(code[at] == 2).mean():5.1%} k, {(code[at] == 3).mean():6.1%} AR)"
        )


if __name__ == "__main__":
    main()
