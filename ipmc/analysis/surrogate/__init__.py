"""Gaussian-process surrogates of the solver's outputs, audited against fresh solver runs.

A :class:`Surrogate` is a GP with kernel ``c * Matern(anisotropic, nu) + noise`` on inputs
scaled to the unit box of the design bounds and a normalised (zero-mean, unit-variance, possibly
log) target, plus everything needed to trust, store and rebuild it: input names and bounds,
whether the target is modelled in log space, the training data, the fitted hyperparameters and
the Cholesky factor they give.

Workflow (the library stays pure: the solver is called by the caller, through a callback)::

    sur = fit(train_inputs, train_target, name="lift", bounds=design_bounds)
    sur, history = refine(sur, candidates, evaluate, rounds=2, batch_size=32,
                          test_inputs=test_inputs, test_target=test_target)
    report = audit(sur, test_inputs, test_target)
    save(sur, "results/surrogates/aeshna/lift.nc", audit=report, history=history,
         check_inputs=test_inputs)
    sur = load("results/surrogates/aeshna/lift.nc")      # no optimizer run; verified
    pred = predict(sur, inputs)                          # natural units
    mean = predict_mean(sur, sobol_inputs)               # no variance: cheap
    paths = sample_posterior(sur, inputs, 100, seed=1)   # (100, n_points) realizations

The same GP as a scikit-learn estimator (:class:`SurrogateRegressor`, the same numbers bit for
bit), for ``cross_val_score``, a ``Pipeline`` or a swap with ``GaussianProcessRegressor``::

    gp = SurrogateRegressor(bounds=box, log_target=True).fit(X, y)   # X: (n, n_inputs)
    mean, std = gp.predict(X_new, return_std=True)
    paths = gp.sample_y(X_new, 100, random_state=1)                 # (n_points, 100)
    gp.surrogate_                          # the Surrogate that audit, save, ... take
    SurrogateRegressor.from_surrogate(load("results/surrogates/aeshna/lift.nc"))

Modules: :mod:`~ipmc.analysis.surrogate.kernel` (Matern correlation, log marginal likelihood and
gradient, spectral density), :mod:`~ipmc.analysis.surrogate.optimize` (multi-start L-BFGS-B),
:mod:`~ipmc.analysis.surrogate.inputs`, :mod:`~ipmc.analysis.surrogate.model` (the dataclasses,
predict), :mod:`~ipmc.analysis.surrogate.fitting` (fit, update),
:mod:`~ipmc.analysis.surrogate.sampling` (posterior realizations),
:mod:`~ipmc.analysis.surrogate.estimator` (the scikit-learn estimator),
:mod:`~ipmc.analysis.surrogate.auditing`, :mod:`~ipmc.analysis.surrogate.refinement`,
:mod:`~ipmc.analysis.surrogate.store`. The pipeline's stage is :mod:`ipmc.stages.surrogate`.

Choices, stated once:

- **Scaling.** Inputs are mapped to ``[0, 1]`` with the surrogate's *bounds* (the design box when
  given, else the training min/max), not with the training min/max of each refit, so adding
  points never moves the scaling and a length scale reads as a fraction of the input's range.
- **Log targets.** A positive target may be modelled as ``log(y)``; the GP is then Gaussian in
  log space and the prediction in natural units is log-normal. :attr:`Prediction.mean` and
  :attr:`Prediction.std` are that log-normal's exact mean ``exp(mu + s^2/2)`` and standard
  deviation; :attr:`Prediction.median` is ``exp(mu)``. Quantiles and intervals are transformed
  exactly (``exp`` of the log-space quantile), never by a Gaussian approximation in natural units;
  the audit's coverage and PIT values use them. Targets that can be negative stay linear.
- **Predictive intervals** include the fitted white-noise variance (they are intervals for a
  fresh solver output at that input); posterior realizations (:func:`sample_posterior`) are of
  the latent function and exclude it.
- **Hyperparameters** maximise the log marginal likelihood with L-BFGS-B from ``n_starts``
  starts: the initial guess, then log-uniform random starts drawn with ``seed`` (as
  scikit-learn draws its restarts). By default the signal and noise variances are then rescaled
  by leave-one-out cross-validation (``variance_calibration="loo"``, Bachoc 2013): for smooth
  deterministic targets maximum likelihood alone gives intervals several times too wide. The
  objective and its gradient are computed here, in closed form for the Matern kernel with
  BLAS-level array operations (``benchmarks/bench_surrogate.py`` compares the fit time and the
  optimum with scikit-learn's ``GaussianProcessRegressor``); tests check the objective and
  gradient against scikit-learn's ``log_marginal_likelihood``.
- **Prediction** uses the surrogate's own Cholesky factor and dual coefficients, in chunks with
  reused buffers, the variance as a triangular product with the inverse factor; tests check mean
  and std against scikit-learn's ``GaussianProcessRegressor.predict`` at the same
  hyperparameters. :func:`predict_mean` skips the variance.
- **Storage** has no pickle: a netCDF file (training data, bounds, hyperparameters) and a JSON
  file beside it (audit, training-set sha256, package versions, seed, stored predictions that
  :func:`load` reproduces to 1e-10 before returning).
"""

