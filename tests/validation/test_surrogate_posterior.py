"""Posterior realizations of a surrogate (ipmc.analysis.surrogate.sample_posterior) against the
exact predictive distribution of the latent function, computed independently by scikit-learn's
GaussianProcessRegressor (the same ``predict(X, return_cov=True)`` call on the surrogate's
estimator, :class:`~ipmc.analysis.surrogate.SurrogateRegressor`, and on scikit-learn's GP at its
kernel, the white noise in ``alpha`` so that the covariance is of the latent function: see
tests.fixtures.reference_gp), and the random Fourier frequencies against scikit-learn's Matern
correlation.

How the tolerances are derived. Every check is a z-score, ``|estimate - exact| / standard
error``, bounded over all the compared entries at once:

- exact sampler: the realizations are i.i.d. Gaussian, so the sample mean of point ``i`` has
  standard error ``sqrt(C_ii / N)`` and the known-mean sample covariance ``C^_ij`` has
  ``sqrt((C_ij^2 + C_ii C_jj) / N)`` (Isserlis' theorem);
- pathwise sampler and frequencies: realizations of one seed share their frequencies, so the
  independent replicates are the *seeds*; the standard error is the standard deviation over
  seeds of each seed's average, over sqrt(number of seeds) (central limit theorem).

The bound is 4.5 for the means and 5 for the covariances: by the union bound a correct sampler
exceeds it with probability < 12 x 6.8e-6 ~ 1e-4 (12 means) and < 78 x 5.7e-7 ~ 5e-5 (78
covariance entries), whatever the seed; with 20000 realizations it detects a relative error of
~3.5 % (5 sqrt(2/20000)) in a variance.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from sklearn.gaussian_process.kernels import Matern
from threadpoolctl import threadpool_limits

from ipmc.analysis import surrogate as sur
from ipmc.analysis.surrogate.kernel import spectral_frequencies
from ipmc.study.experiments import unit_design
from tests.fixtures.reference_gp import sklearn_twin

NAMES = ("x1", "x2")
BOUNDS = dict.fromkeys(NAMES, (0.0, 1.0))
Z_MEAN, Z_COV = 4.5, 5.0  # see the module docstring


@pytest.fixture(autouse=True)
def _one_thread():
    with threadpool_limits(1):
        yield


def _smooth(x):
    return np.exp(np.sin(3.0 * x[:, 0]) + x[:, 1] ** 2)


@pytest.fixture(scope="module")
def fitted():
    with threadpool_limits(1):
        x = unit_design("lhs", 30, 2, 3)
        return sur.fit(dict(zip(NAMES, x.T, strict=True)), _smooth(x), bounds=BOUNDS, n_starts=2)


def _exact_latent(s, x):
    """Latent (log-space) predictive mean and covariance without the white noise, by
    scikit-learn."""
    return sklearn_twin(sur.SurrogateRegressor.from_surrogate(s), latent=True).predict(
        x, return_cov=True
    )


def _test_points():
    return np.random.default_rng(11).uniform(0.0, 1.0, (12, 2))


def _z_scores_iid(z, mean, cov):
    n = len(z)
    d = z - mean
    z_mean = d.mean(axis=0) / np.sqrt(np.diag(cov) / n)
    var = np.diag(cov)
    se = np.sqrt((cov**2 + np.outer(var, var)) / n)
    z_cov = (d.T @ d / n - cov) / se
    return np.abs(z_mean), np.abs(z_cov[np.triu_indices(len(mean))])


def test_exact_realizations_have_the_predictive_mean_and_covariance(fitted):
    x = _test_points()
    mean, cov = _exact_latent(fitted, x)
    # the sampler's documented diagonal jitter, in latent units
    cov = cov + sur.SAMPLE_JITTER * fitted.kernel_signal_variance * fitted.target_std_**2 * np.eye(
        len(x)
    )
    # scikit-learn's call: sample_y(X, n_samples, random_state) -> (n_points, n_samples)
    gp = sur.SurrogateRegressor.from_surrogate(fitted)  # fitted with feature names x1, x2
    f = gp.sample_y(pd.DataFrame(x, columns=NAMES), 20000, 1, method="exact").T
    assert f.shape == (20000, 12) and np.all(f > 0)  # log target: log-normal realizations
    z_mean, z_cov = _z_scores_iid(np.log(f), mean, cov)
    assert z_mean.max() < Z_MEAN
    assert z_cov.max() < Z_COV


def test_pathwise_realizations_average_to_the_predictive_mean_and_covariance(fitted):
    x = _test_points()
    inputs = dict(zip(NAMES, x.T, strict=True))
    mean, cov = _exact_latent(fitted, x)
    seeds, per_seed = 300, 50
    iu = np.triu_indices(len(x))
    means, covs = [], []
    for seed in range(seeds):
        d = np.log(sur.sample_posterior(fitted, inputs, per_seed, seed=seed, method="pathwise"))
        d -= mean
        means.append(d.mean(axis=0))
        covs.append((d.T @ d / per_seed)[iu])
    means, covs = np.array(means), np.array(covs)
    z_mean = np.abs(means.mean(axis=0)) / (means.std(axis=0, ddof=1) / math.sqrt(seeds))
    z_cov = np.abs(covs.mean(axis=0) - cov[iu]) / (covs.std(axis=0, ddof=1) / math.sqrt(seeds))
    assert z_mean.max() < Z_MEAN
    assert z_cov.max() < Z_COV


def test_exact_realizations_reproduce_the_training_values_when_the_noise_is_tiny():
    x = np.linspace(0.0, 1.0, 8)
    y = 2.0 + np.sin(6.0 * x)
    s = sur.fit({"x": x}, y, bounds={"x": (0.0, 1.0)}, n_starts=2, noise_bounds=(1e-12, 1e-10))
    mid = 0.5 * (x[1:] + x[:-1])
    f = sur.sample_posterior(s, {"x": np.r_[x, mid]}, 2000, seed=3, method="exact")
    assert s.log_target  # compare in log space, where the GP lives
    z, z_train = np.log(f), np.log(y)
    # at a training point the latent posterior variance is <= the noise variance (one noisy
    # observation of f there already gives that), and the residual of the posterior mean has
    # variance <= the noise variance too; plus the sampler's jitter: 6 sigma of both
    sigma2 = 2.0 * (s.kernel_noise_variance + sur.JITTER)
    sigma2 += sur.SAMPLE_JITTER * s.kernel_signal_variance
    tol = 6.0 * s.target_std_ * math.sqrt(sigma2)
    assert np.max(np.abs(z[:, : len(x)] - z_train)) < tol
    assert np.min(np.std(z[:, len(x) :], axis=0)) > 10 * tol  # between them they do vary


@pytest.mark.parametrize("nu", [0.5, 1.5, 2.5, math.inf])
def test_random_fourier_frequencies_are_unbiased_for_the_matern_correlation(nu):
    rng = np.random.default_rng(5)
    delta = rng.normal(size=(40, 3)) * rng.uniform(0.05, 3.0, size=(40, 1))  # a - a'
    reference = Matern(length_scale=1.0, nu=nu)(delta, np.zeros((1, 3)))[:, 0]
    seeds = 200
    est = []
    for seed in range(seeds):
        omega, weight = spectral_frequencies(nu, 3, 256, np.random.default_rng(seed))
        assert weight.sum() == pytest.approx(1.0, abs=1e-15)  # mass dropped: 1e-16
        est.append(np.cos(delta @ omega) @ weight)
    est = np.array(est)
    z = np.abs(est.mean(axis=0) - reference) / (est.std(axis=0, ddof=1) / math.sqrt(seeds))
    assert z.max() < Z_COV  # 40 distances: P(fail) < 40 x 5.7e-7 for unbiased features
