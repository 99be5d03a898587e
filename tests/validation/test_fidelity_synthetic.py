"""The multi-fidelity model on synthetic two-fidelity problems whose answer is the construction:
y_high = rho f_low + beta + delta with known rho, beta and a known smooth delta
(ipmc.analysis.fidelity.fit: GLS alternating with the project's GP)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import qmc

from ipmc.analysis import fidelity

RHO, BETA = 0.85, 0.4
BOUNDS = {"a": (0.0, 1.0), "b": (0.0, 1.0)}


def f_low(x):
    """A cheap model with a range (~3) much larger than the discrepancy's."""
    return 2.0 * np.sin(3.0 * x[:, 0]) + x[:, 1] ** 2 + x[:, 0] * x[:, 1]


def delta(x):
    """A smooth discrepancy of zero mean over the unit square (so that beta is the offset of the
    construction, not partly a mean of delta)."""
    return 0.05 * np.sin(2 * np.pi * x[:, 0]) * np.cos(np.pi * x[:, 1])


def regressor(inputs):
    return f_low(np.column_stack([inputs["a"], inputs["b"]]))


def _design(n, seed):
    return qmc.LatinHypercube(d=2, rng=np.random.default_rng(seed)).random(n)


def _columns(x):
    return {"a": x[:, 0], "b": x[:, 1]}


@pytest.fixture(scope="module")
def problem():
    x = _design(60, 1)
    y = RHO * f_low(x) + BETA + delta(x)
    mf = fidelity.fit(_columns(x), y, f_low(x), regressor=regressor, bounds=BOUNDS, n_starts=3)
    x_test = _design(400, 2)
    y_test = RHO * f_low(x_test) + BETA + delta(x_test)
    return mf, x_test, y_test


def test_known_rho_and_beta_are_recovered_within_their_standard_errors(problem):
    mf, _, _ = problem
    # 3 standard errors: the GLS estimate of a correct model lies within them at 99.7 %
    assert abs(mf.rho - RHO) < 3 * mf.rho_se
    assert abs(mf.beta - BETA) < 3 * mf.beta_se
    # and the errors are small in absolute terms (so that the test above cannot pass on
    # uninformative standard errors): a GP whose length scales may reach 1000 ranges absorbs
    # part of a trend in f_low, which is what the standard errors (~0.01, ~0.07) quantify;
    # bounds of about twice those
    assert abs(mf.rho - RHO) < 0.02 and mf.rho_se < 0.02
    assert abs(mf.beta - BETA) < 0.1 and mf.beta_se < 0.15


def test_the_known_discrepancy_is_recovered(problem):
    mf, x, y = problem
    pred = fidelity.predict(mf, _columns(x))
    # delta recovered = prediction minus the fitted regression; compared with the construction.
    # 2 % of delta's amplitude (0.05) in RMSE: 60 points resolve this smooth two-period field
    recovered = pred.mean - (mf.rho * f_low(x) + mf.beta)
    constructed = delta(x) + (RHO - mf.rho) * f_low(x) + (BETA - mf.beta)
    assert np.sqrt(np.mean((recovered - constructed) ** 2)) < 0.02 * 0.05
    # and the prediction of y_high itself, far better than the low fidelity alone
    assert np.sqrt(np.mean((pred.mean - y) ** 2)) < 1e-3
    assert np.sqrt(np.mean((pred.low_fidelity - y) ** 2)) > 0.1


def test_the_alternation_stops_at_the_best_likelihood(problem):
    mf, _, _ = problem
    lls = [it["log_likelihood"] for it in mf.iterations]
    assert 1 <= len(lls) <= 20
    assert mf.log_likelihood == pytest.approx(max(lls), abs=0)
    # OLS start, then GLS: the coefficients of the recorded steps converge
    if len(lls) > 1:
        assert abs(mf.iterations[-1]["rho"] - mf.iterations[-2]["rho"]) < 1e-2


def test_interval_coverage_on_a_gp_sample_discrepancy():
    # delta drawn from a Matern-5/2 GP (length scale 0.3, unit box): the model is then exact
    # and the central 90 % intervals must cover ~90 % of fresh points
    rng = np.random.default_rng(7)
    x_all = np.vstack([_design(50, 3), _design(300, 4)])
    r = np.sqrt(((x_all[:, None, :] - x_all[None, :, :]) ** 2).sum(-1)) / 0.3
    t = np.sqrt(5.0) * r
    K = 0.02**2 * (1 + t + t * t / 3) * np.exp(-t) + 1e-12 * np.eye(len(x_all))
    d = np.linalg.cholesky(K) @ rng.standard_normal(len(x_all))
    y_all = RHO * f_low(x_all) + BETA + d
    x, y, xt, yt = x_all[:50], y_all[:50], x_all[50:], y_all[50:]
    mf = fidelity.fit(_columns(x), y, f_low(x), regressor=regressor, bounds=BOUNDS, n_starts=3)
    lo, hi = fidelity.predict(mf, _columns(xt)).interval(0.9)
    coverage = np.mean((yt >= lo) & (yt <= hi))
    # 300 correlated test points of one GP draw: the spread of the empirical coverage around
    # 0.9 is several binomial standard deviations (1.7 %); [0.75, 0.99] fails only for
    # intervals wrong by a factor ~1.5 in width
    assert 0.75 <= coverage <= 0.99, coverage


def test_multi_fidelity_beats_both_of_its_parts(problem):
    mf, x, y = problem
    report = fidelity.audit(mf, _columns(x), y)
    rmse = {k: report[k]["rmse"] for k in ("multi_fidelity", "low_fidelity", "high_fidelity_gp")}
    assert rmse["multi_fidelity"] < rmse["high_fidelity_gp"] < rmse["low_fidelity"]
    assert not report["flags"]["worse_than_gp"] and not report["flags"]["worse_than_low_fidelity"]
