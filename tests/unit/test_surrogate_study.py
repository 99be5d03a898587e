"""Unit tests of the study layer of ipmc.analysis.surrogate: training_data and fit_target."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from ipmc.stages import surrogate
from ipmc.study import cube, experiments
from ipmc.study.config import check_config, study_spec
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]
CONFIG = check_config(
    tiny_config(),
    REPO / "workflow/schemas/config.schema.yaml",
)
SPEC = study_spec(CONFIG, "monte_carlo")
SPECIES = SPEC["species"][0]


def _settings(**design_changes):
    s = copy.deepcopy(CONFIG["surrogates"])
    s["design"].update({"n_train": 16, "n_test": 8, "n_candidates": 16, **design_changes})
    s["refine"] = {"rounds": 1, "batch_size": 4}
    s["gp"]["n_starts"] = 1
    return s


@pytest.fixture(scope="module")
def data():
    return surrogate.training_data(SPEC, SPECIES, _settings())


def test_design_box_is_the_quantile_box_and_outputs_match_the_solver(data):
    settings = _settings()
    q = settings["inputs"]["quantile"]
    names = list(data["input"].values)
    assert names == [*SPEC["parameters"], "voltage", "speed"]  # one pitch in the study: fixed
    j = names.index("suction_efficiency")  # uniform 0.5-1, absolute
    assert data["lower"].values[j] == pytest.approx(0.5 + 0.5 * q)
    assert data["upper"].values[j] == pytest.approx(1.0 - 0.5 * q)
    j = names.index("youngs_modulus")  # relative lognormal: nominal times the quantile
    dist = experiments.marginal(SPEC["parameters"]["youngs_modulus"])
    nominal = SPEC["model"]["material"]["youngs_modulus"]
    assert data["lower"].values[j] == pytest.approx(nominal * dist.ppf(q))
    assert data["upper"].values[j] == pytest.approx(nominal * dist.ppf(1 - q))
    x = data["x_test"].values
    assert np.all((x >= data["lower"].values) & (x <= data["upper"].values))
    pts = {n: x[:, k] for k, n in enumerate(names)}
    pts.update(species=SPECIES, aero_method=settings["method"], pitch=6.5)
    out, reason = cube.evaluate_points(pts, SPEC)
    np.testing.assert_array_equal(reason, data["invalid_reason_test"].values)
    np.testing.assert_allclose(out["lift"], data["lift_test"].values, rtol=1e-12)
    assert data.attrs["seed_candidate"] == settings["design"]["seed"] + 2


def test_designs_are_reproducible_and_separate(data):
    again = surrogate.training_data(SPEC, SPECIES, _settings())
    np.testing.assert_array_equal(again["x_train"].values, data["x_train"].values)
    assert not np.isin(data["x_test"].values[:, 0], data["x_train"].values[:, 0]).any()


def test_pitch_range_becomes_an_input():
    settings = _settings()
    settings["inputs"]["pitch"] = {"min": 2.0, "max": 10.0}
    d = surrogate.training_data(SPEC, SPECIES, settings)
    j = list(d["input"].values).index("pitch")
    assert (d["lower"].values[j], d["upper"].values[j]) == (2.0, 10.0)
    assert d.attrs["fixed_inputs"] == "{}"


def test_fit_target_refines_with_the_solver_and_audits_the_test_set(data):
    settings = _settings()
    s, audit, history = surrogate.fit_target(data, "thrust", settings)
    assert s.log_target is False  # config: thrust false
    assert [h["n_train"] for h in history] == [16, 20]
    assert s.n_train == 20 and audit["n_test"] == 8
    assert set(audit["test"]) == {"y", "mean", "std", "lower90", "upper90"}
    np.testing.assert_array_equal(audit["test"]["y"], data["thrust_test"].values)
    # the refinement's new points were solved: their targets are the solver's
    new = {n: s.x_train[16:, k] for k, n in enumerate(s.input_names)}
    new.update(species=SPECIES, aero_method=settings["method"], pitch=6.5)
    out, _ = cube.evaluate_points(new, SPEC)
    np.testing.assert_allclose(s.y_train[16:], out["thrust"], rtol=1e-12)


def test_an_empty_box_is_refused():
    settings = _settings()
    settings["inputs"]["speed"] = {"min": 4.0, "max": 4.0}
    with pytest.raises(ValueError, match="empty box"):
        surrogate.training_data(SPEC, SPECIES, settings)
