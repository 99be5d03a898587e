"""The project's GP fitted by the same call as scikit-learn's GaussianProcessRegressor:
``SurrogateRegressor(...).fit(X, y)`` and ``GaussianProcessRegressor(kernel, ...).fit(X, y)``
with the same kernel, hyperparameter bounds, initial guess, normalisation and jitter
(tests.fixtures.reference_gp.sklearn_counterpart), one optimiser start each (no random
restarts: scikit-learn draws its own), plain maximum likelihood (``variance_calibration="ml"``).

Both maximise the same log marginal likelihood (Rasmussen & Williams 2006, eq. 2.30) with
scipy's L-BFGS-B from the same start, in the same parametrisation up to a constant shift of the
log length scales (the project scales the inputs to the unit box, scikit-learn's length scales
are in input units). Each stops when an iteration improves the objective by less than
``ftol = 2.2e-9`` relative (scipy's default), so at the same local maximum the two optima agree
within that; scikit-learn's own ``log_marginal_likelihood`` is the judge of both.

Target: ``log(sin(4a) cos(3b) + 0.1 c)`` on 60 Latin-hypercube points, which the points
under-resolve, so that the kernel matrices stay well conditioned (cond <= 3e4 at the optima).
The squared exponential (``nu = inf``) is left out: on this target the first L-BFGS-B step of
both lands on the lower bound of every length scale, where the true gradient along them
(~1e-17, scikit-learn's) is below the rounding of the project's closed-form gradient (~4e-11:
the cancellation of ``sum_i a_i^2 (G 1)_i - a^T G a`` for large ``a = x / l``), so the paths part
there (project: log marginal likelihood -85.1 at the bound, scikit-learn: -39.5); with several
starts the project's fit reaches other maxima (``n_starts``).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.stats import qmc
from threadpoolctl import threadpool_limits

from ipmc.analysis.surrogate import SurrogateRegressor
from tests.fixtures.reference_gp import natural_theta, sklearn_counterpart

PAIRS = [(0.0, 2.0), (-1.0, 1.0), (10.0, 20.0)]
FTOL = 2.220446049250313e-09  # scipy.optimize.minimize(method="L-BFGS-B") default ftol


@pytest.fixture(autouse=True)
def _one_thread():
    with threadpool_limits(1):
        yield


@pytest.mark.parametrize("nu", [0.5, 1.5, 2.5])
def test_same_fit_call_reaches_the_same_maximum_likelihood(nu):
    u = qmc.LatinHypercube(d=3, seed=1).random(60)
    lo, hi = np.array(PAIRS).T
    X = lo + u * (hi - lo)
    z = np.log(np.sin(4 * X[:, 0]) * np.cos(3 * X[:, 1]) + 0.1 * X[:, 2])
    ours = SurrogateRegressor(nu=nu, n_starts=1, bounds=PAIRS, variance_calibration="ml")
    theirs = sklearn_counterpart(ours, X)
    with warnings.catch_warnings():  # scikit-learn's ConvergenceWarning: a bound reached
        warnings.simplefilter("ignore")
        for gp in (ours, theirs):
            gp.fit(X, z)
    best, lml = theirs.log_marginal_likelihood_value_, theirs.log_marginal_likelihood
    # the project's optimum judged by scikit-learn's likelihood: the same number as its own
    # (the same closed form, rounding at cond <= 3e4)
    assert lml(natural_theta(ours)) == pytest.approx(ours.log_marginal_likelihood_value_, rel=1e-12)
    # and as likely as scikit-learn's optimum, to the optimisers' stopping tolerance
    assert lml(natural_theta(ours)) == pytest.approx(best, rel=FTOL, abs=FTOL)
    # then the same predictions: likelihoods within ftol |L| ~ 1.5e-7 put the log
    # hyperparameters within sqrt(2 ftol |L| / curvature) ~ 1e-4 of each other (curvatures
    # >= 26 per unit log step squared, test_surrogate.py), which moves mean and std by about
    # as much relative to their scales (measured: 3e-10 and 4e-12 apart: the same paths)
    X_test = lo + qmc.LatinHypercube(d=3, seed=5).random(200) * (hi - lo)
    (m, s), (m_ref, s_ref) = (gp.predict(X_test, return_std=True) for gp in (ours, theirs))
    np.testing.assert_allclose(m, m_ref, atol=1e-4 * np.ptp(m_ref))
    np.testing.assert_allclose(s, s_ref, rtol=1e-4)