from ipmc.study.codehash import lazy_exports

# The names below are imported on first use (PEP 562), so that a job that needs one of them
# loads only its module: a UVLM job imported scikit-learn, scipy.stats and scipy.optimize
# through here (the import of ipmc.stages.fidelity took 1.95 s CPU, 0.85 s without them);
# `from ipmc.analysis.surrogate import X` works as before.
_EXPORTS = {
    "COVERAGE_90_RANGE": "auditing",
    "COVERAGE_LEVELS": "auditing",
    "R2_MIN": "auditing",
    "STD_DISCREPANCY_MAX": "auditing",
    "audit": "auditing",
    "SurrogateRegressor": "estimator",
    "fit": "fitting",
    "update": "fitting",
    "BOUNDS_RTOL": "inputs",
    "JITTER": "kernel",
    "NU_CHOICES": "kernel",
    "AT_BOUND_MARGIN": "model",
    "Prediction": "model",
    "Surrogate": "model",
    "predict": "model",
    "predict_mean": "model",
    "refine": "refinement",
    "select_batch": "refinement",
    "EXACT_AUTO_MAX_POINTS": "sampling",
    "EXACT_MAX_POINTS": "sampling",
    "N_FEATURES": "sampling",
    "SAMPLE_JITTER": "sampling",
    "sample_posterior": "sampling",
    "AUDIT_KEY": "store",
    "FORMAT": "store",
    "HISTORY_KEY": "store",
    "META_KEY": "store",
    "REPRODUCE_RTOL": "store",
    "load": "store",
    "save": "store",
    "training_sha256": "store",
}


__getattr__, __dir__ = lazy_exports(__name__, globals(), _EXPORTS)


__all__ = [
    "AT_BOUND_MARGIN",
    "AUDIT_KEY",
    "BOUNDS_RTOL",
    "COVERAGE_90_RANGE",
    "COVERAGE_LEVELS",
    "EXACT_AUTO_MAX_POINTS",
    "EXACT_MAX_POINTS",
    "FORMAT",
    "HISTORY_KEY",
    "JITTER",
    "META_KEY",
    "NU_CHOICES",
    "N_FEATURES",
    "R2_MIN",
    "REPRODUCE_RTOL",
    "SAMPLE_JITTER",
    "STD_DISCREPANCY_MAX",
    "Prediction",
    "Surrogate",
    "SurrogateRegressor",
    "audit",
    "fit",
    "load",
    "predict",
    "predict_mean",
    "refine",
    "sample_posterior",
    "save",
    "select_batch",
    "training_sha256",
    "update",
]
