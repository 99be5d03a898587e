"""Weighted least squares from several starts, with standard errors and identifiability.

The types (:class:`FitParameter`, :class:`Target`), the residuals, :func:`calibrate` (one
parameter set, one model) and :func:`calibrate_joint` (several groups sharing parameters).
Definitions are in :mod:`ipmc.analysis.calibration`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np
from scipy import optimize
from scipy.stats import qmc

from ipmc.physics.checks import check_choice, check_in_range, check_int_at_least

Model = Callable[[Mapping[str, np.ndarray]], Mapping[str, np.ndarray]]
"""``model(params) -> outputs``: parameter name -> ``(m,)`` array, target -> ``(m,)`` array."""

__all__ = ["PENALTY", "FitParameter", "Model", "Target", "calibrate", "calibrate_joint"]

PENALTY = 10.0
"""Residual (before weighting) of a failed or non-positive model output: a factor e^10."""

DEFINITIONS = {
    "residual_log": "w (log model - log reported)",
    "residual_relative": "w (model - reported) / |reported|",
    "cost": "0.5 sum residual^2",
    "se": "sqrt(diag(s^2 (J^T J)^-1)), s^2 = sum r^2 / dof, J w.r.t. log x or x",
    "pull": "-r_i dr_i/dt_j: where target i alone would move parameter j (>0 up)",
}
"""The result's ``definitions``: what its residuals, cost, standard errors and pulls mean."""


@dataclass(frozen=True)
class FitParameter:
    """One calibrated parameter.

    Parameters
    ----------
    name : str
        Name as the model expects it (e.g. ``"youngs_modulus"``).
    lower, upper : float
        Bounds [parameter units]; ``lower > 0`` for ``scale="log"``.
    scale : {"log", "linear"}
        Optimisation coordinate, see :mod:`ipmc.analysis.calibration`.
    initial : float, optional
        A start value (e.g. the project default), used as an extra start.
    """

    name: str
    lower: float
    upper: float
    scale: str = "log"
    initial: float | None = None

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise TypeError(f"FitParameter name must be a str, got {self.name!r}")
        check_choice(f"FitParameter({self.name!r}).scale", self.scale, ("log", "linear"))
        lo, hi = float(self.lower), float(self.upper)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(
                f"FitParameter {self.name!r}: bounds must be finite with lower < upper, "
                f"got [{self.lower}, {self.upper}]"
            )
        if self.scale == "log" and lo <= 0:
            raise ValueError(
                f"FitParameter {self.name!r}: lower must be > 0 for scale='log', got {lo}; "
                "use scale='linear' for parameters that can be 0 or negative"
            )
        if self.initial is not None:
            check_in_range(f"FitParameter({self.name!r}).initial", self.initial, lo, hi)

    def _t(self, x):
        return np.log(x) if self.scale == "log" else np.asarray(x, dtype=float)

    @property
    def t_range(self) -> float:
        """Width of the transformed interval (d t / d z)."""
        return float(self._t(self.upper) - self._t(self.lower))

    def from_unit(self, z):
        """Parameter value for unit coordinate ``z``."""
        t = self._t(self.lower) + np.asarray(z, dtype=float) * self.t_range
        return np.exp(t) if self.scale == "log" else t

    def to_unit(self, x):
        """Unit coordinate of the parameter value ``x``."""
        return (self._t(x) - self._t(self.lower)) / self.t_range


