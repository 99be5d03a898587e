"""Unit tests of ipmc.analysis.surrogate.sample_posterior: shapes, seeds, methods, errors.
(Its statistics are validated in tests/validation/test_surrogate_posterior.py.)"""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from ipmc.analysis import surrogate as sur
from ipmc.analysis.surrogate import sampling
from ipmc.study.experiments import unit_design

NAMES = ("a", "b")
BOUNDS = {"a": (0.0, 2.0), "b": (-1.0, 1.0)}


@pytest.fixture(autouse=True)
def _one_thread():
    with threadpool_limits(1):
        yield


def _points(n, seed):
    u = unit_design("lhs", n, 2, seed)
    return {"a": 2.0 * u[:, 0], "b": 2.0 * u[:, 1] - 1.0}


@pytest.fixture(scope="module")
def fitted():
    with threadpool_limits(1):
        x = _points(25, 1)
        return sur.fit(x, np.sin(2.0 * x["a"]) + x["b"] ** 2, bounds=BOUNDS, n_starts=1)


def test_shape_follows_the_broadcast_inputs(fitted):
    grid = {"a": np.linspace(0, 2, 4)[:, None], "b": np.linspace(-1, 1, 3)[None, :]}
    for method in ("exact", "pathwise"):
        f = sur.sample_posterior(fitted, grid, 5, seed=0, method=method)
        assert f.shape == (5, 4, 3) and np.all(np.isfinite(f))


def test_same_seed_same_realizations_other_seed_other_ones(fitted):
    x = _points(30, 2)
    for method in ("exact", "pathwise"):
        a = sur.sample_posterior(fitted, x, 4, seed=7, method=method)
        np.testing.assert_array_equal(a, sur.sample_posterior(fitted, x, 4, seed=7, method=method))
        assert not np.any(a == sur.sample_posterior(fitted, x, 4, seed=8, method=method))


def test_auto_is_exact_for_few_points_and_pathwise_for_many(fitted, monkeypatch):
    x = _points(30, 3)
    auto = sur.sample_posterior(fitted, x, 3, seed=1)
    np.testing.assert_array_equal(auto, sur.sample_posterior(fitted, x, 3, seed=1, method="exact"))
    monkeypatch.setattr(sampling, "EXACT_AUTO_MAX_POINTS", 29)
    auto = sur.sample_posterior(fitted, x, 3, seed=1)
    path = sur.sample_posterior(fitted, x, 3, seed=1, method="pathwise")
    np.testing.assert_array_equal(auto, path)


def test_a_pathwise_realization_is_a_function_of_the_point_alone(fitted, monkeypatch):
    # the value at a point does not depend on which other points are asked, nor on the chunks
    x = _points(300, 4)
    whole = sur.sample_posterior(fitted, x, 6, seed=2, method="pathwise")
    monkeypatch.setattr(sampling, "_MEMORY_BUDGET", 8 * 4096 * 7)  # chunks of 7 points
    part = sur.sample_posterior(
        fitted, {k: v[-5:] for k, v in x.items()}, 6, seed=2, method="pathwise"
    )
    # The same sums in other BLAS blockings, rounding only. A realization at a point is
    # target_std (sum_j w_j cos|sin(a . omega_j) + sum_i k(a, a_i) v_i): a blocking may order
    # each sum otherwise (n eps of the sum of the terms' magnitudes, Higham 2002 sec. 3.1), and
    # the phase a . omega_j is rounded to eps |a| |omega_j|, which the term's weight carries.
    # The bound is built from these magnitudes (not from the sampler's output).
    np.testing.assert_array_less(np.abs(part - whole[:, -5:]), _rounding_bound(fitted, x, 6, 2))


