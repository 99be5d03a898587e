"""The solver and fitted surrogates as vectorized model callables for the analyses."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from ipmc.analysis.sensitivity.problem import Model
from ipmc.analysis.surrogate import (
    N_FEATURES,
    Surrogate,
    predict,
    predict_mean,
    sample_posterior,
)
from ipmc.physics.aero import AeroParams
from ipmc.physics.checks import check_choice
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.wing import Performance, performance
from ipmc.study.adapters import CONDITIONS, build_physics
from ipmc.study.validity import valid_points

__all__ = ["PERFORMANCE_TARGETS", "SurrogatePosterior", "performance_model", "surrogate_model"]

PERFORMANCE_TARGETS = ("lift", "thrust", "net_lift_pair")
"""Default Sobol targets of the solver: mean lift and thrust of one wing, net lift of a pair."""


def performance_model(
    wing: Wing,
    material: IPMC | None = None,
    aero: AeroParams | None = None,
    *,
    pitch=None,
    speed=None,
    voltage=1.0,
    targets: Sequence[str] = PERFORMANCE_TARGETS,
    **options,
) -> Model:
    """The solver :func:`ipmc.physics.wing.performance` as a vectorized model callable.

    The returned ``model(inputs)`` accepts any fields of Wing/IPMC (over the given ``wing`` and
    ``material``), the aero parameters and the conditions ``pitch`` [rad], ``speed`` [m/s],
    ``voltage`` [V] (over the defaults given here), all broadcasting, and returns the
    ``targets`` (fields of :class:`ipmc.physics.wing.Performance`). Every sample is evaluated
    in one ``performance`` call, aero parameters included (array fields of
    :class:`ipmc.physics.aero.AeroParams` broadcast with the design). ``options`` go to
    ``performance`` (``method``, ``n_phase``, ``n_strips``, ``n_modes``, ``coupling``,
    ``balance``); the float targets are NaN where the coupled solve did not converge and where
    the point lies outside the strip theory's validity domain
    (:func:`ipmc.study.validity.valid_points`): the Sobol and Morris analyses count those
    points (``n_nonfinite``) under their ``nonfinite`` policy.
    """
    if not isinstance(wing, Wing):
        raise TypeError(f"wing must be an ipmc.physics.geometry.Wing, got {type(wing).__name__}")
    material = IPMC() if material is None else material
    aero = AeroParams() if aero is None else aero
    allowed = {f.name for f in dataclasses.fields(Performance)}
    bad = [t for t in targets if t not in allowed]
    if bad:
        raise ValueError(f"targets {bad!r} are not Performance fields {sorted(allowed)!r}")
    defaults = {"pitch": pitch, "speed": speed, "voltage": voltage}

    def model(inputs):
        w, m, aero_over, cond = build_physics(inputs, wing, material, aero)
        cond = {k: cond.get(k, defaults[k]) for k in CONDITIONS}
        missing = [k for k, v in cond.items() if v is None]
        if missing:
            raise ValueError(f"operating conditions {missing!r} are neither fixed nor inputs")
        a = dataclasses.replace(aero, **aero_over) if aero_over else aero
        res = performance(w, m, aero=a, **cond, **options)
        # a point whose coupled solve did not converge has no outputs (model.md sec. 3.8.3),
        # nor has one outside the strip theory's validity domain (docs/validity.md)
        inside = valid_points(
            w,
            frequency=res.frequency,
            tip_deflection=res.tip_deflection,
            speed=cond["speed"],
            method=options.get("method", "section75"),
        ).mask
        solved = np.where(res.coupling_converged & inside, 1.0, np.nan)
        return {
            t: getattr(res, t) * solved if getattr(res, t).dtype.kind == "f" else getattr(res, t)
            for t in targets
        }

    return model


def surrogate_model(
    surrogates: Mapping[str, object],
    *,
    fixed: Mapping[str, float] | None = None,
    statistic: str = "mean",
    out_of_bounds: str = "raise",
) -> Model:
    """Fitted surrogates (:mod:`ipmc.analysis.surrogate`, one per target) as a vectorized
    model callable.

    ``model(inputs)`` returns, per target, :func:`ipmc.analysis.surrogate.predict`'s ``mean``
    (default; the log-normal mean ``exp(mu + s^2/2)`` for a log target) or ``median``
    (``exp(mu)``). ``fixed`` supplies surrogate inputs that are not Sobol inputs (e.g. a fixed
    pitch).

    A GP does not extrapolate: ``out_of_bounds="raise"`` refuses points outside a surrogate's
    bounds; ``"clip"`` moves them onto the bounds (the tails of unbounded marginals, beyond
    the training range, are then evaluated at its edge) and counts them in the callable's
    ``n_clipped`` dict (points with at least one clipped input, per target).

    Cost: the mean-only :func:`ipmc.analysis.surrogate.predict_mean` serves a linear target
    and the median; only the log-normal mean of a log target needs the predictive variance
    (``n_train^2`` per point), which then dominates a large Sobol sample.
    """
    check_choice("statistic", statistic, ("mean", "median"))
    check_choice("out_of_bounds", out_of_bounds, ("raise", "clip"))
    if not isinstance(surrogates, Mapping):
        raise TypeError(
            f"surrogates must map targets to fitted Surrogates, got {type(surrogates).__name__}"
        )
    if not surrogates:
        raise ValueError("surrogates must map at least one target to a fitted Surrogate")
    fixed = dict(fixed or {})

    def model(inputs):
        full = _with_fixed(inputs, fixed)
        out = {}
        for t, s in surrogates.items():
            x = full
            if out_of_bounds == "clip":
                x, outside = _clipped(s, full)
                model.n_clipped[t] = model.n_clipped.get(t, 0) + int(outside.sum())
            if statistic == "median" or not s.log_target:  # the latent mean is enough
                out[t] = predict_mean(s, x)
            else:
                out[t] = predict(s, x).mean
        return out

    model.n_clipped = {}
    return model


def _with_fixed(inputs: Mapping, fixed: Mapping[str, float]) -> dict[str, np.ndarray]:
    """``inputs`` broadcast together, plus the ``fixed`` inputs they do not hold, as arrays."""
    shape = np.broadcast_shapes(*(np.shape(v) for v in inputs.values()))
    full = {k: np.broadcast_to(np.asarray(v, dtype=float), shape) for k, v in inputs.items()}
    full.update({k: np.full(shape, float(v)) for k, v in fixed.items() if k not in full})
    return full


def _clipped(s: Surrogate, full: Mapping[str, np.ndarray]) -> tuple[dict, np.ndarray]:
    """``full`` with the surrogate's inputs clipped onto its bounds, and which points were."""
    x = dict(full)
    outside = np.zeros(np.shape(next(iter(full.values()))), dtype=bool)
    for j, name in enumerate(s.input_names):
        lo, hi = float(s.lower[j]), float(s.upper[j])
        outside |= (full[name] < lo) | (full[name] > hi)
        x[name] = np.clip(full[name], lo, hi)
    return x, outside


