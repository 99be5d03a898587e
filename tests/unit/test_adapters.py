"""Unit tests of :mod:`ipmc.study.adapters` that no stage test covers on its own: the mapping of
a config ``gp`` block to the GP fits' keyword arguments (:func:`gp_settings`)."""

from __future__ import annotations

import inspect
from pathlib import Path

import pytest

from ipmc.analysis import fidelity, surrogate
from ipmc.study.adapters import gp_settings
from ipmc.study.config import load_config

REPO = Path(__file__).resolve().parents[2]

# the block as config/config.yaml writes it for surrogates.gp, typed by hand (the reference)
DEFAULT_GP = {
    "nu": 2.5,
    "n_starts": 4,
    "seed": 0,
    "length_scale_bounds": (1.0e-2, 1.0e3),
    "constant_bounds": (1.0e-3, 1.0e4),
    "noise_bounds": (1.0e-8, 1.0e-1),
    "variance_calibration": "loo",
}


def _blocks(config):
    return {
        "surrogates.gp": config["surrogates"]["gp"],
        "fidelity.gp": config["fidelity"]["gp"],
        "sensitivity.local_surrogate.gp": config["sensitivity"]["local_surrogate"]["gp"],
    }


@pytest.mark.parametrize(
    "where", ["surrogates.gp", "fidelity.gp", "sensitivity.local_surrogate.gp"]
)
def test_gp_settings_of_the_default_config(where):
    got = gp_settings(_blocks(load_config(REPO / "config" / "config.yaml"))[where])
    assert got == DEFAULT_GP
    assert list(got) == list(DEFAULT_GP)
    assert type(got["nu"]) is float and type(got["n_starts"]) is int and type(got["seed"]) is int
    for key in ("length_scale_bounds", "constant_bounds", "noise_bounds"):
        assert type(got[key]) is tuple


def test_gp_settings_converts_the_types_the_fits_expect():
    block = {
        "nu": 1,  # a YAML integer
        "n_starts": 3.0,
        "seed": 5,
        "length_scale_bounds": [0.5, 2],
        "constant_bounds": [1, 10],
        "noise_bounds": [1e-6, 1e-2],
        "variance_calibration": "ml",
        "unused": "ignored",
    }
    assert gp_settings(block) == {
        "nu": 1.0,
        "n_starts": 3,
        "seed": 5,
        "length_scale_bounds": (0.5, 2),
        "constant_bounds": (1, 10),
        "noise_bounds": (1e-6, 1e-2),
        "variance_calibration": "ml",
    }


def test_gp_settings_names_a_missing_key():
    block = dict(DEFAULT_GP)
    del block["noise_bounds"]
    with pytest.raises(KeyError, match="noise_bounds"):
        gp_settings(block)


def test_gp_settings_are_keyword_arguments_of_the_fits():
    parameters = inspect.signature(surrogate.fit).parameters
    for key in DEFAULT_GP:
        assert parameters[key].kind is inspect.Parameter.KEYWORD_ONLY
    # the multi-fidelity fit passes its GP options on to ipmc.analysis.surrogate.fit
    options = inspect.signature(fidelity.fit).parameters["gp_options"]
    assert options.kind is inspect.Parameter.VAR_KEYWORD