@dataclass(frozen=True)
class Target:
    """One reported number to match.

    Parameters
    ----------
    name : str
        Output name of the model.
    value : float
        Reported value, in the model's units; ``!= 0`` (and > 0 for ``kind="log"``).
    weight : float
        Relative weight ``w`` >= 0 (0 keeps the target in the report but out of the fit).
    kind : {"log", "relative"}
        Residual form, see :mod:`ipmc.analysis.calibration`.
    """

    name: str
    value: float
    weight: float = 1.0
    kind: str = "log"

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise TypeError(f"Target name must be a str, got {self.name!r}")
        check_choice(f"Target({self.name!r}).kind", self.kind, ("log", "relative"))
        check_in_range(f"Target({self.name!r}).weight", self.weight, 0.0, np.inf)
        v = float(self.value)
        if not math.isfinite(v) or v == 0.0:
            raise ValueError(f"Target {self.name!r}: value must be finite and != 0, got {v}")
        if self.kind == "log" and v <= 0:
            raise ValueError(
                f"Target {self.name!r}: value must be > 0 for kind='log', got {v}; "
                "use kind='relative' for quantities that can be negative"
            )


def residuals(outputs: Mapping[str, np.ndarray], targets: Sequence[Target], penalty: float):
    """Weighted residual matrix ``(m, n_targets)`` and a mask of the penalised entries."""
    cols, pen = [], []
    for t in targets:
        if t.name not in outputs:
            raise ValueError(f"model has no output {t.name!r}; it has {sorted(outputs)!r}")
        m = np.atleast_1d(np.asarray(outputs[t.name], dtype=float))
        with np.errstate(invalid="ignore", divide="ignore"):
            if t.kind == "log":
                ok = np.isfinite(m) & (m > 0)
                r = np.log(np.where(ok, m, 1.0)) - math.log(t.value)
            else:
                ok = np.isfinite(m)
                r = (np.where(ok, m, 0.0) - t.value) / abs(t.value)
        cols.append(t.weight * np.where(ok, r, penalty))
        pen.append(~ok)
    return np.stack(cols, axis=-1), np.stack(pen, axis=-1)


class _LeastSquares:
    """Residuals and batched central-difference Jacobian in unit coordinates."""

    def __init__(self, model, parameters, targets, fixed, penalty, step):
        self.model, self.parameters, self.targets = model, parameters, targets
        self.fixed = {k: float(v) for k, v in (fixed or {}).items()}
        self.penalty, self.step = penalty, step
        self.n_calls = 0

    def params(self, z):
        z = np.atleast_2d(z)
        out = {p.name: p.from_unit(z[:, j]) for j, p in enumerate(self.parameters)}
        m = z.shape[0]
        out.update({k: np.full(m, v) for k, v in self.fixed.items()})
        return out

    def outputs(self, z):
        self.n_calls += 1
        return self.model(self.params(z))

    def fun(self, z):
        return residuals(self.outputs(z), self.targets, self.penalty)[0][0]

    def jac(self, z):
        p = z.size
        hi = np.clip(z + self.step, 0.0, 1.0)
        lo = np.clip(z - self.step, 0.0, 1.0)
        zs = np.repeat(z[None, :], 2 * p, axis=0)
        zs[np.arange(p), np.arange(p)] = hi
        zs[p + np.arange(p), np.arange(p)] = lo
        r = residuals(self.outputs(zs), self.targets, self.penalty)[0]
        return ((r[:p] - r[p:]) / (hi - lo)[:, None]).T


