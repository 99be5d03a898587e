"""A real Snakemake run of a study that reaches outside the strip theory's validity domain
(docs/validity.md): the cube marks those points (invalid_reason 5, outputs NaN, counted), and
the report states the count and prints none of the numbers the solver gives there.

The tiny study with its operating grid's speed axis moved down to 0.1 m/s (inside the config
schema's (0, 100] m/s), the other studies and stages off: one solver job per study and the
report (about 2 minutes on the loaded 2-core machine).
"""

from __future__ import annotations

import html
import re

import numpy as np
import yaml

from ipmc.physics import units
from ipmc.physics.validity import strip_validity
from ipmc.physics.wing import performance
from ipmc.report.blocks import fmt
from ipmc.seed import SPECIES
from ipmc.study.adapters import nominal_model, performance_options
from tests.fixtures.tiny_config import tiny_config
from tests.workflow.conftest import load_cube, run_snakemake

SLOW = 0.1  # [m/s]


def _config(tmp_path):
    config = tiny_config()
    grid = config["studies"]["operating_grid"]
    grid["speed"] = {"values": [SLOW, 2.0, 4.0]}
    grid["chunk_size"] = 100
    for study in ("material_sweeps", "monte_carlo"):
        config["studies"][study]["enabled"] = False
    for stage in ("uncertainty", "surrogates", "fidelity", "sensitivity", "calibration", "design"):
        config[stage]["enabled"] = False
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return config, path


def _solver_without_mask(config, cube):
    """The strip theory's numbers at the slow points, called directly (no mask), and the
    physics' verdict on them: (outside, {output: values}) over (species, method, voltage, pitch)."""
    model = config["model"]
    material, aero = nominal_model(model)
    out = {"outside": [], "lift": [], "thrust": [], "power": [], "net_lift_pair": []}
    for s in cube["species"].values:
        for m in cube["aero_method"].values:
            v = cube["voltage"].values[:, None]
            perf = performance(
                SPECIES[str(s)], material, pitch=np.radians(cube["pitch"].values), speed=SLOW,
                voltage=v, method=str(m), aero=aero, **performance_options(model),
            )  # fmt: skip
            verdict = strip_validity(
                SPECIES[str(s)], frequency=perf.frequency, speed=SLOW,
                tip_deflection=perf.tip_deflection, method=str(m),
            )  # fmt: skip
            out["outside"].append(~verdict.valid & perf.coupling_converged)
            for name in ("lift", "thrust", "power", "net_lift_pair"):
                out[name].append(getattr(perf, name))
    shape = (cube.sizes["species"], cube.sizes["aero_method"], *np.shape(out["lift"][0]))
    return {k: np.array(v).reshape(shape) for k, v in out.items()}


def _shown(values) -> set[str]:
    """How the report may print a load: 3 significant digits in N (W) and in gram-force."""
    values = np.asarray(values, dtype=float).ravel()
    values = values[np.isfinite(values)]
    return {fmt(x) for x in values} | {fmt(units.newton_to_gram_force(x)) for x in values}


def test_a_study_outside_the_domain_is_masked_counted_and_never_printed(tmp_path):
    config, path = _config(tmp_path)
    run_snakemake(tmp_path, configfile=path, timeout=1200)
    cube = load_cube(tmp_path / "results/cubes/operating_grid.nc")
    slow = cube.sel(speed=SLOW).transpose("species", "aero_method", "voltage", "pitch")
    ref = _solver_without_mask(config, slow)
    assert ref["outside"].any()  # premise: the physics puts the slow points outside
    reason = slow["invalid_reason"].values
    np.testing.assert_array_equal(reason[ref["outside"]], 5)
    for name in ("lift", "thrust", "power", "net_lift_pair"):
        assert np.isnan(slow[name].values[ref["outside"]]).all(), name
    n_outside = int((cube["invalid_reason"].values == 5).sum())
    assert cube.attrs["n_invalid_outside_strip_validity"] == n_outside >= ref["outside"].sum()
    assert (cube["invalid_reason"].sel(speed=4.0).values == 0).any()

    page = html.unescape(re.sub(r"<[^>]+>", " ", (tmp_path / "results/report/index.html")
                                .read_text()))  # fmt: skip
    n_points = int(cube.attrs["n_points"]) + int(
        load_cube(tmp_path / "results/cubes/frequency_response.nc").attrs["n_points"]
    )
    assert f"Points without numbers. {n_outside} of the {n_points} points" in page
    # no number the solver gives outside the domain, unless a valid point prints the same
    forbidden = _shown([ref[k][ref["outside"]] for k in ("lift", "thrust", "power")])
    forbidden |= _shown(ref["net_lift_pair"][ref["outside"]])
    valid = cube["invalid_reason"].values == 0
    allowed = set()
    for name in ("lift", "thrust", "power", "net_lift_pair", "wing_mass", "frequency"):
        allowed |= _shown(cube[name].values[valid])
    for axis in ("voltage", "pitch", "speed"):  # the grid's own coordinates
        allowed |= {fmt(x) for x in cube[axis].values}
    assert len(forbidden - allowed) >= 10  # the check has numbers to look for
    words = set(re.findall(r"-?[0-9][0-9.e+-]*", page.replace("−", "-")))
    leaked = sorted((forbidden - allowed) & words)
    assert not leaked, leaked
