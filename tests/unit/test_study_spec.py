"""ipmc.study.config.study_spec and result_spec: exactly what changes a result changes them.

Snakemake reruns a job when its ``params`` (compared by ``repr``) change, so equal studies must
give equal specifications, whatever form their config takes. The references are the study
designs themselves (:func:`ipmc.study.experiments.build_experiment` of the raw, unnormalised
section), which say what a job computes.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import xarray as xr

from ipmc.study import experiments
from ipmc.study.config import check_config, result_spec, sha256_of, study_spec
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
TEST_CONFIG = tiny_config()
CHECKED = check_config(copy.deepcopy(TEST_CONFIG), SCHEMA)  # defaults filled (once: ~0.5 s)


def _config(edit=None) -> dict:
    """The checked tiny config with ``edit`` applied (edits keep it valid)."""
    config = copy.deepcopy(CHECKED)
    if edit:
        edit(config)
    return config


def _spec(name, edit=None) -> dict:
    return study_spec(_config(edit), name)


def _raw_spec(config, name) -> dict:
    """The pre-normalisation specification: the section as written plus the whole model."""
    study = copy.deepcopy(config["studies"][name])
    if study["kind"] == "material_sweeps":
        study.setdefault("one_at_a_time", list(study["parameters"]))
    return {"name": name, **study, "model": config["model"]}


def _og(c):
    return c["studies"]["operating_grid"]


@pytest.mark.parametrize(
    ("name", "key", "other_form"),
    [
        ("operating_grid", "pitch", {"values": [0.0, 6.0, 12.0]}),
        ("operating_grid", "speed", {"min": 2.0, "max": 6.0, "num": 3}),
        ("frequency_response", "frequency", {"values": [2.0 * k for k in range(1, 16)]}),
        ("monte_carlo", "speed", {"min": 3.0, "max": 5.0, "step": 2.0}),
    ],
)
def test_an_axis_in_an_equivalent_form_gives_the_same_spec(name, key, other_form):
    spec = _spec(name)
    config = _config(lambda c: c["studies"][name].update({key: other_form}))
    other = study_spec(config, name)
    assert repr(other) == repr(spec)  # Snakemake's params comparison
    # the reference: the design of the section as written is the design of the spec
    xr.testing.assert_identical(
        experiments.build_experiment(_raw_spec(config, name)), experiments.build_experiment(other)
    )


def test_a_sweep_axis_in_an_equivalent_form_gives_the_same_spec():
    spec = _spec("material_sweeps")
    values = experiments.axis_values({"min": 0.5, "max": 2.0, "num": 3, "scale": "log"}).tolist()

    def edit(c):
        c["studies"]["material_sweeps"]["parameters"]["youngs_modulus"] = {
            "factor": {"values": values}
        }

    assert repr(_spec("material_sweeps", edit)) == repr(spec)


def test_key_order_execution_knobs_and_chunking_do_not_change_the_result_spec():
    spec = _spec("operating_grid")

    def edit(c):
        c["execution"]["debug_delay_s"] = 2.0
        _og(c)["enabled"] = True
        c["studies"]["operating_grid"] = dict(reversed(list(_og(c).items())))
        c["model"]["aero"] = dict(reversed(list(c["model"]["aero"].items())))

    assert repr(_spec("operating_grid", edit)) == repr(spec)
    # 72 points: chunk_size 30 and 31 both make chunks of 30-31 points but not the same ones
    bigger = _spec("operating_grid", lambda c: _og(c).update(chunk_size=100))
    biggest = _spec("operating_grid", lambda c: _og(c).update(chunk_size=101))
    assert bigger["chunk_size"] != biggest["chunk_size"]
    assert repr(result_spec(bigger)) == repr(result_spec(biggest)) == repr(result_spec(spec))
    assert "chunk_size" not in result_spec(spec) and "enabled" not in spec


def test_the_order_of_uncertain_parameters_is_kept():
    """It sets which column of a Sobol design each input takes (sensitivity results)."""
    spec = _spec("monte_carlo")
    assert list(spec["parameters"]) == list(TEST_CONFIG["studies"]["monte_carlo"]["parameters"])


def test_a_frequency_response_spec_holds_only_the_model_it_uses():
    spec = _spec("frequency_response")
    assert set(spec["model"]) == {"n_modes", "material"}

    def aero(c):
        c["model"]["aero"]["air_density"] = 1.0
        c["model"]["n_phase"] = 64
        c["model"]["n_strips"] = 8

    assert repr(_spec("frequency_response", aero)) == repr(spec)
    changed = _spec("frequency_response", lambda c: c["model"]["material"].update(density=2100.0))
    assert sha256_of(result_spec(changed)) != sha256_of(result_spec(spec))


def test_a_changed_value_changes_the_spec():
    spec = _spec("operating_grid")
    for edit in (
        lambda c: _og(c).update(pitch={"min": 0.0, "max": 12.0, "step": 4.0}),
        lambda c: c["model"]["aero"].update(air_density=1.2),
        lambda c: _og(c).update(species=["sympetrum_frequens", "anax_parthenope_julius"]),
    ):
        assert sha256_of(result_spec(_spec("operating_grid", edit))) != sha256_of(result_spec(spec))