def covariance(jac_t: np.ndarray, resid: np.ndarray, n_active: int):
    """Standard errors of the transformed parameters, with the identifiability diagnosis.

    ``jac_t`` is the Jacobian of the active residuals with respect to the transformed
    parameters (``log x`` or ``x``). Returns ``(se, cov, rank, condition_number, dof, notes)``:
    ``se`` NaN when ``dof <= 0`` (``cov`` then None), ``inf`` for parameters in the null space
    of a rank-deficient Jacobian.
    """
    m, p = jac_t.shape
    dof = n_active - p
    _, sv, vt = np.linalg.svd(jac_t, full_matrices=False)
    tol = sv.max(initial=0.0) * max(m, p) * np.finfo(float).eps * 1e4
    rank = int(np.count_nonzero(sv > tol))
    cond = float(sv.max() / sv.min()) if sv.size and sv.min() > 0 else math.inf
    notes = []
    if dof <= 0:
        se = np.full(p, np.nan)
        notes.append(
            f"under-determined: {n_active} weighted targets for {p} parameters, no degrees of "
            "freedom to estimate the residual variance; standard errors are NaN"
        )
        return se, None, rank, cond, dof, notes
    s2 = float(resid @ resid) / dof
    inv = np.where(sv > tol, 1.0 / np.where(sv > tol, sv, 1.0) ** 2, 0.0)
    cov = (vt.T * inv) @ vt * s2
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    if rank < p:
        null = vt[rank:]
        bad = np.abs(null).max(axis=0) > 1e-6
        se = np.where(bad, np.inf, se)
        notes.append(
            f"rank-deficient Jacobian (rank {rank} < {p}): the targets do not determine "
            "every parameter; their standard errors are inf"
        )
    return se, cov, rank, cond, dof, notes


def _check_fit(model, parameters, targets, fixed, *, n_starts, seed, penalty, step, max_nfev):
    """Arguments of :func:`calibrate`, checked before any model call."""
    if not callable(model):
        raise TypeError(f"model must be callable, got {type(model).__name__}")
    for label, items, kind in (
        ("parameters", parameters, FitParameter),
        ("targets", targets, Target),
    ):
        if not items:
            raise ValueError(f"{label} must list at least one {kind.__name__}")
        wrong = [x for x in items if not isinstance(x, kind)]
        if wrong:
            raise TypeError(f"{label} must be {kind.__name__} objects, got {wrong[0]!r}")
        names = [x.name for x in items]
        if len(set(names)) != len(names):
            raise ValueError(f"{label[:-1]} names must be unique, got {names!r}")
    clash = [p.name for p in parameters if fixed and p.name in fixed]
    if clash:
        raise ValueError(f"parameters {clash!r} are both fitted and fixed")
    check_int_at_least("n_starts", n_starts, 1)
    check_int_at_least("seed", seed, 0)
    check_in_range("penalty", penalty, 0.0, np.inf)
    check_in_range("step", step, 1e-8, 0.1)
    check_int_at_least("max_nfev", max_nfev, 1)


def _multistart(prob: _LeastSquares, parameters, *, n_starts, seed, tol, max_nfev) -> list:
    """``least_squares`` (TRF, bounds [0, 1]) from the ``initial`` point and LHS starts."""
    p = len(parameters)
    starts = qmc.LatinHypercube(d=p, rng=np.random.default_rng(seed)).random(n_starts)
    if all(q.initial is not None for q in parameters):
        z0 = np.array([float(q.to_unit(q.initial)) for q in parameters])
        starts = np.vstack([z0, starts])
    return [
        optimize.least_squares(
            prob.fun,
            np.clip(z0, 0.0, 1.0),
            jac=prob.jac,
            bounds=(np.zeros(p), np.ones(p)),
            method="trf",
            ftol=tol,
            xtol=tol,
            gtol=tol,
            max_nfev=max_nfev,
            x_scale="jac",
        )
        for z0 in starts
    ]


