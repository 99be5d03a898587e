"""Calibration of uncertain parameters to reported numbers by weighted least squares.

Generic core (:func:`calibrate`, :func:`calibrate_joint`, :func:`consistency_verdict`) works on
a *vectorized model callable*: ``model(params) -> outputs`` where ``params`` maps every
parameter name to a float array of shape ``(m,)`` (m parameter sets evaluated at once) and
``outputs`` maps target names to arrays of shape ``(m,)``. The physics adapters at the end of
the module build such callables for the seed's reproduction targets (model.md sec. 5).

Parametrization
---------------
Each :class:`Parameter` is optimised in a unit coordinate ``z`` in [0, 1]:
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
from :data:`ipmc.analysis.reproduction.SEED_VALUES` (model.md sec. 5) and converted to SI: (a) per
species, (b) jointly for the three species with one parameter set. The model evaluation is
:func:`seed_model`, a vectorized re-implementation of the reproduction's procedure for the
optimizer (one broadcast ``performance`` call per batch of parameter sets, coarser sweeps
with parabolic peak refinement; tested against :func:`ipmc.analysis.reproduction.reproduce`). Signed
targets (thrust, net lift of a pair) use relative residuals, the rest log residuals. The
verdict (:func:`consistency_verdict`) gives the peak-frequency ratios at the joint optimum,
the targets that dominate the cost and, per parameter, which targets pull it up or down.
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

__all__ = [
    "COARSE_STEPS",
    "DEFAULT_PARAMETERS",
    "DEFAULT_WEIGHTS",
    "OPTIONAL_PARAMETERS",
    "SEED_TARGETS",
    "STRUCTURE_OUTPUTS",
    "STRUCTURE_TARGETS",
    "Parameter",
    "Target",
    "calibrate",
    "calibrate_joint",
    "consistency_verdict",
    "parameters_from_names",
    "seed_calibration",
    "seed_model",
    "seed_targets",
    "structure_model",
]

PENALTY = 10.0


@dataclass(frozen=True)
class Parameter:
    """One calibrated parameter.

    Parameters
    ----------
    name : str
        Name as the model expects it (e.g. ``"youngs_modulus"``).
    lower, upper : float
        Bounds [parameter units]; ``lower > 0`` for ``scale="log"``.
    scale : {"log", "linear"}
        Optimisation coordinate, see the module docstring.
    initial : float, optional
        A start value (e.g. the project default), used as an extra start.
    """

    name: str
    lower: float
    upper: float
    scale: str = "log"
    initial: float | None = None

    def __post_init__(self):
        check_choice(f"Parameter({self.name!r}).scale", self.scale, ("log", "linear"))
        lo, hi = float(self.lower), float(self.upper)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(
                f"Parameter {self.name!r}: bounds must be finite with lower < upper, "
                f"got [{self.lower}, {self.upper}]"
            )
        if self.scale == "log" and lo <= 0:
            raise ValueError(
                f"Parameter {self.name!r}: lower must be > 0 for scale='log', got {lo}; "
                "use scale='linear' for parameters that can be 0 or negative"
            )
        if self.initial is not None:
            check_in_range(f"Parameter({self.name!r}).initial", self.initial, lo, hi)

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
        Residual form, see the module docstring.
    """

    name: str
    value: float
    weight: float = 1.0
    kind: str = "log"

    def __post_init__(self):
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


def _residuals(outputs: Mapping[str, np.ndarray], targets: Sequence[Target], penalty: float):
    """Residual matrix (m, n_targets) and a mask of penalised entries."""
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


class _Problem:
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
        return _residuals(self.outputs(z), self.targets, self.penalty)[0][0]

    def jac(self, z):
        p = z.size
        hi = np.clip(z + self.step, 0.0, 1.0)
        lo = np.clip(z - self.step, 0.0, 1.0)
        zs = np.repeat(z[None, :], 2 * p, axis=0)
        zs[np.arange(p), np.arange(p)] = hi
        zs[p + np.arange(p), np.arange(p)] = lo
        r = _residuals(self.outputs(zs), self.targets, self.penalty)[0]
        return ((r[:p] - r[p:]) / (hi - lo)[:, None]).T


