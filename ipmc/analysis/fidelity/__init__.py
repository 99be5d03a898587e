"""Multi-fidelity surrogates: a high-fidelity model (the UVLM) as the strip theory's
``rho f_strip(x) + beta + delta(x)``, with the strip theory evaluated exactly at every input.

The strip solver is as fast as a GP prediction, so it is never modelled: it is the regressor
of a linear model whose residual ``delta`` is a Gaussian process (the project's GP,
:mod:`ipmc.analysis.surrogate`). ``rho`` and ``beta`` are the strip theory's measured bias
(with standard errors); the intervals come from ``delta`` and the coefficients' uncertainty.

Workflow (the library is pure: the high fidelity is run by the caller)::

    regressor = StripRegressor(spec, "anax_parthenope_julius", "section75", "lift",
                               fixed={"pitch": 6.5})
    mf = fit(train_inputs, uvlm_lift, regressor(train_inputs), regressor=regressor,
             name="lift", bounds=design_box, target_units="N")
    mf.rho, mf.rho_se, mf.beta, mf.beta_se         # the strip theory's bias
    pred = predict(mf, inputs)                     # calls the strip solver at the inputs
    report = audit(mf, test_inputs, uvlm_test)     # vs strip alone and a UVLM-only GP
    save(mf, "lift.nc", audit=report, check_inputs=test_inputs)
    mf = load("lift.nc")                           # no optimiser run; verified
    mf.mean(inputs), mf.sample(inputs, 100, seed=1)  # the posterior protocol

Modules: :mod:`~ipmc.analysis.fidelity.model` (fit: GLS alternating with the GP fit;
prediction), :mod:`~ipmc.analysis.fidelity.sampling` (posterior realizations, exact and
pathwise), :mod:`~ipmc.analysis.fidelity.regressor` (the strip theory at design inputs),
:mod:`~ipmc.analysis.fidelity.auditing`, :mod:`~ipmc.analysis.fidelity.calibration` (the
intervals scaled by leave-one-out on the training points),
:mod:`~ipmc.analysis.fidelity.store` (netCDF + JSON, no pickle). The pipeline's stage is
:mod:`ipmc.stages.fidelity`.
"""

from ipmc.study.codehash import lazy_exports

# The names below are imported on first use (PEP 562), so that a job that needs one of them
# loads only its module: a UVLM job imported scikit-learn, scipy.stats and scipy.optimize
# through here (the import of ipmc.stages.fidelity took 1.95 s CPU, 0.85 s without them);
# `from ipmc.analysis.fidelity import X` works as before.
_EXPORTS = {
    "audit": "auditing",
    "scores": "auditing",
    "calibrate": "calibration",
    "calibration_mask": "calibration",
    "conformal_quantile": "calibration",
    "interval_scale": "calibration",
    "loo_residuals": "calibration",
    "rescaled": "calibration",
    "MIN_TRAIN": "model",
    "FidelityPrediction": "model",
    "MultiFidelitySurrogate": "model",
    "fit": "model",
    "gls": "model",
    "log_likelihood": "model",
    "predict": "model",
    "sample_posterior": "model",
    "INVISCID_AERO": "regressor",
    "StripRegressor": "regressor",
    "strip_values": "regressor",
    "FORMAT": "store",
    "REPRODUCE_RTOL": "store",
    "load": "store",
    "save": "store",
    "training_sha256": "store",
}


__getattr__, __dir__ = lazy_exports(__name__, globals(), _EXPORTS)


__all__ = [
    "FORMAT",
    "INVISCID_AERO",
    "MIN_TRAIN",
    "REPRODUCE_RTOL",
    "FidelityPrediction",
    "MultiFidelitySurrogate",
    "StripRegressor",
    "audit",
    "calibrate",
    "calibration_mask",
    "conformal_quantile",
    "fit",
    "gls",
    "interval_scale",
    "load",
    "log_likelihood",
    "loo_residuals",
    "predict",
    "rescaled",
    "sample_posterior",
    "save",
    "scores",
    "strip_values",
    "training_sha256",
]
