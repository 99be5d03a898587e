"""Unit tests of ipmc.study.experiments: axes, unit-hypercube designs, marginals, study designs,
chunks."""

from __future__ import annotations

import copy
import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import ndtr, ndtri

from ipmc.seed import SPECIES
from ipmc.study import experiments
from ipmc.study.config import check_config, study_spec
from tests.fixtures.tiny_config import tiny_config

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow/schemas/config.schema.yaml"
TEST_CONFIG = tiny_config()


def _spec(name: str, **changes) -> dict:
    config = copy.deepcopy(TEST_CONFIG)
    config["studies"][name].update(changes)
    # the stages that read the studies are not under test here (a changed species list would
    # need the fidelity stage's operating points to change with it)
    config["fidelity"]["enabled"] = False
    return study_spec(check_config(config, SCHEMA), name)


# -- axes ---------------------------------------------------------------------------------------


def test_step_axis_hits_decimal_values_exactly():
    values = experiments.axis_values({"min": 1.0, "max": 10.0, "step": 0.1})
    assert len(values) == 91
    assert values[0] == 1.0 and values[-1] == 10.0
    # computed in decimal, so a user's `sel(speed=5.1)` finds the float 5.1
    assert 5.1 in values and 7.1 in values
    assert np.all(np.diff(values) > 0)


def test_log_axis_symmetric_about_one_contains_one_exactly():
    values = experiments.axis_values({"min": 0.5, "max": 2.0, "num": 25, "scale": "log"})
    assert values[12] == 1.0
    np.testing.assert_allclose(values[0], 0.5, rtol=1e-15)
    np.testing.assert_allclose(values * values[::-1], 1.0, rtol=1e-14)


def test_other_axis_forms():
    np.testing.assert_array_equal(experiments.axis_values({"values": [3, 1.5]}), [3.0, 1.5])
    np.testing.assert_allclose(
        experiments.axis_values({"min": 0, "max": 1, "num": 5}), np.linspace(0, 1, 5)
    )
    assert experiments.axis_values({"min": 2.0, "max": 2.0, "num": 1}).tolist() == [2.0]


# -- unit designs -------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["random", "lhs", "sobol"])
def test_unit_design_is_reproducible_and_in_the_unit_cube(kind):
    a = experiments.unit_design(kind, 64, 5, seed=7)
    b = experiments.unit_design(kind, 64, 5, seed=7)
    c = experiments.unit_design(kind, 64, 5, seed=8)
    assert a.shape == (64, 5)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.all((a >= 0) & (a < 1))


def test_lhs_puts_one_point_in_every_stratum():
    n = 50
    u = experiments.unit_design("lhs", n, 3, seed=1)
    for column in u.T:  # the defining property of a Latin hypercube
        assert sorted(np.floor(column * n).astype(int)) == list(range(n))


def test_sobol_is_balanced_and_refuses_other_sizes():
    u = experiments.unit_design("sobol", 256, 2, seed=3)
    # a (t, m, s)-net: each half of each axis holds exactly half of the points
    assert np.count_nonzero(u[:, 0] < 0.5) == 128
    assert np.count_nonzero(u[:, 1] < 0.5) == 128
    with pytest.raises(ValueError, match=r"power of two.*n=100.*use 64 or 128"):
        experiments.unit_design("sobol", 100, 2, seed=3)


# -- marginals ----------------------------------------------------------------------------------


def test_lognormal_has_the_requested_mean_and_cov():
    dist = experiments.marginal({"distribution": "lognormal", "mean": 4.5e8, "cov": 0.1})
    # closed form of the lognormal's moments: mean exp(mu + s^2/2), cov sqrt(exp(s^2) - 1)
    assert dist.mean() == pytest.approx(4.5e8, rel=1e-12)
    assert dist.std() / dist.mean() == pytest.approx(0.1, rel=1e-12)


def test_other_marginals():
    normal = experiments.marginal({"distribution": "normal", "mean": 2.0, "cov": 0.05})
    assert (normal.mean(), normal.std()) == pytest.approx((2.0, 0.1))
    uniform = experiments.marginal({"distribution": "uniform", "lower": 0.5, "upper": 1.0})
    assert (uniform.ppf(0.0), uniform.ppf(1.0)) == (0.5, 1.0)
    trunc = experiments.marginal(
        {"distribution": "truncnorm", "mean": 1.0, "cov": 0.5, "lower": 0.8, "upper": 1.1}
    )
    assert trunc.ppf(1e-12) >= 0.8 and trunc.ppf(1 - 1e-12) <= 1.1
    with pytest.raises(ValueError, match="distribution must be one of"):
        experiments.marginal({"distribution": "weibull"})


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=20))
def test_ppf_transform_is_monotone(u):
    dist = experiments.marginal({"distribution": "lognormal", "mean": 1.0, "cov": 0.2})
    u = np.clip(np.sort(u), 2.0**-53, 1 - 2.0**-53)
    x = dist.ppf(u)
    assert np.all(np.isfinite(x)) and np.all(np.diff(x) >= 0)


