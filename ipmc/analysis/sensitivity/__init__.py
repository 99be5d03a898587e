"""Global sensitivity analysis: Sobol indices, Morris screening, sensitivity maps (SALib).

Everything here works on a *model callable* and a *problem*, so that the solver, a surrogate
and an analytic test function are interchangeable:

- ``model(inputs) -> outputs``: ``inputs`` maps every input name to a float array of shape
  ``(n, *grid_shape)`` (``grid_shape`` is ``()`` except in :func:`sensitivity_map`), ``outputs``
  maps target names to arrays broadcastable to that shape. The model is called with *all*
  samples at once (or with ``chunk_size`` rows at a time), never point by point.
- ``problem``: a SALib problem dict ``{"names": [...], "bounds": [[low, high], ...]}``
  (``num_vars`` is optional). Samples are drawn in the unit hypercube and mapped to the inputs
  either linearly onto ``bounds`` or, when ``transform`` is given, by ``transform(u)`` with
  ``u`` of shape ``(n, D)`` returning a dict of input arrays; pass the Monte-Carlo design's
  inverse-CDF map there (:func:`ipmc.study.experiments.uncertain_inputs`) so that the Sobol indices
  refer to the same input distributions as the uncertainty study; ``bounds`` are then not used
  for the mapping.

Sobol indices use SALib's Saltelli/Sobol' sampler (``SALib.sample.sobol.sample``, scrambled,
seeded) and estimator (``SALib.analyze.sobol.analyze``: Saltelli et al. 2010 for first order,
Jansen's for total; bootstrap confidence half-widths ``z * std`` of ``n_bootstrap`` resamples).
:func:`sobol_indices` is :func:`sobol_sample` (the Saltelli rows), :func:`evaluate` (the model
on all of them) and :func:`sobol_analyze` (the estimator on any outputs in that row order).
Morris uses ``SALib.sample.morris.sample`` / ``SALib.analyze.morris.analyze`` in the unit cube,
so ``mu_star`` is the mean absolute change of the output per full unit-cube step and is
comparable across inputs of different units.

Policy for failed or masked points (non-finite outputs)
-------------------------------------------------------
A Saltelli sample is a block structure: base row ``A_i``, the ``D`` rows ``AB_i^(j)`` and ``B_i``
belong together, and the estimators pair them by position. Dropping single rows silently
shifts every later block and corrupts all indices, so it is never done. Two explicit policies:

- ``nonfinite="nan"`` (default): if any output of the sample is NaN or inf for a target, every
  index of that target is NaN and ``n_nonfinite`` says how many rows failed. This is the honest
  answer: the variance decomposition is undefined where the model is undefined.
- ``nonfinite="drop_blocks"``: whole blocks ``i`` (all ``D + 2`` rows of base sample ``i``) that
  contain a non-finite output are removed and the indices are computed on the remaining
  ``N - n_dropped`` blocks, which are still independent, correctly paired Saltelli blocks.
  The result is the decomposition of the variance *conditional on the model succeeding*; it is
  biased when failures depend on the inputs, so ``n_dropped_blocks`` is stored with the result
  and the caller must report it. Imputation was rejected: any fill value injects variance
  attributed to whichever input caused the failure.

Points outside the strip theory's validity domain (:func:`ipmc.study.validity.valid_points`,
docs/validity.md) are masked points of the solver model (:func:`performance_model`): under
``nan`` a sample that reaches outside the domain gets no indices (refused, with the count);
under ``drop_blocks`` the indices are conditional on the domain, with the count of dropped
blocks.

An output that is constant over the whole sample has no variance to decompose: its indices
are NaN with ``status = "constant"``.

Surrogate indices with the surrogate's own uncertainty
------------------------------------------------------
A surrogate's indices are only as good as the surrogate *on the distribution the analysis
samples*. :func:`predictivity` measures ``Q^2`` and the posterior-variance ratio on fresh solver
points of that distribution and :func:`gate` turns ``Q^2`` into a verdict; :func:`choose_source`
picks the better of a global and a local surrogate. :func:`posterior_sobol` computes the indices
under ``K`` posterior realizations and ``B`` bootstrap resamples (Le Gratiet et al. 2014), with
an interval that covers both the surrogate's and the Monte-Carlo error and the split of the
variance between them; anything with ``mean`` and ``sample`` methods is a posterior
(:class:`Posterior`; :class:`SurrogatePosterior` adapts a fitted GP). :func:`agreement` states,
per index, whether the solver's index agrees with the posterior interval.

Modules
-------
``problem`` (problems, unit-cube mapping, argument checks), ``evaluate`` (batched model
calls), ``sobol``, ``estimators`` (SALib's S1/ST estimators vectorised over output vectors and
bootstrap resamples), ``posterior`` (:func:`posterior_sobol`), ``predictivity``, ``morris``,
``maps`` (:func:`sensitivity_map`), ``compare`` (solver vs surrogate indices), ``models``
(:func:`performance_model` wraps the solver :func:`ipmc.physics.wing.performance`, all samples in
one batched call, aero parameters included; :func:`surrogate_model` and
:class:`SurrogatePosterior` wrap fitted :mod:`ipmc.analysis.surrogate` GPs). The pipeline's
entry points are in :mod:`ipmc.stages.sensitivity`.
"""

