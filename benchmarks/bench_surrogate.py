"""Benchmark: the project's GP surrogate against the solver it replaces and against
scikit-learn's GaussianProcessRegressor.

Run as ``.venv/bin/python benchmarks/bench_surrogate.py [--train 512] [--predict 100000]``
(``--help`` for the rest). One core (BLAS threads pinned before numpy is imported); times are
CPU times of the process. For one species (default Aeshna) and the 10 inputs of a monte-carlo
study plus the operating point (7 material/geometry multipliers, the leading-edge suction
efficiency, voltage, speed; pitch fixed at 6.5 deg), it

1. runs the real solver (``ipmc.physics.wing.performance``, ``section75``) on a Latin-hypercube
   training set (default 512 points) and test set (256 points);
2. fits one surrogate per target (lift, thrust, net lift of a pair, power, operating frequency,
   flapping angle, tip deflection) with the library defaults, timing each fit, audits it on
   the test set (R^2, 90 % coverage, trusted) and times ``predict`` (mean and std) and
   ``predict_mean`` on 1e5 points;
3. times the solver on the same 1e5 points (``section75`` and ``strip``, one vectorised call
   each, the suction efficiency at its nominal value because ``AeroParams`` takes scalars;
   the structure alone; one solver call per point, extrapolated) unless ``--no-solver-timing``;
4. compares, for ``--sklearn-targets`` (default lift and thrust), the project's GP as a
   scikit-learn estimator (``SurrogateRegressor``) with scikit-learn's
   ``GaussianProcessRegressor`` by the same calls, ``fit(X, z)`` and ``predict(X_big,
   return_std=True)`` / ``predict(X_big)`` on the natural inputs: the same training set (``z``
   the latent target, ``log`` of a positive one), kernel, hyperparameter bounds, initial guess
   and number of starts (scikit-learn draws its own random starts): fit time, log marginal
   likelihood of both optima (by scikit-learn's ``log_marginal_likelihood``), the largest
   log-hyperparameter difference, predict time on 1e5 points, and how close the predictions
   are, at the two optima and at identical hyperparameters (``GaussianProcessRegressor`` at
   the project's ``kernel_``; ``variance_calibration="ml"`` so that both are plain
   maximum-likelihood GPs);
5. times ``sample_posterior`` on the first target: pathwise, 40,000 points x 100 realizations;
   exact, 2,000 points x 100; and the pathwise pointwise variance (4,000 realizations) over the
   exact posterior variance at 300 points.

Targets (issue #6): fit < 60 s for 512 x 10, prediction of 1e5 points < 2 s. A surrogate is
worth it for a target when its prediction is faster than the solver for that target.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

from ipmc.analysis import surrogate as sur  # noqa: E402
from ipmc.physics import structure  # noqa: E402
from ipmc.physics.aero import AeroParams  # noqa: E402
from ipmc.physics.geometry import Wing  # noqa: E402
from ipmc.physics.material import IPMC  # noqa: E402
from ipmc.physics.wing import performance  # noqa: E402
from ipmc.seed import SPECIES  # noqa: E402
from ipmc.stages.surrogate import STUDY_TARGETS  # noqa: E402
from ipmc.study.experiments import marginal, unit_design  # noqa: E402

PITCH = math.radians(6.5)  # the seed's cruise pitch [rad]

# The monte_carlo study's uncertain inputs (config/config.yaml): relative multipliers of the
# nominal values, except the suction efficiency (absolute). The surrogate's box is the central
# 99.8 % of each marginal (0.1 % and 99.9 % quantiles).
DISTRIBUTIONS = {
    "youngs_modulus": {"distribution": "lognormal", "mean": 1.0, "cov": 0.10},
    "strain_scale": {"distribution": "lognormal", "mean": 1.0, "cov": 0.20},
    "loss_factor": {"distribution": "lognormal", "mean": 1.0, "cov": 0.20},
    "density": {"distribution": "normal", "mean": 1.0, "cov": 0.03},
    "thickness": {"distribution": "normal", "mean": 1.0, "cov": 0.05},
    "length": {"distribution": "normal", "mean": 1.0, "cov": 0.01},
    "width": {"distribution": "normal", "mean": 1.0, "cov": 0.01},
    "suction_efficiency": {"distribution": "uniform", "lower": 0.5, "upper": 1.0},
}
OPERATING = {"voltage": (1.0, 7.0), "speed": (2.0, 8.0)}  # [V], [m/s]
TARGETS = STUDY_TARGETS
STRUCTURE_TARGETS = ("frequency", "flapping_angle", "tip_deflection")
LINEAR = ("thrust", "net_lift_pair")  # negative somewhere: natural units; the rest: log if > 0


def bounds() -> dict[str, tuple[float, float]]:
    box = {
        k: tuple(float(v) for v in marginal(d).ppf([1e-3, 1 - 1e-3]))
        for k, d in DISTRIBUTIONS.items()
    }
    return {**box, **OPERATING}


def design(n: int, seed: int, box) -> dict[str, np.ndarray]:
    u = unit_design("lhs", n, len(box), seed)
    return {k: lo + u[:, j] * (hi - lo) for j, (k, (lo, hi)) in enumerate(box.items())}


def wing_and_material(points, species):
    w = SPECIES[species]
    wing = Wing(
        length=w.length * points["length"],
        width=w.width * points["width"],
        thickness=w.thickness * points["thickness"],
    )
    nominal = IPMC()
    material = IPMC(
        youngs_modulus=nominal.youngs_modulus * points["youngs_modulus"],
        strain_scale=nominal.strain_scale * points["strain_scale"],
        loss_factor=nominal.loss_factor * points["loss_factor"],
        density=nominal.density * points["density"],
    )
    return wing, material


def solve(points, species, method="section75", per_point_aero=True):
    """Solver outputs for every target; one call per point when the suction efficiency varies."""
    wing, material = wing_and_material(points, species)
    n = len(points["voltage"])
    if not per_point_aero:
        p = performance(
            wing,
            material,
            pitch=PITCH,
            speed=points["speed"],
            voltage=points["voltage"],
            method=method,
        )
        return {t: np.asarray(getattr(p, t)) for t in TARGETS}
    out = {t: np.empty(n) for t in TARGETS}
    for i in range(n):
        p = performance(
            Wing(length=wing.length[i], width=wing.width[i], thickness=wing.thickness[i]),
            IPMC(
                **{
                    k: getattr(material, k)[i]
                    for k in ("youngs_modulus", "strain_scale", "loss_factor", "density")
                }
            ),
            pitch=PITCH,
            speed=points["speed"][i],
            voltage=points["voltage"][i],
            method=method,
            aero=AeroParams(suction_efficiency=float(points["suction_efficiency"][i])),
        )
        for t in TARGETS:
            out[t][i] = getattr(p, t)
    return out


def timed(f, *args, **kwargs):
    """Result and CPU time of this process [s] (one thread: the work, whatever else runs on the
    machine; wall-clock time on a shared machine is longer)."""
    t0 = time.process_time()
    out = f(*args, **kwargs)
    return out, time.process_time() - t0


def solver_times(big, species, n_per_point: int) -> dict[str, float]:
    """CPU time [s] of the solver on the points ``big`` (see the module docstring, step 3)."""
    solver = {}
    _, solver["section75"] = timed(solve, big, species, "section75", per_point_aero=False)
    _, solver["strip"] = timed(solve, big, species, "strip", per_point_aero=False)
    wing, material = wing_and_material(big, species)
    _, solver["structure"] = timed(structure.operating_point, wing, material, big["voltage"])
    few = {k: v[:n_per_point] for k, v in big.items()}
    _, t_few = timed(solve, few, species)
    solver["section75_per_point_aero"] = t_few * len(big["voltage"]) / n_per_point
    return solver


def surrogate_rows(args, box, train, test, y_train, y_test, big, solver):
    """Fit, audit and prediction times per target (step 2); the fitted surrogates too."""
    rows, fitted = [], {}
    for target in args.targets:
        s, t_fit = timed(
            sur.fit,
            train,
            y_train[target],
            name=target,
            bounds=box,
            nu=args.nu,
            n_starts=args.starts,
            log_target=False if target in LINEAR else None,
        )
        fitted[target] = s
        report = sur.audit(s, test, y_test[target])
        _, t_pred = timed(sur.predict, s, big)
        _, t_mean = timed(sur.predict_mean, s, big)
        row = {
            "target": target,
            "fit_s": t_fit,
            "predict_s": t_pred,
            "predict_mean_s": t_mean,
            "r2": report["r2"],
            "coverage_90": report["coverage"]["0.9"],
            "trusted": report["trusted"],
            "variance_scale": s.variance_scale,
            "at_upper_bound": s.at_bound()["length_scale_at_upper_bound"],
        }
        if solver:
            own = solver["structure"] if target in STRUCTURE_TARGETS else solver["section75"]
            row["speedup_vs_solver"] = own / t_pred
            row["speedup_vs_strip"] = solver["strip"] / t_pred
            row["speedup_vs_per_point_aero"] = solver["section75_per_point_aero"] / t_pred
        rows.append(row)
    return rows, fitted


def _sklearn_gp(gp, span):
    """scikit-learn's GP with the project's kernel, hyperparameter bounds (the length-scale
    bounds times each input's range ``span``), initial guess, normalisation and jitter;
    ``n_starts - 1`` random restarts (drawn by scikit-learn)."""
    from sklearn.gaussian_process import GaussianProcessRegressor  # the reference only
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

    kernel = ConstantKernel(1.0, gp.constant_bounds) * Matern(
        length_scale=0.5 * span,
        length_scale_bounds=span[:, None] * np.asarray(gp.length_scale_bounds),
        nu=gp.nu,
    ) + WhiteKernel(max(1e-6, 10 * gp.noise_bounds[0]), gp.noise_bounds)
    return GaussianProcessRegressor(
        kernel,
        alpha=sur.JITTER,
        normalize_y=True,
        n_restarts_optimizer=gp.n_starts - 1,
        random_state=gp.seed,
    )


def _rel(a, b, *, pointwise: bool) -> float:
    """Largest difference relative to each value (``pointwise``) or to the range of ``b``."""
    scale = np.abs(b) if pointwise else np.ptp(b)
    return float(np.max(np.abs(a - b) / scale))


def sklearn_rows(args, box, train, y_train, big) -> list[dict]:
    """The project's GP vs scikit-learn's on the same data, by the same calls (step 4)."""
    from sklearn.gaussian_process import GaussianProcessRegressor  # the reference only

    names = list(box)
    X = np.column_stack([train[n] for n in names])
    X_big = np.column_stack([big[n] for n in names])
    span = np.array([hi - lo for lo, hi in box.values()])
    rows = []
    for target in args.sklearn_targets:
        y = np.asarray(y_train[target])
        # the latent target of the project's default (log for a positive one), given to both
        z = y if target in LINEAR or np.any(y <= 0) else np.log(y)
        own = sur.SurrogateRegressor(
            nu=args.nu,
            n_starts=args.starts,
            seed=0,
            bounds=list(box.values()),
            variance_calibration="ml",
        )
        ref = _sklearn_gp(own, span)
        with warnings.catch_warnings():  # ConvergenceWarning: a length scale at its bound
            warnings.simplefilter("ignore")
            _, t_own = timed(own.fit, X, z)
            _, t_sk = timed(ref.fit, X, z)
        (mu, sd), t_own_pred = timed(own.predict, X_big, return_std=True)
        _, t_own_mean = timed(own.predict, X_big)
        (mu_sk, sd_sk), t_sk_pred = timed(ref.predict, X_big, return_std=True)
        _, t_sk_mean = timed(ref.predict, X_big)
        same = GaussianProcessRegressor(
            own.kernel_, alpha=sur.JITTER, optimizer=None, normalize_y=True
        ).fit(X, z)
        mu_same, sd_same = same.predict(X_big, return_std=True)
        theta = own.surrogate_.theta + np.r_[0.0, np.log(span), 0.0]  # length scales in units
        rows.append(
            {
                "target": target,
                "fit_s": t_own,
                "sklearn_fit_s": t_sk,
                "lml": float(ref.log_marginal_likelihood(theta)),
                "sklearn_lml": float(ref.log_marginal_likelihood_value_),
                "max_abs_dtheta": float(np.max(np.abs(theta - ref.kernel_.theta))),
                "predict_s": t_own_pred,
                "predict_mean_s": t_own_mean,
                "sklearn_predict_s": t_sk_pred,
                "sklearn_predict_mean_s": t_sk_mean,
                "mean_rel_diff_optima": _rel(mu, mu_sk, pointwise=False),
                "std_rel_diff_optima": _rel(sd, sd_sk, pointwise=True),
                "mean_rel_diff_same_theta": _rel(mu, mu_same, pointwise=False),
                "std_rel_diff_same_theta": _rel(sd, sd_same, pointwise=True),
            }
        )
    return rows


def sampling_row(s, box) -> dict:
    """``sample_posterior`` times and the pathwise variance accuracy (step 5)."""
    p40, p2, p3 = design(40_000, 4, box), design(2_000, 5, box), design(300, 6, box)
    _, t_path = timed(sur.sample_posterior, s, p40, 100, seed=1, method="pathwise")
    _, t_exact = timed(sur.sample_posterior, s, p2, 100, seed=1, method="exact")
    f = sur.sample_posterior(s, p3, 4000, seed=2, method="pathwise")
    z = np.log(f) if s.log_target else f
    mean = sur.predict_mean(s, p3)
    mean = np.log(mean) if s.log_target else mean
    exact_var = sur.predict(s, p3).latent_std ** 2 - s.kernel_noise_variance * s.target_std_**2
    ratio = np.mean((z - mean) ** 2, axis=0) / exact_var
    return {
        "target": s.name,
        "pathwise_40000x100_s": t_path,
        "exact_2000x100_s": t_exact,
        "pathwise_var_ratio_percentiles_5_50_95": np.percentile(ratio, [5, 50, 95]).tolist(),
    }


def print_results(args, solver, rows, sk_rows, samp) -> None:
    n = f"{args.predict:.0e}"
    if solver:
        print(
            f"\nsolver on {n} points, one core: section75 {solver['section75']:.2f} s, strip "
            f"{solver['strip']:.2f} s, structure alone {solver['structure']:.2f} s; one call "
            f"per point (varying aero) {solver['section75_per_point_aero']:.0f} s (extrapolated)"
        )
    print(
        f"\n{'target':15s} {'fit [s]':>8s} {'pred [s]':>9s} {'mean [s]':>9s} {'R2':>9s} "
        f"{'cov90':>6s} {'trusted':>7s}" + (" x solver  x strip  x per-pt" if solver else "")
    )
    for r in rows:
        line = (
            f"{r['target']:15s} {r['fit_s']:8.1f} {r['predict_s']:9.2f} {r['predict_mean_s']:9.2f} "
            f"{r['r2']:9.6f} {r['coverage_90']:6.3f} {r['trusted']!s:>7s}"
        )
        if solver:
            line += (
                f" {r['speedup_vs_solver']:8.1f} {r['speedup_vs_strip']:8.1f} "
                f"{r['speedup_vs_per_point_aero']:8.0f}"
            )
        print(line)
    if solver:
        print(
            "'x solver': solver time for that target (section75; structure alone for frequency, "
            "flapping angle, tip deflection) over the surrogate's predict; > 1: the surrogate is "
            "faster. The solver returns all targets in one call; the surrogates one target each."
        )
    print(f"\nproject GP vs scikit-learn GaussianProcessRegressor ({args.starts} starts each):")
    for r in sk_rows:
        print(
            f"{r['target']}: fit {r['fit_s']:.1f} s vs {r['sklearn_fit_s']:.1f} s "
            f"(x{r['sklearn_fit_s'] / r['fit_s']:.1f}); log marginal likelihood {r['lml']:.4f} vs "
            f"{r['sklearn_lml']:.4f}, max |d log theta| {r['max_abs_dtheta']:.2g}\n"
            f"  predict {n} points (mean, std) {r['predict_s']:.2f} s vs "
            f"{r['sklearn_predict_s']:.2f} s (x{r['sklearn_predict_s'] / r['predict_s']:.1f}); "
            f"mean only {r['predict_mean_s']:.2f} s vs {r['sklearn_predict_mean_s']:.2f} s\n"
            f"  largest difference of the latent mean (over its range) / std (relative): optima "
            f"{r['mean_rel_diff_optima']:.1e} / {r['std_rel_diff_optima']:.1e}; "
            f"same hyperparameters {r['mean_rel_diff_same_theta']:.1e} / "
            f"{r['std_rel_diff_same_theta']:.1e}"
        )
    if samp:
        p = samp["pathwise_var_ratio_percentiles_5_50_95"]
        print(
            f"\nsample_posterior ({samp['target']}): pathwise 40000 points x 100 "
            f"{samp['pathwise_40000x100_s']:.1f} s, exact 2000 points x 100 "
            f"{samp['exact_2000x100_s']:.1f} s; pathwise / exact pointwise variance (300 points, "
            f"4000 realizations) 5/50/95 %: {p[0]:.2f} / {p[1]:.2f} / {p[2]:.2f}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--species", default="aeshna_multicolor", choices=sorted(SPECIES))
    parser.add_argument("--train", type=int, default=512)
    parser.add_argument("--test", type=int, default=256)
    parser.add_argument("--predict", type=int, default=100_000)
    parser.add_argument("--starts", type=int, default=6, help="optimiser starts (n_starts)")
    parser.add_argument("--nu", type=float, default=2.5)
    parser.add_argument("--targets", nargs="+", default=list(TARGETS), choices=TARGETS)
    parser.add_argument("--sklearn-targets", nargs="*", default=["lift", "thrust"], choices=TARGETS)
    parser.add_argument("--no-solver-timing", action="store_true", help="skip step 3")
    parser.add_argument("--no-sampling", action="store_true", help="skip step 5")
    parser.add_argument(
        "--per-point-calls",
        type=int,
        default=200,
        help="solver calls timed one point at a time (extrapolated)",
    )
    parser.add_argument("--json", help="also write the results to this JSON file")
    args = parser.parse_args()

    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # pragma: no cover
        pass

    box = bounds()
    train, test = design(args.train, 1, box), design(args.test, 2, box)
    y_train, t_train = timed(solve, train, args.species)
    y_test, _ = timed(solve, test, args.species)
    print(
        f"{args.species}: {len(box)} inputs, {args.train} training / {args.test} test points "
        f"(solver, one call per point: {t_train:.1f} s for the training set)"
    )
    big = design(args.predict, 3, box)
    solver = {} if args.no_solver_timing else solver_times(big, args.species, args.per_point_calls)
    rows, fitted = surrogate_rows(args, box, train, test, y_train, y_test, big, solver)
    sk_rows = sklearn_rows(args, box, train, y_train, big)
    samp = None if args.no_sampling else sampling_row(fitted[args.targets[0]], box)
    print_results(args, solver, rows, sk_rows, samp)
    if args.json:
        with open(args.json, "w") as fh:
            out = {"args": vars(args), "solver_s": solver, "targets": rows, "sklearn": sk_rows}
            json.dump({**out, "sampling": samp}, fh, indent=1)


if __name__ == "__main__":
    main()
