"""ipmc.analysis.design_search.mf: the leave-one-out identities, the interval scale, the
expected improvement, the verified front, and the search on an analytic two-fidelity problem
with a known constrained front."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, stats

from ipmc.analysis.design_search.mf import (
    Z90,
    closest_design,
    fit_targets,
    interval_scale,
    log_expected_improvement,
    loo_residuals,
    pareto_mask,
    select_batch,
    verified_front,
)
from ipmc.analysis.fidelity import conformal_quantile, fit
from ipmc.study.experiments import unit_design

GP = {"n_starts": 2, "seed": 0}


def _problem(u):
    """An analytic two-fidelity problem on [0, 1]^2: the high fidelity's net lift, power, thrust
    and lift, and a biased low fidelity (scale, offset and a smooth discrepancy)."""
    x1, x2 = u[:, 0], u[:, 1]
    high = {
        "power": 0.5 * (1.0 + x1 + 0.5 * (x2 - 0.5) ** 2),  # per wing (the pair: twice)
        "net_lift_pair": 1.0 + x1 - 4.0 * (x2 - 0.5) ** 2,
        "thrust": 0.3 - x1 + 0.1 * np.sin(3.0 * x2),  # cuts the front at x1 ~ 0.3-0.4
    }
    high["lift"] = high["net_lift_pair"] / 2.0 + 0.1
    low = {
        "power": 1.3 * high["power"] + 0.05 + 0.02 * np.sin(4.0 * x2),
        "net_lift_pair": 0.8 * high["net_lift_pair"] + 0.1 + 0.05 * np.sin(5.0 * x1),
        "thrust": 1.5 * high["thrust"] + 0.1 + 0.03 * np.cos(4.0 * x2),
        "lift": 0.9 * high["lift"] - 0.02,
    }
    return high, low


def test_loo_residuals_equal_explicit_refits_without_each_point():
    # Dubrule's identity against the universal-kriging predictor recomputed without point i
    # (same covariance, rho and beta re-estimated by GLS on the rest): exact algebra, so the
    # tolerance is the conditioning of C (the explicit inverses lose cond(C) eps), not a fit's.
    u = unit_design("sobol", 16, 2, 3)
    high, low = _problem(u)
    s = fit({"a": u[:, 0], "b": u[:, 1]}, high["thrust"], low["thrust"], **GP)
    e, sd = loo_residuals(s)
    c = s.delta.target_std_**2 * (s.delta.cholesky_ @ s.delta.cholesky_.T)
    h = np.column_stack([s.f_low, np.ones(s.n_train)])
    y = s.y_high
    tol = max(1e-9, 100 * np.linalg.cond(c) * np.finfo(float).eps)
    for i in range(s.n_train):
        r = np.delete(np.arange(s.n_train), i)
        ci = np.linalg.inv(c[np.ix_(r, r)])
        a = np.linalg.inv(h[r].T @ ci @ h[r])
        b = a @ h[r].T @ ci @ y[r]
        k = c[i, r]
        mean = h[i] @ b + k @ ci @ (y[r] - h[r] @ b)
        u_i = h[i] - h[r].T @ ci @ k
        var = c[i, i] - k @ ci @ k + u_i @ a @ u_i
        assert e[i] == pytest.approx(y[i] - mean, rel=tol, abs=tol * np.abs(y).max())
        # var is a difference of terms of size c_ii: its error is tol c_ii, not tol var
        assert sd[i] ** 2 == pytest.approx(var, abs=tol * c[i, i])


def test_interval_scale_puts_the_level_inside():
    z = np.random.default_rng(2).uniform(-3.0, 3.0, 1001)
    c = interval_scale(z, 0.9)
    # the ceil(1002 x 0.9) = 902nd smallest |z| of 1001: exactly 902 of them inside (1e-12:
    # c is that |z| divided by Z90, which c * Z90 gives back to an ulp, not exactly)
    assert np.sum(np.abs(z) <= c * Z90 * (1 + 1e-12)) == 902
    assert interval_scale(np.array([])) == 1.0
    # standard normal residuals need no scaling (to the sampling error of a 0.9 quantile of
    # 20000 draws: about 1 %)
    rng = np.random.default_rng(0)
    assert interval_scale(rng.standard_normal(20000)) == pytest.approx(1.0, abs=0.03)


@pytest.mark.parametrize("n", [9, 10, 19, 29, 30, 47, 48, 72])
def test_conformal_quantile_is_the_order_statistic(n):
    # the ceil((n + 1) 0.9)-th smallest, written out by hand for these n (10 x 0.9 = 9 exactly:
    # the 9th of 9, not the largest by a rounding of 9.000000000000002 up)
    k = {9: 9, 10: 10, 19: 18, 29: 27, 30: 28, 47: 44, 48: 45, 72: 66}[n]
    scores = np.random.default_rng(n).permutation(np.arange(1.0, n + 1.0))
    assert conformal_quantile(scores, 0.9) == k
    # NaN and infinite scores do not count
    assert conformal_quantile(np.r_[scores, np.nan, -np.inf], 0.9) == k


def test_conformal_quantile_edge_cases():
    # fewer than level / (1 - level) = 9 scores: no order statistic reaches the level, the
    # largest is the nearest
    assert conformal_quantile([3.0, 1.0, 2.0], 0.9) == 3.0
    assert math.isnan(conformal_quantile([np.nan], 0.9))
    for level in (0.0, 1.0, 1.5, "0.9"):
        with pytest.raises(ValueError, match=r"level must be a number in \(0, 1\), got"):
            conformal_quantile([1.0, 2.0], level)


def test_conformal_quantile_covers_a_fresh_exchangeable_score():
    # Exchangeable (iid, heavy-tailed Student t3) scores: a fresh score lies at or below the
    # conformal quantile of n others with probability k / (n + 1), k = ceil((n + 1) 0.9) (the
    # rank of the fresh score among n + 1 is uniform): 28/31 = 0.9032 for n = 30. 40000
    # replications: binomial standard error 0.0015; 4 of them (a false failure 6e-5). The
    # interpolated np.quantile, the calibration before, gives 27.1/31 = 0.874: 19 s.e. off.
    n, reps = 30, 40000
    a = np.abs(np.random.default_rng(11).standard_t(3, size=(reps, n + 1)))
    q = np.array([conformal_quantile(row[:n], 0.9) for row in a])
    hit = np.mean(a[:, n] <= q)
    assert hit == pytest.approx(28 / 31, abs=4 * math.sqrt(0.9 * 0.1 / reps))
    old = np.mean(a[:, n] <= np.quantile(a[:, :n], 0.9, axis=1))
    assert old == pytest.approx(27.1 / 31, abs=4 * math.sqrt(0.9 * 0.1 / reps))


def test_calibration_scores_only_the_masked_points():
    from ipmc.analysis.fidelity import calibrate

    u = unit_design("lhs", 20, 2, 5)
    high, low = _problem(u)
    first = np.arange(20) < 12  # e.g. the space-filling runs, the rest acquired
    m = fit_targets(
        u, ["a", "b"], high, low, targets=("thrust",), calibration=first, n_starts=1, seed=0
    )["thrust"]
    assert m.loo_z.shape == (20,)  # every training run's residual is kept
    assert m.scale == interval_scale(m.loo_z[first])
    s = m.surrogate
    _, c, z = calibrate(s, calibration=first)
    assert c == m.scale
    np.testing.assert_array_equal(z, m.loo_z)
    # a mask of the smaller half of the scores gives a smaller factor than all of them
    small = np.abs(z) <= np.median(np.abs(z))
    _, c_small, _ = calibrate(s, calibration=small)
    assert c_small == interval_scale(z[small]) < interval_scale(z) == calibrate(s)[1]
    for bad in (np.zeros(20, bool), first[:10], first.astype(int)):
        with pytest.raises(ValueError, match="calibration must be a boolean mask of the 20"):
            calibrate(s, calibration=bad)


@pytest.mark.parametrize("mean", [-0.5, 0.0, 0.8, -4.0, -9.0, -25.0])
def test_log_expected_improvement_equals_the_integral(mean):
    std, best = 0.7, 0.3
    ref, _ = integrate.quad(
        lambda y: (y - best) * stats.norm.pdf(y, mean, std),
        best,
        max(mean, best) + 12 * std,
        epsabs=0.0,
        epsrel=1e-11,
    )
    assert ref > 0
    # quadrature to 1e-11 relative (no absolute floor: the EI at -25 is 1e-286); the closed
    # form is exact
    assert math.exp(log_expected_improvement(mean, std, best)) == pytest.approx(ref, rel=1e-7)


def test_log_expected_improvement_is_continuous_into_its_asymptote():
    z = np.array([-30.0 + 1e-9, -30.0 - 1e-9])
    v = log_expected_improvement(z, 1.0, 0.0)
    # the series' relative error 105 / z^6 = 1.4e-7 at -30; the erfcx form's cancellation there
    # costs eps z^2 ~ 1e-13
    assert abs(v[0] - v[1]) < 1e-6
    assert np.isfinite(log_expected_improvement(-60.0, 1.0, 0.0))


def test_pareto_mask_matches_brute_force():
    rng = np.random.default_rng(1)
    a, b = rng.random(60), rng.random(60)
    ref = [
        not any(
            (a[j] >= a[i]) and (b[j] <= b[i]) and (a[j] > a[i] or b[j] < b[i]) for j in range(60)
        )
        for i in range(60)
    ]
    assert pareto_mask(a, b).tolist() == ref


def test_negative_verified_thrust_is_never_on_the_front_whatever_was_predicted():
    # design 1 dominates all, and a surrogate could have predicted it to fly: its direct run's
    # thrust is negative, so it is off the front
    net_lift = np.array([1.0, 5.0, 2.0, 0.5])
    power = np.array([1.0, 0.5, 2.0, 0.8])
    thrust = np.array([0.1, -1e-6, 0.2, 0.0])
    front = verified_front(net_lift, power, thrust, np.ones(4, bool))
    assert 1 not in front.tolist()
    assert front.tolist() == [3, 0, 2]  # by increasing power
    assert verified_front(net_lift, power, -np.abs(thrust) - 1, np.ones(4, bool)).size == 0


def test_closest_design_names_the_binding_constraint():
    ok = np.ones(3, bool)
    i, why = closest_design(np.array([1.0, 2.0, -1.0]), np.array([-3.0, -1.0, 5.0]), ok)
    assert (i, why) == (1, "thrust >= 0")
    i, why = closest_design(np.array([-1.0, -2.0]), np.array([1.0, 2.0]), ok[:2])
    assert (i, why) == (0, "net lift > 0")
    i, why = closest_design(np.array([-1.0, -2.0]), np.array([-1.0, -0.5]), ok[:2])
    assert (i, why) == (1, "thrust >= 0 and net lift > 0")
    assert closest_design(np.ones(2), np.ones(2), np.zeros(2, bool)) == (-1, "")


def _search(candidates, n_initial, rounds, batch):
    """The project's search on the analytic problem: initial points, rounds of batches."""
    high_c, low_c = _problem(candidates)
    run = list(range(n_initial))  # the candidates' first points: a Sobol prefix
    for _ in range(rounds):
        idx = np.array(run)
        models = fit_targets(
            candidates[idx],
            ["a", "b"],
            {t: v[idx] for t, v in high_c.items()},
            {t: v[idx] for t, v in low_c.items()},
            targets=("thrust", "net_lift_pair", "power"),
            max_iterations=3,
            **GP,
        )
        pred = {
            t: models[t].predict(candidates, low_c[t]) for t in ("thrust", "net_lift_pair", "power")
        }
        free = np.setdiff1d(np.arange(len(candidates)), idx)
        verified = {
            "thrust": high_c["thrust"][idx],
            "net_lift_pair": high_c["net_lift_pair"][idx],
            "power_pair": 2 * high_c["power"][idx],
            "feasible": np.ones(idx.size, bool),
        }
        pick, _ = select_batch(
            candidates[free], {t: (m[free], s[free]) for t, (m, s) in pred.items()}, verified, batch
        )
        run += free[pick].tolist()
    return np.array(run), high_c


def test_search_recovers_the_known_constrained_front():
    candidates = unit_design("sobol", 512, 2, 7)
    n_initial, rounds, batch = 12, 8, 4  # the stated budget: 44 of the 512 candidates
    run, high = _search(candidates, n_initial, rounds, batch)
    assert len(run) == n_initial + rounds * batch
    lift, power, thrust = high["net_lift_pair"], 2 * high["power"], high["thrust"]
    true = verified_front(lift, power, thrust, np.ones(len(candidates), bool))
    assert 2 <= true.size  # a front of several designs, cut by the thrust constraint
    found = run[verified_front(lift[run], power[run], thrust[run], np.ones(run.size, bool))]
    assert np.all(thrust[found] >= 0)
    for i in true:  # the criterion: within 2 % in both objectives
        close = (np.abs(lift[found] - lift[i]) <= 0.02 * abs(lift[i])) & (
            np.abs(power[found] - power[i]) <= 0.02 * abs(power[i])
        )
        assert close.any(), (i, lift[i], power[i])
