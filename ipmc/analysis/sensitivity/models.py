"""The solver and fitted surrogates as vectorized model callables for the analyses."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from ipmc.analysis.sensitivity.problem import Model
from ipmc.analysis.surrogate import predict, predict_mean
from ipmc.physics.aero import AeroParams
from ipmc.physics.checks import check_choice
from ipmc.physics.geometry import Wing
from ipmc.physics.material import IPMC
from ipmc.physics.wing import Performance, performance
from ipmc.study.adapters import CONDITIONS, build_physics

__all__ = ["PERFORMANCE_TARGETS", "performance_model", "surrogate_model"]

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
    ``performance`` (``method``, ``n_phase``, ``n_strips``, ``n_modes``).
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
        return {t: getattr(res, t) for t in targets}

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
        shape = np.broadcast_shapes(*(np.shape(v) for v in inputs.values()))
        full = {k: np.broadcast_to(np.asarray(v, dtype=float), shape) for k, v in inputs.items()}
        full.update({k: np.full(shape, float(v)) for k, v in fixed.items() if k not in full})
        out = {}
        for t, s in surrogates.items():
            x = full
            if out_of_bounds == "clip":
                x = dict(full)
                outside = np.zeros(shape, dtype=bool)
                for j, name in enumerate(s.input_names):
                    lo, hi = float(s.lower[j]), float(s.upper[j])
                    outside |= (full[name] < lo) | (full[name] > hi)
                    x[name] = np.clip(full[name], lo, hi)
                model.n_clipped[t] = model.n_clipped.get(t, 0) + int(outside.sum())
            if statistic == "median" or not s.log_target:  # the latent mean is enough
                out[t] = predict_mean(s, x)
            else:
                out[t] = predict(s, x).mean
        return out

    model.n_clipped = {}
    return model
