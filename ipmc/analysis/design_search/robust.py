"""Robustness of front designs under the Monte-Carlo study's material and geometry uncertainty.

Every design is run with the same ``N`` draws of the uncertain inputs (common random numbers,
so designs are compared on the same material batches), all designs and draws in one batched
solver call. The draws are the Monte-Carlo study's: :func:`ipmc.study.experiments.sample_inputs`
(its marginals and inverse CDFs, one unit-design column per input in sorted name order), and a
``relative`` draw (the default) multiplies the design's own value for a geometry input and the
space's nominal value for a material or aerodynamic input, exactly as the Monte-Carlo cube
multiplies a species' nominal; an absolute draw is the value itself. Operating conditions
(voltage, pitch, speed) stay at the design's values.

Per design: ``P(net lift > 0 and thrust >= 0)`` with a Wilson (or Clopper-Pearson) interval
(:func:`ipmc.analysis.uncertainty.probability_positive`), ``P(flapping angle <= limit)``, and
mean, standard deviation and 5/50/95 % quantiles of the net lift and the power of the pair
(:func:`ipmc.analysis.uncertainty.summarize`). A draw outside an input's physical domain
(:data:`ipmc.study.experiments.PARAMETERS`, e.g. a negative thickness from a normal tail) is not
evaluated and counts in no statistic, nor does a draw outside the strip theory's validity
domain (:func:`ipmc.study.validity.valid_points`; ``n_valid`` says how many remain).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import xarray as xr

from ipmc.analysis.design_search.front import Constraints
from ipmc.analysis.design_search.space import VARIABLES, DesignSpace, evaluate
from ipmc.analysis.uncertainty import QUANTILES, probability_positive, summarize
from ipmc.physics import checks as _checks
from ipmc.study.experiments import PARAMETERS, sample_inputs

__all__ = ["robustness", "uncertain_inputs"]


def _in_domain(name: str, value: np.ndarray) -> np.ndarray:
    p = PARAMETERS[name]
    above = value >= p.lower if p.lower_inclusive else value > p.lower
    return np.isfinite(value) & above & (value <= p.upper)


def uncertain_inputs(
    space: DesignSpace,
    designs: Mapping[str, np.ndarray],
    parameters: Mapping[str, Mapping],
    *,
    n_samples: int,
    kind: str = "sobol",
    seed: int,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], np.ndarray]:
    """The Monte-Carlo inputs about each design (module docstring).

    Parameters
    ----------
    designs : mapping
        Physical values [SI, rad] of the k designs, name -> (k,) (every free variable).
    parameters : mapping
        Uncertain inputs, name -> distribution spec of :func:`ipmc.study.experiments.marginal`
        with an optional ``relative`` (default True); names from
        :data:`ipmc.study.experiments.PARAMETERS`.
    n_samples, kind, seed
        ``N`` draws of :func:`ipmc.study.experiments.sample_inputs` with this design kind and seed.

    Returns
    -------
    values, overrides, in_domain
        Design variables (k, N) or (k, 1), material/aero overrides (k, N) or (1, N), and the
        (k, N) mask of draws inside every input's domain (outside ones hold the design's own
        value so the solver can run; their outputs are to be discarded).
    """
    n_samples = _checks.check_int_at_least("n_samples", n_samples, 2)
    unknown = sorted(set(parameters) - set(PARAMETERS))
    if unknown:
        raise ValueError(f"unknown uncertain inputs {unknown}; allowed: {sorted(PARAMETERS)}")
    draws = sample_inputs(parameters, n_samples, kind, seed)
    seed = _checks.check_int_at_least("seed", seed, 0)
    missing = [n for n in space.names if n not in designs]
    if missing:
        raise ValueError(f"designs lack the free variables {missing}")
    values = {
        n: np.atleast_1d(np.asarray(designs.get(n, space.fixed.get(n)), dtype=float))[:, None]
        for n in VARIABLES
    }
    k = max(len(v) for v in values.values())
    overrides: dict[str, np.ndarray] = {}
    ok = np.ones((k, n_samples), dtype=bool)
    for name, spec in parameters.items():
        draw = draws[name][None, :]
        group = PARAMETERS[name].group
        if group == "geometry":
            nominal = values[name]
        else:
            nominal = getattr(space.material if group == "material" else space.aero, name)
        value = (
            nominal * draw if spec.get("relative", True) else np.broadcast_to(draw, (1, n_samples))
        )
        inside = _in_domain(name, np.broadcast_to(value, (k, n_samples)))
        ok &= inside
        value = np.where(inside, value, nominal)
        (values if group == "geometry" else overrides)[name] = value
    return values, overrides, ok


def robustness(
    space: DesignSpace,
    designs: Mapping[str, np.ndarray],
    parameters: Mapping[str, Mapping],
    *,
    n_samples: int = 1024,
    kind: str = "sobol",
    seed: int,
    constraints: Constraints | None = None,
    conf_level: float = 0.95,
    interval: str = "wilson",
    quantiles: Sequence[float] = QUANTILES,
) -> xr.Dataset:
    """Robustness statistics of k designs under uncertainty, a Dataset along ``design``.

    Variables: ``p_success`` = P(net lift > 0 and thrust >= 0), ``p_success_lower``,
    ``p_success_upper`` (``conf_level`` interval, ``interval`` = wilson | clopper_pearson),
    ``p_valid`` = P(flapping angle <= the constraints' limit), ``n_valid`` (draws inside the
    inputs' domains and the strip theory's validity domain), and ``net_lift_pair_stats`` [N],
    ``power_pair_stats`` [W] along ``statistic`` (mean, std, sem, q05, q50, q95 for the
    default quantiles).
    """
    constraints = Constraints() if constraints is None else constraints
    values, overrides, ok = uncertain_inputs(
        space, designs, parameters, n_samples=n_samples, kind=kind, seed=seed
    )
    out = evaluate(space, values, overrides=overrides)
    # a draw outside the strip theory's validity domain has no numbers: in no statistic either
    ok = ok & (np.asarray(out["strip_validity"]) == 0)
    dims = ("design", "sample")

    def masked(x):
        return xr.DataArray(np.where(ok, x, np.nan), dims=dims)

    success = (out["net_lift_pair"] > 0.0) & (out["thrust"] >= 0.0)
    p = probability_positive(
        masked(np.where(success, 1.0, -1.0)).rename("success"),
        "sample",
        conf_level=conf_level,
        method=interval,
    )
    valid = masked((out["flapping_angle"] <= constraints.max_flapping_angle).astype(float))
    objectives = {k: masked(out[k]) for k in ("net_lift_pair", "power_pair")}
    stats = summarize(xr.Dataset(objectives), "sample", quantiles=quantiles)
    label = f"{conf_level:g} {interval} interval"
    ds = xr.Dataset(
        {
            "p_success": p["p"].assign_attrs(
                units="1", long_name="P(net lift of the pair > 0 and thrust >= 0)"
            ),
            "p_success_lower": p["lower"].assign_attrs(units="1", long_name=f"{label}, lower"),
            "p_success_upper": p["upper"].assign_attrs(units="1", long_name=f"{label}, upper"),
            "p_valid": valid.mean("sample").assign_attrs(
                units="1", long_name="P(flapping angle <= the model-validity limit)"
            ),
            "n_valid": p["n_valid"].assign_attrs(
                long_name="draws inside the inputs' domains and the strip theory's validity domain"
            ),
            "net_lift_pair_stats": stats["net_lift_pair"].assign_attrs(
                units="N", long_name="net lift of the pair under uncertainty"
            ),
            "power_pair_stats": stats["power_pair"].assign_attrs(
                units="W", long_name="aerodynamic input power of the pair under uncertainty"
            ),
        }
    )
    ds.attrs.update(
        {
            "n_samples": int(n_samples),
            "sample_design": kind,
            "seed": int(seed),
            "uncertain_inputs": "; ".join(
                f"{n}: " + ", ".join(f"{k}={v}" for k, v in spec.items())
                for n, spec in parameters.items()
            ),
        }
    )
    return ds