def calibrate(
    model: Model,
    parameters: Sequence[FitParameter],
    targets: Sequence[Target],
    *,
    n_starts: int = 8,
    seed: int = 0,
    fixed: Mapping[str, float] | None = None,
    penalty: float = PENALTY,
    step: float = 1e-4,
    max_nfev: int = 200,
    tol: float = 1e-10,
) -> dict:
    """Fit ``parameters`` so that ``model`` reproduces ``targets`` (weighted least squares).

    Parameters
    ----------
    model : callable
        Vectorized over parameter sets, see :mod:`ipmc.analysis.calibration`.
    parameters : sequence of FitParameter
        The fitted parameters and their bounds.
    targets : sequence of Target
        Reported values, weights and residual kinds.
    n_starts : int
        Latin-hypercube starts (plus the ``initial`` point when every parameter has one).
    seed : int
        Seed of the starts.
    fixed : dict, optional
        Further model inputs held constant, ``{name: value}``.
    penalty : float
        Residual (before weighting) given to a failed or non-positive model output.
    step : float
        Central-difference step in the unit coordinate.
    max_nfev, tol
        ``least_squares`` budget and ``ftol = xtol = gtol``.

    Returns
    -------
    dict
        JSON-serializable: ``parameters`` (value, se, se_log, bounds, at_bound per name),
        ``targets`` (reported, model, ratio, residual, weight, kind, cost_share, penalised),
        ``pulls`` (per parameter and target: ``-r_i dr_i/dt_j``, the direction in which
        target ``i`` alone would move transformed parameter ``j``; >0 = up), ``cost``
        (``0.5 sum r^2``), ``rms_residual``, ``dof``, ``rank``, ``condition_number``,
        ``notes``, ``starts`` (cost and success of each start).
    """
    parameters, targets = list(parameters), list(targets)
    budget = {"n_starts": n_starts, "seed": seed, "max_nfev": max_nfev}
    _check_fit(model, parameters, targets, fixed, penalty=penalty, step=step, **budget)
    prob = _LeastSquares(model, parameters, targets, fixed, penalty, step)
    runs = _multistart(prob, parameters, tol=tol, **budget)
    best = min(runs, key=lambda s: s.cost)
    z = best.x
    out = prob.outputs(z)
    resid, penalised = (a[0] for a in residuals(out, targets, penalty))
    jac_t = prob.jac(z) / np.array([q.t_range for q in parameters])[None, :]
    active = np.array([t.weight > 0 for t in targets])
    se_t, _, rank, cond, dof, notes = covariance(jac_t[active], resid[active], int(active.sum()))
    total = float(resid @ resid)
    param_out = _parameter_report(parameters, z, se_t, notes)
    if penalised.any():
        notes.append("penalised targets at the optimum (model failed or non-positive there)")
    return {
        "parameters": param_out,
        "targets": _target_report(targets, out, resid, penalised, total),
        "pulls": {
            q.name: {t.name: float(-resid[i] * jac_t[i, j]) for i, t in enumerate(targets)}
            for j, q in enumerate(parameters)
        },
        "fixed": {k: float(v) for k, v in (fixed or {}).items()},
        "cost": 0.5 * total,
        "rms_residual": math.sqrt(total / len(targets)),
        "n_targets": int(active.sum()),
        "n_parameters": len(parameters),
        "dof": int(dof),
        "rank": rank,
        "condition_number": _num(cond),  # None: singular
        "success": bool(best.success),
        "message": str(best.message),
        "notes": notes,
        "starts": [{"cost": float(s.cost), "success": bool(s.success)} for s in runs],
        "n_model_calls": prob.n_calls,
        "definitions": dict(DEFINITIONS),
        "parameter_specs": [asdict(q) for q in parameters],
    }


def _parameter_report(parameters, z, se_t, notes: list) -> dict:
    """Per parameter: value, bounds, standard errors and their status; appends to ``notes``."""
    param_out = {}
    for j, q in enumerate(parameters):
        x = float(q.from_unit(z[j]))
        entry = {
            "value": x,
            "lower": float(q.lower),
            "upper": float(q.upper),
            "scale": q.scale,
            "at_bound": bool(z[j] < 1e-3 or z[j] > 1 - 1e-3),  # within 0.1 % of the range
        }
        if q.scale == "log":
            entry["se_log"] = _num(se_t[j])
            entry["se"] = _num(x * se_t[j])
        else:
            entry["se"] = _num(se_t[j])
        if not math.isfinite(se_t[j]):
            status = "not_identified" if se_t[j] == math.inf else "underdetermined"
        elif se_t[j] > (1.0 if q.scale == "log" else q.upper - q.lower):
            status = "poorly_determined"  # se_log > 1 (a factor e) or se > the bound range
        else:
            status = "ok"
        entry["se_status"] = status
        if q.initial is not None:
            entry["initial"] = float(q.initial)
        param_out[q.name] = entry
    poor = [k for k, e in param_out.items() if e["se_status"] == "poorly_determined"]
    if poor:
        notes.append(
            "poorly determined (se_log > 1, or se wider than the bounds): " + ", ".join(poor)
        )
    if any(e["at_bound"] for e in param_out.values()):
        notes.append(
            "parameters at a bound: "
            + ", ".join(k for k, e in param_out.items() if e["at_bound"])
            + " (their standard errors ignore the active bound)"
        )
    return param_out


