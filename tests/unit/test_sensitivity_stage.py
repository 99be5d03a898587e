"""The surrogate half of stage `sensitivity` (ipmc.stages.sensitivity_surrogate through
ipmc.stages.sensitivity.sobol_study) and the report's facts (ipmc.report.sensitivity_facts), on
the small study of tests/unit/test_sensitivity.py (three uncertain inputs, 32 phases).

The numbers themselves are checked by tests/unit/test_sensitivity_posterior.py and
tests/validation/test_posterior_sobol.py; here: the wiring (which surrogate is used and why,
the variables and their names, the solver's indices unchanged, the file round trip, bit-for-bit
reproducibility) and the display rule.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
import xarray as xr
from threadpoolctl import threadpool_limits

from ipmc.analysis import surrogate
from ipmc.analysis.sensitivity import AGREEMENT_CODES, INDICES, performance_model
from ipmc.report.sensitivity_facts import (
    AGREEMENT_WORDS,
    has_surrogate,
    index_rows,
    target_summary,
)
from ipmc.seed import SPECIES
from ipmc.stages.sensitivity import run_sobol, sobol_study, study_problem
from ipmc.study.formats import sensitivity as names
from ipmc.study.io import JSON_HASH_KEY, CorruptFileError, load_netcdf, verify_netcdf, write_netcdf
from tests.unit.test_sensitivity import SETTINGS, SPEC

SPECIES_NAME = "sympetrum_frequens"
GP = {
    "nu": 2.5,
    "n_starts": 1,
    "seed": 0,
    "length_scale_bounds": [1e-2, 1e3],
    "constant_bounds": [1e-3, 1e4],
    "noise_bounds": [1e-8, 1e-1],
    "variance_calibration": "loo",
}
SURROGATE_SETTINGS = {
    **SETTINGS,
    "targets": ["lift", "thrust"],
    "surrogate": True,
    "surrogate_source": "auto",
    "surrogate_gate": {"q2_min": 0.9, "n_check": 32, "seed": 3},
    "posterior": {"n_realizations": 8, "seed": 11},
    "local_surrogate": {"n_train": 40, "design": "lhs", "quantile": 1e-6, "seed": 5, "gp": GP},
}


@pytest.fixture(autouse=True)
def _one_thread():
    with threadpool_limits(1):
        yield


@pytest.fixture(scope="module")
def global_surrogates():
    """GPs over the three inputs plus voltage [1, 5] V and speed [3, 5] m/s (as the surrogate
    stage fits them), on 48 points: a coarse global fit."""
    _, transform = study_problem(SPEC, SPECIES_NAME)
    rng = np.random.default_rng(7)
    u = 0.001 + 0.998 * rng.random((48, 5))
    x = dict(transform(u[:, :3]))
    x["voltage"], x["speed"] = 1.0 + 4.0 * u[:, 3], 3.0 + 2.0 * u[:, 4]
    model = performance_model(
        SPECIES[SPECIES_NAME], pitch=np.radians(6.5), targets=("lift", "thrust"), n_phase=32
    )
    y = model(x)
    edges = transform(np.array([[0.001] * 3, [0.999] * 3]))
    bounds = {n: (float(edges[n][0]), float(edges[n][1])) for n in edges}
    bounds.update(voltage=(1.0, 5.0), speed=(3.0, 5.0))
    with threadpool_limits(1):
        return {
            t: surrogate.fit(x, y[t], name=t, bounds=bounds, n_starts=1, log_target=False)
            for t in ("lift", "thrust")
        }


@pytest.fixture(scope="module")
def study(global_surrogates):
    with threadpool_limits(1):
        return sobol_study(SPEC, SPECIES_NAME, SURROGATE_SETTINGS, global_surrogates)


def test_the_surrogate_variables_and_their_names(study):
    post = names.POSTERIOR_VARIABLES
    dims3 = ("target", "input", "index")
    for name in (*post.values(), names.DIRECT, names.DIRECT_CONF, names.AGREEMENT, names.AGREE):
        assert study[name].dims == dims3, name
    per_target = (
        names.Q2, names.VARIANCE_RATIO, names.RESOLUTION, names.GATE_PASSED, names.GATE_REASON,
        names.SOURCE, names.SOURCE_REASON, names.STATUS, names.N_CLIPPED, names.N_AGREE,
        names.N_INSIDE, *names.Q2_BY_SOURCE.values(), *names.VARIANCE_RATIO_BY_SOURCE.values(),
    )  # fmt: skip
    for name in per_target:
        assert study[name].dims == ("target",), name
    assert list(study["index"].values) == ["S1", "ST"]
    assert set(np.unique(study[names.AGREEMENT].values)) <= set(AGREEMENT_CODES)
    assert study.attrs["q2_min"] == 0.9 and study.attrs["n_check"] == 32
    assert study.attrs["agreement_rule"].startswith("agree where")


def test_the_better_surrogate_by_q2_is_used_and_said_so(study):
    for t in ("lift", "thrust"):
        q2g = float(study[names.Q2_BY_SOURCE["global"]].sel(target=t))
        q2l = float(study[names.Q2_BY_SOURCE["local"]].sel(target=t))
        assert math.isfinite(q2g) and math.isfinite(q2l)
        best = "global" if q2g >= q2l else "local"
        assert str(study[names.SOURCE].sel(target=t).values) == best
        assert float(study[names.Q2].sel(target=t)) == max(q2g, q2l)
        assert "auto: the larger Q²" in str(study[names.SOURCE_REASON].sel(target=t).values)
        passed = bool(study[names.GATE_PASSED].sel(target=t))
        assert passed == (max(q2g, q2l) >= 0.9)
        assert float(study[names.RESOLUTION].sel(target=t)) == pytest.approx(
            max(0.0, 1.0 - max(q2g, q2l)), abs=1e-15
        )


def test_the_solver_indices_are_unchanged_and_on_the_index_dim(study):
    plain = sobol_study(SPEC, SPECIES_NAME, SURROGATE_SETTINGS | {"surrogate": False})
    assert names.AGREEMENT not in plain and not has_surrogate(plain)
    for key in ("S1", "S1_conf", "ST", "ST_conf", "morris_mu_star"):
        np.testing.assert_array_equal(study[key].values, plain[key].values)
    np.testing.assert_array_equal(study[names.DIRECT].sel(index="ST").values, plain["ST"].values)


def test_reproducible_bit_for_bit_and_the_file_round_trip(study, global_surrogates, tmp_path):
    again = sobol_study(SPEC, SPECIES_NAME, SURROGATE_SETTINGS, global_surrogates)
    xr.testing.assert_identical(study, again)
    back = xr.open_dataset(write_netcdf(study, tmp_path / "s.nc")).load()
    assert back[names.AGREE].dtype == bool and back[names.GATE_PASSED].dtype == bool
    assert back[names.SOURCE].values.tolist() == study[names.SOURCE].values.tolist()
    np.testing.assert_array_equal(
        back[names.POSTERIOR_VARIABLES["upper"]], study["surrogate_upper"]
    )
    assert index_rows(back) == index_rows(study)


def test_the_stage_reads_verified_surrogates_and_writes_a_sealed_file(
    study, global_surrogates, tmp_path
):
    """run_sobol reads the surrogate stage's files through the verifying reader (a file changed
    after it was written is refused, naming it, before any work) and writes its result sealed
    (content hash and checksums, read back by the verifying reader)."""
    paths = [surrogate.save(s, tmp_path / f"{t}.nc")[0] for t, s in global_surrogates.items()]
    out = tmp_path / "sensitivity.nc"
    result = run_sobol(SPEC, SPECIES_NAME, SURROGATE_SETTINGS, paths, out, command="test")
    verify_netcdf(out)
    back = load_netcdf(out)
    xr.testing.assert_identical(back.drop_attrs(), result.drop_attrs())
    # the solver's part does not depend on the surrogates; the rest comes from the reloaded ones
    for name in ("S1", "ST", names.DIRECT, names.SOURCE, names.GATE_PASSED):
        xr.testing.assert_identical(back[name].drop_attrs(), study[name].drop_attrs())

    meta = paths[0].with_suffix(".json")
    doc = json.loads(meta.read_text())
    assert JSON_HASH_KEY in doc
    doc["target"] = "changed"
    meta.write_text(json.dumps(doc))
    with pytest.raises(CorruptFileError, match=re.escape(str(meta))):
        run_sobol(SPEC, SPECIES_NAME, SURROGATE_SETTINGS, paths, tmp_path / "no.nc")
    assert not (tmp_path / "no.nc").exists()


def test_source_global_fits_no_local_surrogate(global_surrogates):
    ds = sobol_study(
        SPEC, SPECIES_NAME, SURROGATE_SETTINGS | {"surrogate_source": "global"}, global_surrogates
    )
    assert (ds[names.SOURCE].values == "global").all()
    assert bool(ds[names.Q2_BY_SOURCE["local"]].isnull().all())
    assert json.loads(ds.attrs["local_surrogates"]) == {}


def test_without_global_surrogates_the_local_one_is_used():
    ds = sobol_study(SPEC, SPECIES_NAME, SURROGATE_SETTINGS)
    assert (ds[names.SOURCE].values == "local").all()
    assert "only the local surrogate" in str(ds[names.SOURCE_REASON].sel(target="lift").values)
    local = json.loads(ds.attrs["local_surrogates"])
    assert local["lift"]["n_train"] == 40 and "length_scale" in local["lift"]
    # the local box spans the 1e-6..1-1e-6 quantiles: no Sobol point is clipped at n_base 64
    assert int(ds[names.N_CLIPPED].sel(target="lift")) == 0


def test_a_global_surrogate_whose_box_misses_the_operating_point_is_not_used(global_surrogates):
    op = {**SURROGATE_SETTINGS["operating_point"], "voltage": 6.0}  # the box is 1-5 V
    ds = sobol_study(SPEC, SPECIES_NAME, SURROGATE_SETTINGS | {"operating_point": op},
                     global_surrogates)  # fmt: skip
    reason = str(ds[names.SOURCE_REASON].sel(target="lift").values)
    assert "voltage = 6 lies outside its box [1, 5]" in reason
    assert (ds[names.SOURCE].values == "local").all()


def test_facts_follow_the_display_rule(study):
    rows = index_rows(study)
    assert len(rows) == 2 * 3 * 2  # targets x inputs x (S1, ST)
    for row in rows:
        summary = target_summary(study, row["target"])
        assert row["result"] == (summary["usable"] and row["agree"])
        assert (row["note"] == "") == row["result"]
        if not summary["usable"]:
            assert row["note"].startswith(f"not usable: the {summary['source']} surrogate fails")
        elif not row["agree"]:
            assert row["note"].startswith("disagrees: ")
        assert row["words"] == AGREEMENT_WORDS[row["agreement"]]
    failed = study.copy()
    failed[names.GATE_PASSED] = xr.zeros_like(study[names.GATE_PASSED])
    failed[names.GATE_REASON] = xr.full_like(study[names.GATE_REASON], "Q² = 0.5 < 0.9 on ...")
    for r in index_rows(failed):
        assert r["note"].endswith("surrogate fails the Q² gate (Q² " + _q2(study, r) + " < 0.9)"
                                  "; not a result")  # fmt: skip
        assert not r["result"]
    summary = target_summary(failed, "lift")
    assert summary["verdict"] == "not_usable" and summary["n_results"] == 0
    assert "fails the Q² gate: Q² = 0.5 < 0.9 on ..." in summary["sentence"]


def _q2(ds, row) -> str:
    from ipmc.analysis.sensitivity import format_q2

    return format_q2(float(ds[names.Q2].sel(target=row["target"])))


def _with_codes(ds, codes: dict, stalled: float) -> xr.Dataset:
    """``ds`` with the agreement codes ``{(target, input, index): code}`` planted."""
    out = ds.copy(deep=True)
    for (t, j, k), code in codes.items():
        out[names.AGREEMENT].loc[{"target": t, "input": j, "index": k}] = code
    out[names.AGREE] = out[names.AGREEMENT].isin(["inside", "overlap"])
    out[names.N_AGREE] = out[names.AGREE].sum(("input", "index"))
    out[names.GATE_PASSED] = xr.ones_like(out[names.GATE_PASSED])
    out[names.CHECK_STALLED_FRACTION] = xr.DataArray(stalled)
    return out


def test_the_verdict_names_the_disagreeing_indices_and_their_cause(study):
    j = str(study["input"].values[0])
    every = [(t, i, k) for t in ("lift", "thrust") for i in study["input"].values for k in INDICES]
    allgood = _with_codes(study, dict.fromkeys(every, "inside"), 0.0)
    s = target_summary(allgood, "lift")
    assert s["verdict"] == "results" and s["n_results"] == 12 // 2
    assert s["reason"].startswith("results: the ") and "all 6 of its indices agree" in s["reason"]
    planted = {("lift", j, "ST"): "within_resolution", ("lift", j, "S1"): "solver_above"}
    s = target_summary(_with_codes(allgood, planted, 0.25), "lift")
    assert s["verdict"] == "partial" and s["n_results"] == 4
    assert s["disagreeing"] == {f"S1 of {j}": "solver_above", f"ST of {j}": "within_resolution"}
    assert f"for ST of {j} the solver's interval lies outside the posterior interval" in s["reason"]
    assert "the GP interval is too narrow there near the stall kink (25 % of the" in s["reason"]
    assert f"for S1 of {j} the solver's index lies beyond even what" in s["reason"]
    assert "those 2 are greyed" in s["reason"]
    # no stall clause when no check point (or every one) stalls
    for none_or_all in (0.0, 1.0, math.nan):
        s = target_summary(_with_codes(allgood, planted, none_or_all), "lift")
        assert "stall" not in s["reason"]


def test_the_check_points_record_where_the_flow_stalls(global_surrogates):
    """Limits: stall switched off, no check point stalls; a stall angle of -90 deg, every one."""
    settings = SURROGATE_SETTINGS | {"surrogate_source": "global"}
    found = {}
    for angle in (None, -90.0, 13.0):
        aero = {**SPEC["model"]["aero"], "stall_angle_max": angle}
        # on the motion in vacuo: in air, flow separated over the whole cycle leaves the coupled
        # balance without a first-harmonic solution (a relay, docs/model.md sec. 3.8.3), so no
        # check point would be solved; the bookkeeping tested here does not depend on the motion
        spec = {**SPEC, "model": {**SPEC["model"], "aero": aero, "coupling": "none"}}
        ds = sobol_study(spec, SPECIES_NAME, settings, global_surrogates)
        found[angle] = float(ds[names.CHECK_STALLED_FRACTION])
    n = settings["surrogate_gate"]["n_check"]
    assert found[None] == 0.0 and found[-90.0] == 1.0
    assert 0.0 <= found[13.0] <= 1.0 and (found[13.0] * n) == pytest.approx(round(found[13.0] * n))


def test_the_synthetic_study_writes_every_surrogate_variable_of_the_stage(study):
    """The report's fixture (tests.fixtures.synthetic_sensitivity) has the stage's layout."""
    from tests.fixtures import synthetic_study as synthetic

    fake, _ = synthetic.sensitivity(SPECIES_NAME)
    solver_only = sobol_study(SPEC, SPECIES_NAME, SURROGATE_SETTINGS | {"surrogate": False})
    part = set(study.data_vars) - set(solver_only.data_vars)
    assert part <= set(fake.data_vars), sorted(part - set(fake.data_vars))
    for name in part:
        assert fake[name].dims == study[name].dims, name
    added = set(study.attrs) - set(solver_only.attrs)
    assert added == set(names.ATTRS.values()) and added <= set(fake.attrs)
