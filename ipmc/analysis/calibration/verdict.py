"""The consistency verdict of a joint calibration against the per-group fits."""

from __future__ import annotations

import math
from collections.abc import Mapping

__all__ = ["consistency_verdict"]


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
    if not isinstance(joint, Mapping):
        raise TypeError(f"joint must be a calibrate_joint result dict, got {type(joint).__name__}")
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
    verdict["summary"] = _summary(verdict, ratios, shares, focus, worst)
    return verdict


def _summary(verdict: dict, ratios: dict, shares: list, focus: str, worst) -> str:
    """One or two sentences: the focus ratios and the largest cost share."""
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
    return " ".join(lines)