def _rounding_bound(s, x, n_samples, seed):
    """Per (realization, point) bound on the rounding of the last 5 points' pathwise values."""
    from scipy.linalg import cho_solve

    rng = np.random.default_rng(seed)
    a_train, omega, w, eps = sampling.prior_draws(s, sampling.N_FEATURES, n_samples, rng)
    a = sampling.scaled_by_length(s, np.column_stack([x[k][-5:] for k in NAMES]))
    phase = np.linalg.norm(a, axis=1)[:, None] * np.linalg.norm(omega, axis=0)[None, :]
    prior = (1.0 + np.concatenate([phase, phase], axis=1)) @ np.abs(w)  # (points, samples)
    f_train = np.cos(a_train @ omega) @ w[: omega.shape[1]]
    f_train += np.sin(a_train @ omega) @ w[omega.shape[1] :] + eps
    v = s.dual_coef_[:, None] - cho_solve((s.cholesky_, True), f_train)
    update = s.kernel_signal_variance * np.abs(v).sum(axis=0)  # |k| <= c_s
    n_terms = 2 * sampling.N_FEATURES + s.n_train
    return (n_terms * np.finfo(float).eps * (prior + update[None, :]) * s.target_std_).T


def test_realizations_scatter_around_the_latent_mean(fitted):
    # a linear target: the mean of many realizations approaches predict_mean
    x = _points(10, 5)
    f = sur.sample_posterior(fitted, x, 4000, seed=3, method="exact")
    pred = sur.predict(fitted, x)
    latent_sd = np.sqrt(pred.latent_std**2 - fitted.kernel_noise_variance * fitted.target_std_**2)
    z = np.abs(f.mean(axis=0) - sur.predict_mean(fitted, x)) / (latent_sd / np.sqrt(4000))
    assert z.max() < 4.5  # 10 z-scores: P(fail) < 10 x 6.8e-6 for a correct sampler


def test_exact_falls_back_to_an_eigendecomposition_on_duplicate_points(fitted, monkeypatch):
    monkeypatch.setattr(sampling, "SAMPLE_JITTER", 0.0)  # duplicates: a singular covariance
    x = {"a": np.array([0.3, 0.3, 1.7]), "b": np.array([0.1, 0.1, -0.5])}
    f = sur.sample_posterior(fitted, x, 50, seed=4, method="exact")
    assert np.all(np.isfinite(f))
    np.testing.assert_allclose(f[:, 0], f[:, 1], rtol=1e-6, atol=1e-6)  # one point, one value


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"n_samples": 0}, ValueError, "n_samples must be an integer >= 1"),
        ({"n_samples": 2.0}, TypeError, "n_samples must be an integer"),
        ({"seed": None}, TypeError, "seed must be an integer"),
        ({"seed": -1}, ValueError, "seed must be an integer >= 0"),
        ({"method": "cholesky"}, ValueError, "method must be one of"),
        ({"n_features": 0}, ValueError, "n_features must be an integer >= 1"),
        ({"out_of_bounds": "flag"}, ValueError, "out_of_bounds must be one of"),
    ],
)
def test_bad_arguments_raise_clear_errors(fitted, kwargs, error, message):
    args = {"n_samples": 2, "seed": 0, **kwargs}
    n_samples = args.pop("n_samples")
    with pytest.raises(error, match=message):
        sur.sample_posterior(fitted, _points(4, 6), n_samples, **args)


def test_bounds_and_size_are_checked_before_any_work(fitted, monkeypatch):
    outside = {"a": np.array([2.5]), "b": np.array([0.0])}
    with pytest.raises(ValueError, match=r"input 'a' = 2\.5 .*outside"):
        sur.sample_posterior(fitted, outside, 2, seed=0)
    assert sur.sample_posterior(fitted, outside, 2, seed=0, out_of_bounds="allow").shape == (2, 1)
    monkeypatch.setattr(sampling, "EXACT_MAX_POINTS", 3)
    with pytest.raises(ValueError, match='method="exact" samples at most 3 points'):
        sur.sample_posterior(fitted, _points(4, 6), 2, seed=0, method="exact")
    with pytest.raises(TypeError, match="surrogate must be"):
        sur.sample_posterior({"not": "a surrogate"}, _points(4, 6), 2, seed=0)