def _covariance(jac_t: np.ndarray, resid: np.ndarray, n_active: int):
    """Standard errors of the transformed parameters, with the identifiability diagnosis."""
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


def calibrate(
    model: Model,
    parameters: Sequence[Parameter],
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
        Vectorized over parameter sets, see the module docstring.
    parameters : sequence of Parameter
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
    parameters = list(parameters)
    targets = list(targets)
    if not parameters:
        raise ValueError("parameters must list at least one Parameter")
    if not targets:
        raise ValueError("targets must list at least one Target")
    for label, items in (("parameter", parameters), ("target", targets)):
        names = [x.name for x in items]
        if len(set(names)) != len(names):
            raise ValueError(f"{label} names must be unique, got {names!r}")
    clash = [p.name for p in parameters if fixed and p.name in fixed]
    if clash:
        raise ValueError(f"parameters {clash!r} are both fitted and fixed")
    check_int_at_least("n_starts", n_starts, 1)
    check_int_at_least("seed", seed, 0)
    check_in_range("penalty", penalty, 0.0, np.inf)
    check_in_range("step", step, 1e-8, 0.1)
    check_int_at_least("max_nfev", max_nfev, 1)

    prob = _Problem(model, parameters, targets, fixed, penalty, step)
    p = len(parameters)
    starts = qmc.LatinHypercube(d=p, seed=seed).random(n_starts)
    if all(q.initial is not None for q in parameters):
        z0 = np.array([float(q.to_unit(q.initial)) for q in parameters])
        starts = np.vstack([z0, starts])
    runs = []
    for z0 in starts:
        sol = optimize.least_squares(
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
        runs.append(sol)
    best = min(runs, key=lambda s: s.cost)
    z = best.x
    out = prob.outputs(z)
    resid, penalised = _residuals(out, targets, penalty)
    resid, penalised = resid[0], penalised[0]
    jac_z = prob.jac(z)
    ranges = np.array([q.t_range for q in parameters])
    jac_t = jac_z / ranges[None, :]
    active = np.array([t.weight > 0 for t in targets])
    se_t, _, rank, cond, dof, notes = _covariance(jac_t[active], resid[active], int(active.sum()))
    total = float(resid @ resid)

    param_out = {}
    for j, q in enumerate(parameters):
        x = float(q.from_unit(z[j]))
        at_bound = bool(z[j] < 1e-3 or z[j] > 1 - 1e-3)  # within 0.1 % of the range
        entry = {
            "value": x,
            "lower": float(q.lower),
            "upper": float(q.upper),
            "scale": q.scale,
            "at_bound": at_bound,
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
    target_out = {}
    for i, t in enumerate(targets):
        mv = float(np.atleast_1d(out[t.name])[0])
        target_out[t.name] = {
            "reported": float(t.value),
            "model": _num(mv),
            "ratio": _num(mv / t.value),
            "residual": float(resid[i]),
            "weight": float(t.weight),
            "kind": t.kind,
            "cost_share": float(resid[i] ** 2 / total) if total > 0 else 0.0,
            "penalised": bool(penalised[i]),
        }
    pulls = {
        q.name: {t.name: float(-resid[i] * jac_t[i, j]) for i, t in enumerate(targets)}
        for j, q in enumerate(parameters)
    }
    if penalised.any():
        notes.append("penalised targets at the optimum (model failed or non-positive there)")
    return {
        "parameters": param_out,
        "targets": target_out,
        "pulls": pulls,
        "fixed": {k: float(v) for k, v in (fixed or {}).items()},
        "cost": 0.5 * total,
        "rms_residual": math.sqrt(total / len(targets)),
        "n_targets": int(active.sum()),
        "n_parameters": p,
        "dof": int(dof),
        "rank": rank,
        "condition_number": _num(cond),  # None: singular
        "success": bool(best.success),
        "message": str(best.message),
        "notes": notes,
        "starts": [{"cost": float(s.cost), "success": bool(s.success)} for s in runs],
        "n_model_calls": prob.n_calls,
        "definitions": {
            "residual_log": "w (log model - log reported)",
            "residual_relative": "w (model - reported) / |reported|",
            "cost": "0.5 sum residual^2",
            "se": "sqrt(diag(s^2 (J^T J)^-1)), s^2 = sum r^2 / dof, J w.r.t. log x or x",
            "pull": "-r_i dr_i/dt_j: where target i alone would move parameter j (>0 up)",
        },
        "parameter_specs": [asdict(q) for q in parameters],
    }


def _num(x) -> float | None:
    """Strict-JSON float: NaN and inf become None (``se_status`` / ``notes`` say why)."""
    x = float(x)
    return x if math.isfinite(x) else None


def calibrate_joint(
    models: Mapping[str, Model],
    parameters: Sequence[Parameter],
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
    Remaining keyword arguments go to :func:`calibrate`. The result also has ``by_group``:
    ``{group: {target: entry}}``.
    """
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
    plist: list[Parameter] = []
    for p in parameters:
        if p.name in per_group:
            plist += [
                Parameter(f"{p.name}[{g}]", p.lower, p.upper, p.scale, p.initial) for g in groups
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


def consistency_verdict(
    joint: dict,
    per_group: Mapping[str, dict] | None = None,
    *,
    focus: str = "frequency",
    parameter: str = "youngs_modulus",
) -> dict:
    """Quantify how far a joint fit is from each group's own targets.

    Reports, for target ``focus`` of every group, the ratio model/reported at the joint
    optimum; the largest deviation (``max_abs_log_ratio`` and the factor it means); the
    targets that dominate the joint cost (largest ``cost_share``); for every parameter the
    targets pulling it up and down (signs of the pulls); and, when the per-group fits are
    given, each group's own best value of ``parameter`` beside the joint one.
    """
    by_group = joint.get("by_group")
    if not by_group:
        raise ValueError("joint must be a calibrate_joint result (no 'by_group')")
    ratios = {}
    for g, tg in by_group.items():
        if focus in tg:
            ratios[g] = tg[focus]["ratio"]
    logs = {g: abs(math.log(r)) for g, r in ratios.items() if r and r > 0}
    worst = max(logs, key=logs.get) if logs else None
    shares = sorted(
        ((k, v["cost_share"], v["residual"]) for k, v in joint["targets"].items()),
        key=lambda x: -x[1],
    )
    pulls = {}
    for pname, contrib in joint["pulls"].items():
        up = {k: v for k, v in contrib.items() if v > 0}
        down = {k: v for k, v in contrib.items() if v < 0}
        pulls[pname] = {
            "up": dict(sorted(up.items(), key=lambda x: -x[1])),
            "down": dict(sorted(down.items(), key=lambda x: x[1])),
        }
    verdict = {
        "focus": focus,
        f"{focus}_ratio_model_over_reported": ratios,
        "worst_group": worst,
        "max_abs_log_ratio": logs.get(worst, math.nan) if worst else math.nan,
        "max_factor_off": math.exp(logs[worst]) if worst else math.nan,
        "consistent_within_10pct": bool(logs) and all(v < math.log(1.1) for v in logs.values()),
        "dominant_targets": [
            {"target": k, "cost_share": s, "residual": r} for k, s, r in shares[:5]
        ],
        "pulls": pulls,
        "joint_cost": joint["cost"],
    }
    if per_group:
        own = {}
        for g, res in per_group.items():
            if parameter in res.get("parameters", {}):
                own[g] = res["parameters"][parameter]["value"]
        verdict[f"{parameter}_per_group"] = own
        if parameter in joint["parameters"]:
            verdict[f"{parameter}_joint"] = joint["parameters"][parameter]["value"]
        verdict["per_group_cost"] = {g: r["cost"] for g, r in per_group.items()}
        verdict["joint_cost_minus_sum_per_group"] = joint["cost"] - sum(
            r["cost"] for r in per_group.values()
        )
    lines = []
    if ratios:
        lines.append(
            f"At the joint optimum the {focus} ratios model/reported are "
            + ", ".join(f"{g}: {r:.3f}" for g, r in ratios.items())
            + f"; worst {worst} (off by a factor {verdict['max_factor_off']:.3f})."
        )
    if shares:
        k, s, r = shares[0]
        lines.append(
            f"Largest cost share: {k} ({100 * s:.0f} %, model {'above' if r > 0 else 'below'} "
            "the reported value)."
        )
    verdict["summary"] = " ".join(lines)
    return verdict


# --------------------------------------------------------------------------------------------
# physics adapters
# --------------------------------------------------------------------------------------------

STRUCTURE_OUTPUTS = ("frequency", "tip_deflection", "flapping_angle")


def structure_model(
    wing,
    material=None,
    *,
    voltage: float = 1.0,
    outputs: Sequence[str] = STRUCTURE_OUTPUTS,
    **options,
) -> Model:
    """The operating point (:func:`ipmc.physics.structure.operating_point`) as a calibration model.

    ``model(params)`` takes Wing/IPMC field arrays of shape ``(m,)`` (over ``wing`` and
    ``material``) and returns ``frequency`` [Hz], ``tip_deflection`` [m] and
    ``flapping_angle`` [rad] of the first-mode peak at ``voltage``, all m sets in one call.
    """
    from ipmc.physics.aero import AeroParams
    from ipmc.physics.material import IPMC
    from ipmc.physics.structure import operating_point
    from ipmc.study.adapters import build_physics

    material = IPMC() if material is None else material
    allowed = {"frequency", "tip_deflection", "flapping_angle", "tip_slope_angle"}
    bad = [o for o in outputs if o not in allowed]
    if bad:
        raise ValueError(f"outputs {bad!r} are not OperatingPoint fields {sorted(allowed)!r}")

    def model(params):
        w, m, aero_over, cond = build_physics(params, wing, material, AeroParams())
        if aero_over or cond:
            raise ValueError(
                f"structure_model takes Wing/IPMC fields only, got {sorted(aero_over | cond)!r}"
            )
        op = operating_point(w, m, voltage=voltage, **options)
        return {o: np.asarray(getattr(op, o)) for o in outputs}

    return model


# --------------------------------------------------------------------------------------------
# the seed's reproduction targets (model.md sec. 5), fast vectorized evaluation
# --------------------------------------------------------------------------------------------

SEED_TARGETS = {
    # name: (SeedValue.quantity, residual kind, factor seed unit -> SI)
    "wing_mass": ("wing mass", "log", 1e-6),
    "tip_deflection": ("peak tip deflection at 1 V", "log", 1e-3),
    "frequency": ("frequency of the peak", "log", 1.0),
    "flapping_angle": ("flapping angle at 1 V", "log", math.pi / 180.0),
    "pitch_of_max_lift": ("pitch of max lift at 3 m/s", "log", math.pi / 180.0),
    "max_lift": ("max lift vs speed at 6.5 deg", "log", None),  # gf -> N via ipmc.physics.units
    "speed_of_max_lift": ("speed of max lift", "log", 1.0),
    "thrust_at_max_lift": ("thrust at the max-lift speed", "relative", 1.0),
    "net_lift_pair": ("net lift of a pair", "relative", None),
}
"""Calibration target name -> (quantity in :data:`ipmc.analysis.reproduction.SEED_VALUES`, residual
kind, factor from the seed's unit to SI; None: gram-force). For ``aeshna_multicolor`` the net
lift is the seed's 5 V value ("net lift of a pair at 5 V")."""

STRUCTURE_TARGETS = ("wing_mass", "tip_deflection", "frequency", "flapping_angle")

DEFAULT_WEIGHTS = {name: (1.0 if name in STRUCTURE_TARGETS else 0.0) for name in SEED_TARGETS}
"""Default target weights: 1 for the structural targets, 0 (reported, not fitted) for the
targets of the seed's aerodynamic procedure. The fitted parameters act on the aerodynamics
only through frequency, amplitude and mass, and the aerodynamic targets carry the
aerodynamic model's own discrepancies (the lift still rises at the end of the speed sweep, the
thrust at 1 V is negative, ipmc.analysis.reproduction's notes): fitting them biases the material to
compensate for the strip theory. Pass weights (e.g. all 1) to include them."""

COARSE_STEPS = {"pitch_step_deg": 0.1, "speed_step": 0.1}
"""Sweep steps of the fast evaluation (the reproduction uses 0.05 deg and 0.05 m/s); peaks are
refined by a parabola through the three grid points around the discrete maximum."""


def seed_targets(species: str, weights: Mapping[str, float] | None = None) -> list[Target]:
    """The seed's reported numbers for ``species`` as :class:`Target` objects (SI units).

    Values come from :data:`ipmc.analysis.reproduction.SEED_VALUES` (not duplicated here);
    ``weights``
    maps target names of :data:`SEED_TARGETS` to weights, over :data:`DEFAULT_WEIGHTS`
    (weight 0 reports the target without fitting it).
    """
    from ipmc.physics import units
    from ipmc.seed import DRAGONFLIES, SEED_VALUES

    check_choice("species", species, set(DRAGONFLIES))
    weights = dict(weights or {})
    unknown = [k for k in weights if k not in SEED_TARGETS]
    if unknown:
        raise ValueError(f"weights name unknown targets {unknown!r}; allowed {list(SEED_TARGETS)}")
    out = []
    for name, (quantity, kind, factor) in SEED_TARGETS.items():
        q = quantity
        if name == "net_lift_pair" and species == "aeshna_multicolor":
            q = "net lift of a pair at 5 V"
        rows = [v for v in SEED_VALUES if v.quantity == q and v.species == species]
        if not rows:
            continue
        value = rows[0].value
        si = float(units.gram_force_to_newton(value)) if factor is None else value * factor
        out.append(Target(name, si, float(weights.get(name, DEFAULT_WEIGHTS[name])), kind))
    return out


def _refined_peak(x: np.ndarray, y: np.ndarray, *others: np.ndarray):
    """Maximum of ``y`` along the last axis on grid ``x`` with parabolic refinement.

    Returns ``(x_peak, y_peak, at_edge, *others_at_peak)``: at an interior discrete maximum a
    parabola through its two neighbours gives the location and the value (other curves are
    interpolated quadratically at that location); at an edge the edge point is returned.
    """
    k = np.argmax(y, axis=-1)
    n = y.shape[-1]
    edge = (k == 0) | (k == n - 1)
    kc = np.clip(k, 1, n - 2)

    def at(arr, off):
        return np.take_along_axis(arr, (kc + off)[..., None], axis=-1)[..., 0]

    y0, y1, y2 = at(y, -1), at(y, 0), at(y, 1)
    h = x[1] - x[0]
    curv = y0 - 2.0 * y1 + y2
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(curv < 0, 0.5 * (y0 - y2) / curv, 0.0)
    s = np.clip(s, -1.0, 1.0)
    # Lagrange weights of the three points at offset s (in grid steps) from the centre
    w0, w1, w2 = 0.5 * s * (s - 1.0), 1.0 - s * s, 0.5 * s * (s + 1.0)
    xk = x[kc] + s * h
    y_pk = w0 * y0 + w1 * y1 + w2 * y2
    x_edge = x[k]
    y_edge = np.take_along_axis(y, k[..., None], axis=-1)[..., 0]
    res = [np.where(edge, x_edge, xk), np.where(edge, y_edge, y_pk), edge]
    for o in others:
        o_pk = w0 * at(o, -1) + w1 * at(o, 0) + w2 * at(o, 1)
        o_edge = np.take_along_axis(o, k[..., None], axis=-1)[..., 0]
        res.append(np.where(edge, o_edge, o_pk))
    return tuple(res)


def seed_model(
    species: str,
    material=None,
    aero=None,
    *,
    method: str = "section75",
    n_phase: int = 180,
    sweeps=None,
) -> Model:
    """The seed's procedure (:mod:`ipmc.analysis.reproduction`) as a vectorized calibration model.

    Same quantities and sweep ranges as :func:`ipmc.analysis.reproduction.reproduce` (pitch sweep at
    3 m/s and 1 V for the pitch of maximum lift; speed sweep at 6.5 deg and 1 V for the maximum
    lift, its speed and the thrust there; the net lift of a pair at the maximum-lift speed of
    its voltage, 5 V for Aeshna), but written for an optimizer: all ``m`` parameter sets and
    every sweep point in ONE broadcast :func:`ipmc.physics.wing.performance` call, on coarser sweeps
    (:data:`COARSE_STEPS`) with parabolic peak refinement, which makes the peak quantities
    continuous in the parameters (the reproduction's fine-grid argmax is a staircase that a
    gradient-based fit cannot use). A maximum on the edge of a sweep is returned as that edge.
    Aero parameters (``suction_efficiency``, ``zero_lift_angle``, ...) vary per set like the
    material (array fields of :class:`ipmc.physics.aero.AeroParams`, one value per set).

    Outputs (SI): ``wing_mass`` [kg], ``tip_deflection`` [m], ``frequency`` [Hz],
    ``flapping_angle`` [rad], ``pitch_of_max_lift`` [rad], ``max_lift`` [N],
    ``speed_of_max_lift`` [m/s], ``thrust_at_max_lift`` [N], ``net_lift_pair`` [N], and the
    diagnostics ``pitch_at_edge``, ``speed_at_edge`` (1.0 where the maximum is on the edge).
    """
    import dataclasses

    from ipmc.physics import units
    from ipmc.physics.aero import AeroParams
    from ipmc.physics.material import IPMC
    from ipmc.physics.structure import wing_mass
    from ipmc.physics.wing import performance
    from ipmc.seed import DRAGONFLIES, SPECIES, SweepSettings
    from ipmc.study.adapters import build_physics

    check_choice("species", species, set(DRAGONFLIES))
    material = IPMC() if material is None else material
    aero = AeroParams() if aero is None else aero
    sweeps = dataclasses.replace(SweepSettings(), **COARSE_STEPS) if sweeps is None else sweeps
    wing = SPECIES[species]
    pitch_deg = sweeps.pitch_values()
    speed = sweeps.speed_values()
    v_net = sweeps.high_voltage if species == "aeshna_multicolor" else 1.0
    n_p, n_s = pitch_deg.size, speed.size
    volts = [1.0] if v_net == 1.0 else [1.0, v_net]
    case_pitch = np.r_[units.deg_to_rad(pitch_deg), np.full(n_s * len(volts), 0.0)]
    case_pitch[n_p:] = units.deg_to_rad(sweeps.speed_sweep_pitch_deg)
    case_speed = np.r_[np.full(n_p, sweeps.pitch_sweep_speed), np.tile(speed, len(volts))]
    case_volt = np.r_[np.ones(n_p), np.repeat(volts, n_s)]

    def run(w, m, a, shape):
        w2 = dataclasses.replace(
            w, **{f: np.reshape(np.broadcast_to(getattr(w, f), shape), (-1, 1)) for f in _W}
        )
        m2 = dataclasses.replace(
            m, **{f: np.reshape(np.broadcast_to(getattr(m, f), shape), (-1, 1)) for f in _M}
        )
        return performance(
            w2,
            m2,
            pitch=case_pitch[None, :],
            speed=case_speed[None, :],
            voltage=case_volt[None, :],
            method=method,
            aero=a,
            n_phase=n_phase,
        ), np.broadcast_to(wing_mass(w2, m2)[:, 0], (int(np.prod(shape)),))

    def model(params):
        w, m, aero_over, cond = build_physics(params, wing, material, aero)
        if cond:
            raise ValueError(f"seed_model fixes the operating conditions, got {sorted(cond)!r}")
        shape = np.broadcast_shapes(w.shape, m.shape, *(v.shape for v in aero_over.values()))
        a = dataclasses.replace(
            aero,
            **{k: np.reshape(np.broadcast_to(v, shape), (-1, 1)) for k, v in aero_over.items()},
        )
        p, mass = run(w, m, a, shape)
        perf = {f: getattr(p, f) for f in _PERF}
        lift, thrust, net = perf["lift"], perf["thrust"], perf["net_lift_pair"]
        pitch_pk, _, pitch_edge = _refined_peak(units.deg_to_rad(pitch_deg), lift[:, :n_p])
        sl1 = slice(n_p, n_p + n_s)
        speed_pk, lift_pk, speed_edge, thrust_pk = _refined_peak(
            speed, lift[:, sl1], thrust[:, sl1]
        )
        sln = slice(n_p + (len(volts) - 1) * n_s, n_p + len(volts) * n_s)
        *_, net_pk = _refined_peak(speed, lift[:, sln], net[:, sln])
        return {
            "wing_mass": mass,
            "tip_deflection": perf["tip_deflection"][:, 0],
            "frequency": perf["frequency"][:, 0],
            "flapping_angle": perf["flapping_angle"][:, 0],
            "pitch_of_max_lift": pitch_pk,
            "max_lift": lift_pk,
            "speed_of_max_lift": speed_pk,
            "thrust_at_max_lift": thrust_pk,
            "net_lift_pair": net_pk,
            "pitch_at_edge": pitch_edge.astype(float),
            "speed_at_edge": speed_edge.astype(float),
        }

    return model


_PERF = ("frequency", "tip_deflection", "flapping_angle", "lift", "thrust", "net_lift_pair")
_W = ("length", "width", "thickness", "clamp_length")
_M = ("density", "youngs_modulus", "loss_factor", "strain_scale", "permittivity")


DEFAULT_PARAMETERS = (
    Parameter("youngs_modulus", 1e8, 5e9, "log", 4.546e8),
    Parameter("loss_factor", 5e-3, 0.5, "log", 0.045),
    Parameter("strain_scale", 1e-7, 1e-3, "log", 1e-5),
    Parameter("clamp_length", 0.0, 5e-3, "linear", 0.0),
)
"""The fitted parameters by default: Young's modulus [Pa], loss factor [-], strain scale [-]
(log scale) and clamp length [m] (linear: its default is 0)."""

OPTIONAL_PARAMETERS = (
    Parameter("suction_efficiency", 0.1, 1.0, "log", 0.98),
    Parameter("zero_lift_angle", -math.radians(5.0), math.radians(5.0), "linear", 0.0),
)
"""Aerodynamic parameters that may be added (suction efficiency [-], zero-lift angle [rad])."""


def seed_calibration(
    species: Sequence[str] | None = None,
    parameters: Sequence[Parameter] = DEFAULT_PARAMETERS,
    *,
    weights: Mapping[str, float] | None = None,
    per_group: Sequence[str] = (),
    n_starts: int = 8,
    seed: int = 0,
    method: str = "section75",
    n_phase: int = 180,
    max_nfev: int = 200,
    material=None,
    aero=None,
) -> dict:
    """Calibrate to the seed's numbers, per species and jointly, with the consistency verdict.

    ``parameters`` are fitted (see :data:`DEFAULT_PARAMETERS`, :data:`OPTIONAL_PARAMETERS`)
    about the nominal ``material`` and ``aero`` (defaults: the package defaults); ``weights``
    per target name (:data:`SEED_TARGETS`, over :data:`DEFAULT_WEIGHTS`); in the joint fit
    every parameter is shared by the species ("one material", one clamp fixture) except those
    in ``per_group``. Returns ``{"per_species": {species: result}, "joint": result}`` with the
    joint result carrying ``verdict`` (:func:`consistency_verdict` on the peak frequency and
    on Young's modulus). JSON-serializable.
    """
    from ipmc.seed import DRAGONFLIES

    names = list(DRAGONFLIES if species is None else species)
    for s in names:
        check_choice("species", s, set(DRAGONFLIES))
    models = {s: seed_model(s, material, aero, method=method, n_phase=n_phase) for s in names}
    targets = {s: seed_targets(s, weights) for s in names}
    opts = {"n_starts": n_starts, "seed": seed, "max_nfev": max_nfev}
    per_species = {s: calibrate(models[s], parameters, targets[s], **opts) for s in names}
    joint = calibrate_joint(models, parameters, targets, per_group=per_group, **opts)
    joint["verdict"] = consistency_verdict(joint, per_species, focus="frequency")
    setup = {
        "species": names,
        "weights": {t.name: t.weight for t in targets[names[0]]},
        "method": method,
        "n_phase": n_phase,
        "sweep_steps": dict(COARSE_STEPS),
        "evaluation": "ipmc.analysis.calibration.seed_model (one broadcast performance call per "
        "set batch; coarse sweeps with parabolic peak refinement)",
    }
    for s, res in per_species.items():
        res["setup"] = setup
        res["diagnostics"] = _edge_diagnostics(models[s], res["parameters"], s, per_group=())
    joint["setup"] = setup
    joint["diagnostics"] = {
        s: _edge_diagnostics(models[s], joint["parameters"], s, per_group=per_group) for s in names
    }
    return {"per_species": per_species, "joint": joint}


def _edge_diagnostics(model, fitted, group, *, per_group) -> dict:
    """Whether the seed-procedure maxima sit on a sweep edge at the fitted parameters."""
    params = {}
    for name, entry in fitted.items():
        base = name.split("[", 1)[0]
        if "[" in name and not name.endswith(f"[{group}]"):
            continue
        if base in per_group or "[" not in name:
            params[base] = np.array([entry["value"]])
    out = model(params)
    return {
        "pitch_of_max_lift_at_sweep_edge": bool(out["pitch_at_edge"][0]),
        "speed_of_max_lift_at_sweep_edge": bool(out["speed_at_edge"][0]),
    }


def parameters_from_names(names: Sequence[str], bounds: Mapping | None = None) -> list[Parameter]:
    """Calibration parameters by name (:data:`DEFAULT_PARAMETERS` + :data:`OPTIONAL_PARAMETERS`),
    with optional ``bounds`` overrides ``{name: [lower, upper]}`` in SI units (radians for the
    zero-lift angle)."""
    known = {p.name: p for p in (*DEFAULT_PARAMETERS, *OPTIONAL_PARAMETERS)}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ValueError(f"unknown calibration parameters {unknown!r}; allowed {list(known)!r}")
    bounds = dict(bounds or {})
    extra = [n for n in bounds if n not in names]
    if extra:
        raise ValueError(f"bounds given for parameters that are not fitted: {extra!r}")
    out = []
    for n in names:
        p = known[n]
        if n in bounds:
            lo, hi = (float(v) for v in bounds[n])
            initial = p.initial if p.initial is not None and lo <= p.initial <= hi else None
            p = Parameter(n, lo, hi, p.scale, initial)
        out.append(p)
    return out