from ipmc.analysis.sensitivity.compare import (
    AGREE_CODES,
    AGREEMENT_CODES,
    AGREEMENT_RULE,
    COMPARE_VARIABLES,
    INDEX_DIM,
    agreement,
    compare,
    resolution_bounds,
)
from ipmc.analysis.sensitivity.estimators import bootstrap_counts, saltelli_indices
from ipmc.analysis.sensitivity.evaluate import evaluate
from ipmc.analysis.sensitivity.maps import MAP_TARGET_ATTR, sensitivity_map
from ipmc.analysis.sensitivity.models import (
    PERFORMANCE_TARGETS,
    SurrogatePosterior,
    performance_model,
    surrogate_model,
)
from ipmc.analysis.sensitivity.morris import MORRIS_INDICES, morris
from ipmc.analysis.sensitivity.posterior import (
    GROUP_BUDGET,
    INDICES,
    Posterior,
    posterior_sobol,
)
from ipmc.analysis.sensitivity.predictivity import (
    SOURCES,
    choose_source,
    format_q2,
    gate,
    predictivity,
    q2,
)
from ipmc.analysis.sensitivity.problem import (
    INPUT_DIM,
    NONFINITE_POLICIES,
    TARGET_DIM,
    Model,
    Transform,
    check_problem,
    make_problem,
    to_inputs,
    unit_problem,
)
from ipmc.analysis.sensitivity.sobol import (
    INDEX_LONG_NAMES,
    analyze_vector,
    sobol_analyze,
    sobol_indices,
    sobol_sample,
)

__all__ = [
    "AGREEMENT_CODES",
    "AGREEMENT_RULE",
    "AGREE_CODES",
    "COMPARE_VARIABLES",
    "GROUP_BUDGET",
    "INDEX_DIM",
    "INDEX_LONG_NAMES",
    "INDICES",
    "INPUT_DIM",
    "MAP_TARGET_ATTR",
    "MORRIS_INDICES",
    "NONFINITE_POLICIES",
    "PERFORMANCE_TARGETS",
    "SOURCES",
    "TARGET_DIM",
    "Model",
    "Posterior",
    "SurrogatePosterior",
    "Transform",
    "agreement",
    "analyze_vector",
    "bootstrap_counts",
    "check_problem",
    "choose_source",
    "compare",
    "evaluate",
    "format_q2",
    "gate",
    "make_problem",
    "morris",
    "performance_model",
    "posterior_sobol",
    "predictivity",
    "q2",
    "resolution_bounds",
    "saltelli_indices",
    "sensitivity_map",
    "sobol_analyze",
    "sobol_indices",
    "sobol_sample",
    "surrogate_model",
    "to_inputs",
    "unit_problem",
]
