"""Calibration of uncertain parameters to reported numbers by weighted least squares.

Generic core (:func:`calibrate`, :func:`calibrate_joint`, :func:`consistency_verdict`) works on
a *vectorized model callable*: ``model(params) -> outputs`` where ``params`` maps every
parameter name to a float array of shape ``(m,)`` (m parameter sets evaluated at once) and
``outputs`` maps target names to arrays of shape ``(m,)``. The physics adapters
(:func:`structure_model`, :func:`seed_model`) build such callables, the latter for the seed's
reproduction targets (docs/model.md sec. 5).

Parametrization
---------------
Each :class:`FitParameter` is optimised in a unit coordinate ``z`` in [0, 1]:
``scale="log"`` maps ``z`` linearly onto ``[log lower, log upper]`` (positive quantities:
Young's modulus, loss factor, strain scale, suction efficiency); ``scale="linear"`` maps it
onto ``[lower, upper]`` (quantities that may be 0 or negative: the clamp length, whose
physical default is 0 so that ``log(L_c)`` does not exist, and the zero-lift angle).

Residuals
---------
For a target with reported value ``s``, model value ``m`` and weight ``w``:

- ``kind="log"`` (default; positive quantities): ``r = w (log m - log s)``, so a factor 2 too
  high costs the same as a factor 2 too low;
- ``kind="relative"`` (quantities that can change sign, such as the net lift of a pair or the
  thrust): ``r = w (m - s) / |s|``, which equals the log residual to first order near the
  target and stays defined when ``m <= 0``.

A non-finite model output, or ``m <= 0`` for a log target, gives ``r = w * penalty`` (default
10, i.e. as bad as a factor e^10); the optimizer then moves away from the failed region, and a
final result that still contains a penalised target is flagged ``"penalised": true``.

Optimizer and errors
--------------------
``scipy.optimize.least_squares`` (trust-region reflective, bounds [0, 1] in ``z``) from
``n_starts`` Latin-hypercube starts (``scipy.stats.qmc.LatinHypercube``, fixed seed), plus the
parameters' ``initial`` values when all are given. The Jacobian is a central difference in
``z`` evaluated for all ``2p`` perturbed sets in one model call. At the best optimum the
covariance of the transformed parameters ``t`` (``log x`` or ``x``) is
``s^2 (J^T J)^-1``, ``s^2 = sum r^2 / (n_targets - p)`` (weights are relative; their absolute
scale is estimated from the misfit). Standard errors are therefore NaN when the problem is
under-determined (``n_targets <= p``: no degrees of freedom for ``s^2``) and ``inf`` for
parameters in a direction that the targets do not inform (singular ``J``); both cases are
stated in the result, and ``"poorly_determined"`` when ``se_log > 1`` (log parameters) or
``se`` exceeds the bound range (linear). For log parameters ``se`` is the delta-method
``x * se_log``.

The seed's numbers
------------------
:func:`seed_calibration` fits :data:`DEFAULT_PARAMETERS` (optionally
:data:`OPTIONAL_PARAMETERS`) to the targets of :data:`SEED_TARGETS`, whose values are read
from :data:`ipmc.seed.SEED_VALUES` (docs/model.md sec. 5) and converted to SI: (a) per
species, (b) jointly for the three species with one parameter set. The model evaluation is
:func:`seed_model`, a vectorized re-implementation of the reproduction's procedure for the
optimizer (one broadcast ``performance`` call per batch of parameter sets, coarser sweeps
with parabolic peak refinement; tested against :func:`ipmc.analysis.reproduction.reproduce`).
Signed targets (thrust, net lift of a pair) use relative residuals, the rest log residuals. The
verdict (:func:`consistency_verdict`) gives the peak-frequency ratios at the joint optimum,
the targets that dominate the cost and, per parameter, which targets pull it up or down.

Modules
-------
``core`` (:class:`FitParameter`, :class:`Target`, residuals, :func:`calibrate`,
:func:`calibrate_joint`, the covariance), ``verdict`` (:func:`consistency_verdict`), ``models``
(:func:`structure_model`), ``seed_fit`` (the seed's targets, :func:`seed_model`,
:func:`seed_calibration`, the default and optional parameters). The pipeline's entry point is
:mod:`ipmc.stages.calibration`.
"""

from ipmc.analysis.calibration.core import (
    PENALTY,
    FitParameter,
    Model,
    Target,
    calibrate,
    calibrate_joint,
    covariance,
    residuals,
)
from ipmc.analysis.calibration.models import STRUCTURE_OUTPUTS, structure_model
from ipmc.analysis.calibration.seed_fit import (
    COARSE_STEPS,
    DEFAULT_PARAMETERS,
    DEFAULT_WEIGHTS,
    OPTIONAL_PARAMETERS,
    SEED_TARGETS,
    STRUCTURE_TARGETS,
    parameters_from_names,
    refined_peak,
    seed_calibration,
    seed_model,
    seed_targets,
)
from ipmc.analysis.calibration.verdict import consistency_verdict

__all__ = [
    "COARSE_STEPS",
    "DEFAULT_PARAMETERS",
    "DEFAULT_WEIGHTS",
    "OPTIONAL_PARAMETERS",
    "PENALTY",
    "SEED_TARGETS",
    "STRUCTURE_OUTPUTS",
    "STRUCTURE_TARGETS",
    "FitParameter",
    "Model",
    "Target",
    "calibrate",
    "calibrate_joint",
    "consistency_verdict",
    "covariance",
    "parameters_from_names",
    "refined_peak",
    "residuals",
    "seed_calibration",
    "seed_model",
    "seed_targets",
    "structure_model",
]