def _target_report(targets, out, resid, penalised, total: float) -> dict:
    """Per target: reported and model values, ratio, residual, weight, kind, cost share."""
    report = {}
    for i, t in enumerate(targets):
        mv = float(np.atleast_1d(out[t.name])[0])
        report[t.name] = {
            "reported": float(t.value),
            "model": _num(mv),
            "ratio": _num(mv / t.value),
            "residual": float(resid[i]),
            "weight": float(t.weight),
            "kind": t.kind,
            "cost_share": float(resid[i] ** 2 / total) if total > 0 else 0.0,
            "penalised": bool(penalised[i]),
        }
    return report


def _num(x) -> float | None:
    """Strict-JSON float: NaN and inf become None (``se_status`` / ``notes`` say why)."""
    x = float(x)
    return x if math.isfinite(x) else None


def calibrate_joint(
    models: Mapping[str, Model],
    parameters: Sequence[FitParameter],
    targets: Mapping[str, Sequence[Target]],
    *,
    per_group: Sequence[str] = (),
    fixed: Mapping[str, float] | None = None,
    **kwargs,
) -> dict:
    """Fit one parameter set to several groups (species) at once.

    Every parameter is shared by all groups except those named in ``per_group``, which get one
    copy per group (named ``"{name}[{group}]"`` in the result). The combined model calls each
    group's model with its parameter values; targets are named ``"{group}/{target}"``.
    Remaining keyword arguments go to :func:`calibrate`. The result also has ``groups``,
    ``per_group`` and ``by_group``: ``{group: {target: entry}}``.
    """
    if not isinstance(models, Mapping) or not isinstance(targets, Mapping):
        raise TypeError("models and targets must be mappings from group names")
    groups = list(models)
    if sorted(groups) != sorted(targets):
        raise ValueError(
            f"models and targets must have the same groups, got {sorted(groups)!r} and "
            f"{sorted(targets)!r}"
        )
    names = [p.name for p in parameters]
    unknown = [n for n in per_group if n not in names]
    if unknown:
        raise ValueError(f"per_group names {unknown!r} are not parameters ({names!r})")
    plist: list[FitParameter] = []
    for p in parameters:
        if p.name in per_group:
            plist += [
                FitParameter(f"{p.name}[{g}]", p.lower, p.upper, p.scale, p.initial) for g in groups
            ]
        else:
            plist.append(p)
    tlist = [Target(f"{g}/{t.name}", t.value, t.weight, t.kind) for g in groups for t in targets[g]]

    def joint_model(params):
        out = {}
        for g in groups:
            local = {}
            for n in names:
                local[n] = params[f"{n}[{g}]"] if n in per_group else params[n]
            local.update({k: v for k, v in params.items() if k not in local and "[" not in k})
            for key, val in models[g](local).items():
                out[f"{g}/{key}"] = val
        return out

    result = calibrate(joint_model, plist, tlist, fixed=fixed, **kwargs)
    result["groups"] = groups
    result["per_group"] = list(per_group)
    result["by_group"] = {
        g: {k.split("/", 1)[1]: v for k, v in result["targets"].items() if k.startswith(f"{g}/")}
        for g in groups
    }
    return result
