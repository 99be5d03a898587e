"""Several config files merged as the workflow merges its ``--configfile`` files
(ipmc.study.config.load_configs): Snakemake's merge, the overlay marker ``_replace: true``, and
config/test.yaml as an overlay of config/config.yaml that gives the tiny study the tests need."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml
from snakemake.utils import update_config

from ipmc.study.config import (
    REPLACE_KEY,
    ConfigError,
    check_config,
    load_config,
    load_configs,
    study_spec,
)
from ipmc.study.experiments import n_chunks, n_points
from tests.fixtures.tiny_config import TEST_CONFIGS, tiny_config

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
DEFAULT = REPO / "config" / "config.yaml"


def _write(folder: Path, name: str, data) -> Path:
    path = folder / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def _snakemake_merge(*paths: Path) -> dict:
    """What Snakemake itself makes of several --configfile files (its update_config, in order,
    from an empty config): the reference of the merge without markers."""
    merged: dict = {}
    for path in paths:
        update_config(merged, yaml.safe_load(path.read_text()))
    return merged


def test_without_markers_the_merge_is_snakemakes(tmp_path):
    # scalars, lists and mappings replaced, merged or put over each other both ways
    overlay = {
        "model": {"n_phase": 32, "material": {"density": 1500.0}, "balance": 7},
        "studies": {
            "operating_grid": {"species": ["sympetrum_frequens"], "voltage": {"step": 1.0}},
            "material_sweeps": {"speed": 4.0, "parameters": {"density": {"factor": {"num": 3}}}},
            "new_study": {"kind": "monte_carlo", "voltage": {"values": [5.0]}},
        },
        "fidelity": {"enabled": False},
    }
    path = _write(tmp_path, "mine.yaml", overlay)
    assert load_configs(DEFAULT, path) == _snakemake_merge(DEFAULT, path)
    assert load_configs(DEFAULT) == load_config(DEFAULT)  # one file: that file


def test_a_yaml_alias_is_copied_not_shared(tmp_path):
    # config.yaml's sweep axes are one anchor (&factor): changing one sweep changes only it
    text = "studies: {material_sweeps: {parameters: {thickness: {factor: {num: 3}}}}}\n"
    path = _write(tmp_path, "mine.yaml", text)
    params = load_configs(DEFAULT, path)["studies"]["material_sweeps"]["parameters"]
    assert params["thickness"]["factor"]["num"] == 3
    assert params["density"]["factor"]["num"] == 25  # config.yaml's, not the overlay's
    assert params == _snakemake_merge(DEFAULT, path)["studies"]["material_sweeps"]["parameters"]


def test_a_marked_mapping_replaces_the_one_beneath(tmp_path):
    base = _write(tmp_path, "base.yaml", {"a": {"x": 1, "y": {"p": 1, "q": 2}, "z": [1, 2]}})
    overlay = _write(
        tmp_path, "over.yaml", {"a": {"y": {REPLACE_KEY: True, "r": 3}, "z": [3], "w": 0}}
    )
    # by hand: a.y is the overlay's alone (p and q gone), the rest merged key by key
    assert load_configs(base, overlay) == {"a": {"x": 1, "y": {"r": 3}, "z": [3], "w": 0}}
    # the order of a replaced mapping is the overlay's (it orders a design's columns)
    swap = _write(tmp_path, "swap.yaml", {"a": {"y": {REPLACE_KEY: True, "q": 2, "p": 1}}})
    assert list(load_configs(base, swap)["a"]["y"]) == ["q", "p"]
    # Snakemake alone would keep p and q and take the marker for a key
    assert _snakemake_merge(base, overlay)["a"]["y"] == {"p": 1, "q": 2, REPLACE_KEY: True, "r": 3}


@pytest.mark.parametrize(
    ("files", "message"),
    [
        (  # in the first file there is nothing beneath
            [{"a": {REPLACE_KEY: True, "x": 1}}],
            f"f0.yaml: a.{REPLACE_KEY}: nothing beneath to replace",
        ),
        (
            [{"a": {"x": 1}}, {"b": {REPLACE_KEY: True, "y": 1}}],
            f"f1.yaml: b.{REPLACE_KEY}: nothing beneath to replace",
        ),
        (  # over a value that is no mapping
            [{"a": 1}, {"a": {REPLACE_KEY: True, "y": 1}}],
            f"f1.yaml: a.{REPLACE_KEY}: nothing beneath to replace",
        ),
        (
            [{"a": {"x": 1}}, {"a": {REPLACE_KEY: False, "x": 2}}],
            f"f1.yaml: a.{REPLACE_KEY}: false - the marker takes only `true`",
        ),
        (
            [{"a": {"x": 1}}, {"a": {REPLACE_KEY: "yes", "x": 2}}],
            f"f1.yaml: a.{REPLACE_KEY}: 'yes' - the marker takes only `true`",
        ),
        (
            [{"a": {"x": 1}}, {REPLACE_KEY: True, "a": {"x": 2}}],
            f"f1.yaml: {REPLACE_KEY} at the top level would replace the whole config",
        ),
        (  # lists replace anyway
            [{"a": [{"x": 1}]}, {"a": [{REPLACE_KEY: True, "x": 2}]}],
            f"f1.yaml: a[0].{REPLACE_KEY}: {REPLACE_KEY} is meaningful only",
        ),
        (  # inside a mapping that already replaces
            [{"a": {"b": {"x": 1}}}, {"a": {REPLACE_KEY: True, "b": {REPLACE_KEY: True}}}],
            f"f1.yaml: a.b.{REPLACE_KEY}: {REPLACE_KEY} is meaningful only",
        ),
    ],
    ids=[
        "first-file",
        "no-key-beneath",
        "no-mapping-beneath",
        "false",
        "string",
        "top-level",
        "in-a-list",
        "nested",
    ],
)
def test_a_marker_where_it_means_nothing_is_refused_by_name(tmp_path, files, message):
    paths = [_write(tmp_path, f"f{i}.yaml", data) for i, data in enumerate(files)]
    with pytest.raises(ConfigError) as info:
        load_configs(*paths)
    assert any(p.startswith(str(tmp_path)) and message in p for p in info.value.problems), (
        info.value.problems
    )


def test_a_marker_left_in_a_config_is_refused_by_the_check():
    # e.g. given by a --config entry, or a single file read without load_configs
    config = tiny_config()
    config["surrogates"]["targets"][REPLACE_KEY] = True
    with pytest.raises(ConfigError) as info:
        check_config(config, SCHEMA)
    assert info.value.problems == [
        f"surrogates.targets.{REPLACE_KEY}: true - the overlay marker {REPLACE_KEY} is read only "
        "in a --configfile after the first (its mapping replaces the one beneath); not in a "
        "--config entry or a single file - remove it"
    ]


def test_the_overlay_alone_is_no_study():
    # a single --configfile replaces config/config.yaml: test.yaml alone misses whole sections
    with pytest.raises(ConfigError, match="nothing beneath to replace"):
        load_configs(TEST_CONFIGS[1])


def test_the_tiny_study_is_what_the_workflow_tests_need():
    """The merge of config.yaml and test.yaml gives the tiny study the tests rely on; the
    expected numbers are test.yaml's own comments (points and jobs of each study), the lists
    the tiny study's (fewer species, parameters, targets than config.yaml's)."""
    config = check_config(tiny_config(), SCHEMA)
    assert config["model"]["n_phase"] == 32 and config["model"]["n_strips"] == 4
    size = {}
    for name in config["studies"]:
        spec = study_spec(config, name)
        size[name] = (n_points(spec), n_chunks(spec))
    assert size == {  # the 1-3 chunks per study of the fan-out, merge and resume tests
        "frequency_response": (30, 1),
        "operating_grid": (72, 3),
        "material_sweeps": (34, 2),
        "monte_carlo": (64, 2),
    }
    studies = config["studies"]
    assert studies["operating_grid"]["voltage"] == {"min": 1.0, "max": 5.0, "step": 4.0}
    assert study_spec(config, "operating_grid")["voltage"] == {"values": [1.0, 5.0]}
    sweeps = studies["material_sweeps"]
    assert sweeps["speed"] == {"anax_parthenope_julius": 5.1, "sympetrum_frequens": 4.0}
    assert list(sweeps["parameters"]) == ["youngs_modulus", "thickness", "clamp_length"]
    assert sweeps["parameters"]["clamp_length"] == {"value": {"values": [0.0, 0.002]}}
    mc = studies["monte_carlo"]
    assert mc["species"] == ["sympetrum_frequens"] and mc["method"] == ["section75"]
    assert list(mc["parameters"]) == [  # the order of the Sobol design's columns
        "youngs_modulus",
        "thickness",
        "loss_factor",
        "suction_efficiency",
    ]
    assert config["surrogates"]["targets"] == {
        "lift": "auto",
        "thrust": False,
        "net_lift_pair": False,
    }
    assert config["sensitivity"]["operating_point"]["speed"] == {"sympetrum_frequens": 4.0}
    assert config["design"]["operating_point"]["speed"] == {
        "anax_parthenope_julius": 5.1,
        "sympetrum_frequens": 4.0,
    }
    assert config["design"]["constraints"] == {"max_flapping_angle": 20.0}
    assert config["design"]["sample"]["n_geometries"] == 256
    assert config["fidelity"]["design"]["n_train"] == 8
    assert not any(REPLACE_KEY in str(k) for k in _keys(config))


def _keys(obj):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield k
            yield from _keys(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _keys(v)


def test_each_call_gives_a_fresh_config():
    a = tiny_config()
    b = copy.deepcopy(a)
    a["studies"]["monte_carlo"]["parameters"].clear()
    assert tiny_config() == b


@pytest.mark.parametrize("text", ["[1, 2]\n", "", "just a string\n"], ids=["list", "empty", "str"])
def test_a_file_that_is_no_mapping_is_refused_by_name(tmp_path, text):
    path = _write(tmp_path, "odd.yaml", text)
    with pytest.raises(ConfigError, match=r"odd\.yaml: .* - a config file is a mapping of keys"):
        load_configs(DEFAULT, path)