@dataclasses.dataclass(frozen=True, eq=False)
class SurrogatePosterior:
    """A fitted GP surrogate as a :class:`ipmc.analysis.sensitivity.Posterior` (the protocol of
    :func:`ipmc.analysis.sensitivity.posterior_sobol` and
    :func:`ipmc.analysis.sensitivity.predictivity`).

    ``mean`` is :func:`ipmc.analysis.surrogate.predict_mean` (for a log target the median
    ``exp(mu)``, the centre of the log-normal realizations) and ``sample`` is
    :func:`ipmc.analysis.surrogate.sample_posterior` (latent function, noise excluded, LOO
    variance scale included, natural units; ``method`` and ``n_features`` are passed on).

    Attributes
    ----------
    surrogate : Surrogate
    fixed : mapping of str to float
        Surrogate inputs that are not inputs of the analysis (e.g. voltage [V] and speed [m/s]
        at the operating point); must lie inside the surrogate's bounds.
    out_of_bounds : {"clip", "raise"}
        Analysis points outside the surrogate's bounds are moved onto them (``"clip"``, as
        :func:`surrogate_model` does: the tails of unbounded marginals are evaluated at the
        box's edge) or refused.
    method : {"auto", "exact", "pathwise"}
    n_features : int
    """

    surrogate: Surrogate
    fixed: Mapping[str, float] = dataclasses.field(default_factory=dict)
    out_of_bounds: str = "clip"
    method: str = "auto"
    n_features: int = N_FEATURES

    def __post_init__(self):
        if not isinstance(self.surrogate, Surrogate):
            raise TypeError(
                f"surrogate must be an ipmc.analysis.surrogate.Surrogate, got "
                f"{type(self.surrogate).__name__}"
            )
        check_choice("out_of_bounds", self.out_of_bounds, ("clip", "raise"))
        check_choice("method", self.method, ("auto", "exact", "pathwise"))
        s = self.surrogate
        for name, value in self.fixed.items():
            if name in s.input_names:
                j = s.input_names.index(name)
                if not s.lower[j] <= float(value) <= s.upper[j]:
                    raise ValueError(
                        f"fixed input {name} = {float(value):g} lies outside the bounds "
                        f"[{s.lower[j]:g}, {s.upper[j]:g}] of surrogate {s.name!r}"
                    )

    def _points(self, inputs: Mapping) -> dict[str, np.ndarray]:
        full = _with_fixed(inputs, self.fixed)
        return _clipped(self.surrogate, full)[0] if self.out_of_bounds == "clip" else full

    def n_outside(self, inputs: Mapping) -> int:
        """Points of ``inputs`` with at least one input outside the surrogate's bounds."""
        return int(_clipped(self.surrogate, _with_fixed(inputs, self.fixed))[1].sum())

    def mean(self, inputs: Mapping) -> np.ndarray:
        """Posterior mean (median for a log target) at ``inputs`` [target units]."""
        return predict_mean(self.surrogate, self._points(inputs))

    def sample(self, inputs: Mapping, n_samples: int, seed: int) -> np.ndarray:
        """``n_samples`` joint realizations at ``inputs`` [target units]."""
        return sample_posterior(
            self.surrogate,
            self._points(inputs),
            n_samples,
            seed=seed,
            method=self.method,
            n_features=self.n_features,
        )