def test_sample_inputs_maps_columns_in_name_order_whatever_the_key_order():
    a = {"distribution": "uniform", "lower": 0.0, "upper": 1.0}
    b = {"distribution": "uniform", "lower": 10.0, "upper": 20.0}
    draws = experiments.sample_inputs({"b": b, "a": a}, 32, "sobol", 5)
    u = experiments.unit_design("sobol", 32, 2, 5)
    np.testing.assert_allclose(draws["a"], u[:, 0])
    np.testing.assert_allclose(draws["b"], 10.0 + 10.0 * u[:, 1])
    again = experiments.sample_inputs({"a": a, "b": b}, 32, "sobol", 5)
    np.testing.assert_array_equal(again["b"], draws["b"])


def test_uncertain_inputs_follow_the_distribution_definitions():
    spec = _spec("monte_carlo")
    species = "anax_parthenope_julius"
    names, transform, descriptions = experiments.uncertain_inputs(spec, species)
    assert names == ("youngs_modulus", "thickness", "loss_factor", "suction_efficiency")
    u = np.array([[0.1, 0.5, 0.9, 0.25], [0.0, 0.3, 1.0, 1.0]])  # columns in `names` order
    x = transform(u)
    # references from the definitions, with Phi^-1 = scipy.special.ndtri (not scipy.stats):
    # lognormal of mean 1 and cov c: exp(-s^2/2 + s Phi^-1(u)), s^2 = ln(1 + c^2)
    sig = math.sqrt(math.log1p(0.1**2))
    young = spec["model"]["material"]["youngs_modulus"]
    np.testing.assert_allclose(
        x["youngs_modulus"][0], young * math.exp(-0.5 * sig**2 + sig * ndtri(0.1)), rtol=1e-12
    )  # 1e-12: scipy's lognorm.ppf and exp/ndtri here round differently in the last bits
    thickness = SPECIES[species].thickness  # geometry nominal: the species' wing
    np.testing.assert_allclose(x["thickness"], thickness * (1 + 0.05 * ndtri([0.5, 0.3])))
    # truncated normal on [0.5, 1.5] (a = -2.5, b = 2.5 standard deviations of 0.2)
    lo, hi = ndtr(-2.5), ndtr(2.5)
    loss = spec["model"]["material"]["loss_factor"]
    np.testing.assert_allclose(
        x["loss_factor"][0], loss * (1 + 0.2 * ndtri(lo + 0.9 * (hi - lo))), rtol=1e-12
    )  # 1e-12: scipy evaluates the truncated normal's inverse CDF by its own route
    assert x["loss_factor"][1] == pytest.approx(1.5 * loss, rel=1e-12)  # u = 1 -> upper bound
    # absolute (relative: false) uniform draw: the value itself, no nominal
    np.testing.assert_allclose(x["suction_efficiency"], [0.625, 1.0], rtol=1e-15)
    # u on a face of the cube is clipped to 2^-53: unbounded marginals stay finite
    assert np.isfinite(x["youngs_modulus"][1]) and x["youngs_modulus"][1] > 0
    assert (
        descriptions[0]
        == f"distribution=lognormal, mean=1.0, cov=0.1, relative=True; nominal {young:g}"
    )
    assert descriptions[3].endswith("relative=False; nominal 1")


def test_uncertain_inputs_refuse_bad_arguments():
    spec = _spec("monte_carlo")
    with pytest.raises(TypeError, match="spec must be"):
        experiments.uncertain_inputs([spec], "sympetrum_frequens")
    with pytest.raises(ValueError, match="monte_carlo study with parameters"):
        experiments.uncertain_inputs(_spec("operating_grid"), "sympetrum_frequens")
    with pytest.raises(ValueError, match="species must be one of"):
        experiments.uncertain_inputs(spec, "apis_mellifera")


