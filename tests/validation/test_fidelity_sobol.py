"""Sobol indices at the high fidelity through a multi-fidelity surrogate: the surrogate is a
posterior of the sensitivity package's protocol (``mean``, ``sample``), so
:func:`ipmc.analysis.sensitivity.posterior_sobol` gives the high fidelity's indices with the
surrogate's uncertainty.

Independent reference: the closed-form indices of the additive construction
``y_high = rho (a x1 + b x2) + beta + c sin(2 pi x1)`` on the unit square (uniform inputs):
``V1 = (rho a)^2 / 12 + c^2 / 2 - 2 rho a c / (2 pi)`` (``Cov(x, sin 2 pi x) = -1 / (2 pi)``),
``V2 = (rho b)^2 / 12``, ``S1_i = ST_i = V_i / (V1 + V2)``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import qmc

from ipmc.analysis import fidelity
from ipmc.analysis.sensitivity.posterior import Posterior, posterior_sobol

RHO, BETA, A, B, C = 0.8, 0.1, 3.0, 1.0, 0.05
PROBLEM = {"names": ["x1", "x2"], "bounds": [[0.0, 1.0], [0.0, 1.0]]}


def _low(inputs):
    return A * np.asarray(inputs["x1"]) + B * np.asarray(inputs["x2"])


def _high(inputs):
    return RHO * _low(inputs) + BETA + C * np.sin(2 * np.pi * np.asarray(inputs["x1"]))


def _closed_form() -> np.ndarray:
    v1 = (RHO * A) ** 2 / 12 + C**2 / 2 - 2 * RHO * A * C / (2 * math.pi)
    v2 = (RHO * B) ** 2 / 12
    return np.array([v1, v2]) / (v1 + v2)


@pytest.fixture(scope="module")
def surrogate():
    x = qmc.LatinHypercube(d=2, rng=np.random.default_rng(3)).random(40)
    train = {"x1": x[:, 0], "x2": x[:, 1]}
    return fidelity.fit(
        train,
        _high(train),
        _low(train),
        regressor=_low,
        bounds={"x1": (0.0, 1.0), "x2": (0.0, 1.0)},
        n_starts=2,
        seed=0,
    )


def test_the_multi_fidelity_surrogate_is_a_posterior(surrogate):
    assert isinstance(surrogate, Posterior)


def test_high_fidelity_indices_match_the_closed_form_within_the_posterior_interval(surrogate):
    ds = posterior_sobol(
        surrogate, PROBLEM, 1024, n_realizations=16, n_bootstrap=50, seed=1, sample_seed=2
    )
    truth = _closed_form()  # [0.8926, 0.1074]
    assert set(np.ravel(ds["status"].values).tolist()) == {"ok"}
    for index in ("S1", "ST"):
        sel = ds.sel(index=index)
        lower, upper = sel["lower"].values, sel["upper"].values
        assert np.all((lower <= truth) & (truth <= upper)), (index, lower, upper, truth)
        # Saltelli/Jansen estimators at N = 1024 on an additive 2-input function: Monte-Carlo
        # error about 0.01-0.02 on these indices, so 0.04 is two to four of those
        np.testing.assert_allclose(sel["mean"].values, truth, atol=0.04)
    # the surrogate's part of the spread is there (realizations differ) but smaller than the
    # Monte-Carlo part: 40 training points of a smooth residual pin the function down
    assert 0 < float(ds["var_gp"].max()) < float(ds["var_mc"].max())
