"""The surrogate stage of config/test.yaml: files, reproducible storage, audit and provenance."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from ipmc.analysis import surrogate
from ipmc.study.config import check_config
from tests.fixtures.tiny_config import tiny_config

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]
CONFIG = check_config(
    tiny_config(),
    REPO / "workflow/schemas/config.schema.yaml",
)
SETTINGS = CONFIG["surrogates"]
SPECIES = SETTINGS["species"] or CONFIG["studies"][SETTINGS["study"]]["species"]
CASES = [(s, t) for s in SPECIES for t in SETTINGS["targets"]]


def _dir(tiny_study, species) -> Path:
    return tiny_study.workdir / "results" / "surrogates" / species


@pytest.mark.parametrize(("species", "target"), CASES)
def test_surrogate_is_stored_without_pickle_and_reloads_exactly(tiny_study, species, target):
    d = _dir(tiny_study, species)
    nc, js = d / f"{target}.nc", d / f"{target}.json"
    assert nc.exists() and js.exists() and (d / "data.nc").exists()
    assert not list(d.glob("*.pkl")) and not list(d.glob("*.joblib"))
    s = surrogate.load(nc)  # verifies the sha256 and the stored predictions to 1e-10
    meta = json.loads(js.read_text())
    # the stored check points are the test design: predict them again, explicitly
    pred = surrogate.predict(s, meta["check"]["inputs"])
    np.testing.assert_allclose(pred.mean, meta["check"]["mean"], rtol=1e-10)
    assert s.name == target
    assert meta["training_sha256"] == surrogate.training_sha256(s)
    assert len(meta["training_sha256"]) == 64
    assert meta["seed"] == SETTINGS["gp"]["seed"]
    assert meta["meta"]["seeds"]["train"] == SETTINGS["design"]["seed"]
    assert meta["meta"]["species"] == species
    for package in ("ipmc", "numpy", "scipy"):
        assert meta["versions"][package]
    log = tiny_study.workdir / "results" / "logs" / "surrogate_fit" / f"{species}_{target}.log"
    assert "wrote" in log.read_text()


@pytest.mark.parametrize(("species", "target"), CASES)
def test_audit_has_scores_flags_rounds_and_the_parity_data(tiny_study, species, target):
    meta = json.loads((_dir(tiny_study, species) / f"{target}.json").read_text())
    audit = meta["audit"]
    n_test = SETTINGS["design"]["n_test"] - audit["n_test_invalid"]
    assert audit["n_test"] == n_test > 0
    for key in ("r2", "rmse", "max_abs_error", "coverage", "pit", "flags", "trusted"):
        assert key in audit, key
    assert set(audit["flags"]) >= {"r2_below_min", "coverage_90_out_of_range"}
    assert sorted(audit["coverage"]) == ["0.5", "0.9", "0.95"]
    assert isinstance(audit["trusted"], bool)
    test = audit["test"]
    for key in ("y", "mean", "std", "lower90", "upper90"):
        assert len(test[key]) == n_test, key
    lo, hi = np.array(test["lower90"]), np.array(test["upper90"])
    assert np.all(lo < hi) and np.all(np.array(test["std"]) > 0)
    inside = np.mean((np.array(test["y"]) >= lo) & (np.array(test["y"]) <= hi))
    assert inside == pytest.approx(audit["coverage"]["0.9"])
    rounds = SETTINGS["refine"]["rounds"]
    assert [h["round"] for h in meta["history"]] == list(range(rounds + 1))
    assert meta["history"][-1]["n_train"] == audit["n_train"]
    assert (
        audit["n_train"]
        <= SETTINGS["design"]["n_train"] + rounds * SETTINGS["refine"]["batch_size"]
    )
    if isinstance(SETTINGS["targets"][target], bool):  # else "auto": log when all y > 0
        assert audit["log_target"] is SETTINGS["targets"][target]


def test_training_data_holds_the_designs_and_solver_outputs(tiny_study):
    for species in SPECIES:
        with xr.open_dataset(_dir(tiny_study, species) / "data.nc") as data:
            des = SETTINGS["design"]
            assert data.sizes["train"] == des["n_train"] and data.sizes["test"] == des["n_test"]
            assert data.sizes["candidate"] == des["n_candidates"]
            names = list(data["input"].values)
            assert names == [
                *CONFIG["studies"][SETTINGS["study"]]["parameters"],
                "voltage",
                "speed",
            ]
            x = data["x_train"].values
            assert np.all(x >= data["lower"].values) and np.all(x <= data["upper"].values)
            assert data.attrs["seed_test"] == des["seed"] + 1
            assert data["lift_train"].attrs["units"] == "N"
            assert data["flapping_angle_test"].attrs["units"] == "degree"