def test_monte_carlo_design_is_the_uncertain_inputs_map_of_its_unit_design():
    # the design, the Sobol analysis and the surrogates share one unit-cube -> input map; the
    # design's unit columns are the inputs in sorted name order (see sample_inputs)
    spec = _spec("monte_carlo", species=["sympetrum_frequens", "aeshna_multicolor"])
    d = experiments.build_experiment(spec)
    order = sorted(spec["parameters"])
    u = experiments.unit_design("sobol", 16, len(order), 12345)
    for i, species in enumerate(spec["species"]):
        names, transform, _ = experiments.uncertain_inputs(spec, species)
        x = transform(u[:, [order.index(n) for n in names]])
        np.testing.assert_array_equal(d["thickness"].values[i], x["thickness"])
        np.testing.assert_array_equal(d["youngs_modulus"].values, x["youngs_modulus"])
        np.testing.assert_array_equal(d["suction_efficiency"].values, x["suction_efficiency"])


# -- study designs ------------------------------------------------------------------------------


def test_operating_grid_design_dims_and_units():
    spec = _spec("operating_grid")
    d = experiments.build_experiment(spec)
    assert experiments.design_dims(d) == ("species", "aero_method", "voltage", "pitch", "speed")
    assert experiments.n_points(spec) == 2 * 2 * 2 * 3 * 3
    assert d["pitch"].attrs["units"] == "degree" and d["speed"].attrs["units"] == "m s-1"
    assert d["pitch"].values.tolist() == [0.0, 6.0, 12.0]


def test_monte_carlo_design_relative_and_absolute_inputs():
    spec = _spec("monte_carlo")
    d = experiments.build_experiment(spec)
    nominal_h = SPECIES["sympetrum_frequens"].thickness
    assert d["thickness"].dims == ("species", "sample")  # geometry: nominal per species
    assert d["youngs_modulus"].dims == ("sample",)
    assert d["youngs_modulus"].attrs["units"] == "Pa"
    draws = experiments.sample_inputs(spec["parameters"], 16, "sobol", 12345)
    np.testing.assert_allclose(d["thickness"].values[0], nominal_h * draws["thickness"])
    np.testing.assert_allclose(d["suction_efficiency"].values, draws["suction_efficiency"])
    assert np.all((d["suction_efficiency"] >= 0.5) & (d["suction_efficiency"] <= 1.0))
    lo, hi = 0.5 * 0.045, 1.5 * 0.045  # truncnorm bounds times the nominal loss factor
    assert np.all((d["loss_factor"] >= lo) & (d["loss_factor"] <= hi))


def test_material_sweep_cases():
    spec = _spec("material_sweeps")
    d = experiments.build_experiment(spec)
    # one-at-a-time: 3 + 3 + 2 values; two-way youngs_modulus x thickness: 3 x 3
    assert d.sizes["case"] == 8 + 9
    sweeps = list(d["sweep"].values)
    assert sweeps.count("youngs_modulus") == 3 and sweeps.count("youngs_modulus:thickness") == 9
    not_swept = d["sweep"] == "clamp_length"
    assert np.all(d["youngs_modulus_factor"].values[not_swept] == 1.0)
    assert np.all(np.isnan(d["clamp_length_value"].values[~not_swept]))
    h = d["thickness"].sel(species="anax_parthenope_julius").values
    np.testing.assert_allclose(
        h, SPECIES["anax_parthenope_julius"].thickness * d["thickness_factor"].values
    )
    assert d["speed"].values.tolist() == [5.1, 4.0]


# -- chunks -------------------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 80))
def test_chunks_cover_every_point_once(chunk_size):
    spec = _spec("operating_grid", chunk_size=chunk_size)
    total = experiments.n_points(spec)
    bounds = [experiments.chunk_bounds(spec, c) for c in range(experiments.n_chunks(spec))]
    assert experiments.n_chunks(spec) == math.ceil(total / chunk_size)
    assert bounds[0][0] == 0 and bounds[-1][1] == total
    assert all(a[1] == b[0] for a, b in itertools.pairwise(bounds))
    with pytest.raises(ValueError, match="chunk must be in"):
        experiments.chunk_bounds(spec, experiments.n_chunks(spec))


def test_chunk_points_gathers_inputs_along_their_dims():
    spec = _spec("monte_carlo")
    d = experiments.build_experiment(spec)
    points = experiments.chunk_points(d, 5, 40)
    # flat index i -> (species, method, sample, voltage, pitch, speed) in C order
    i = np.arange(5, 40)
    sample = (i // 4) % 16
    np.testing.assert_array_equal(points["sample"], sample)
    np.testing.assert_array_equal(points["youngs_modulus"], d["youngs_modulus"].values[sample])
    np.testing.assert_array_equal(points["voltage"], d["voltage"].values[(i // 2) % 2])
    np.testing.assert_array_equal(points["point"], i)
    assert set(points["species"]) == {"sympetrum_frequens"}
