"""Cross-checks of the config section ``fidelity`` that JSON schema cannot express (called by
:func:`ipmc.study.config.check_config`): UVLM time steps, Sobol design sizes, a flat plate, and
the UVLM-level Sobol job against the sensitivity stage's operating point."""

from __future__ import annotations

from collections.abc import Mapping

from ipmc.study.experiments import axis_values

__all__ = ["check_fidelity"]


def check_fidelity(config: Mapping, problems: list[str]) -> None:
    """The fidelity stage: UVLM time steps, Sobol sizes, and a flat plate (zero-lift angle 0)."""
    block = config.get("fidelity")
    if not isinstance(block, Mapping) or not block.get("enabled", True):
        return
    uvlm = block["uvlm"]
    steps = uvlm["steps_per_cycle"]
    if uvlm["time_extrapolation"] and (steps % 2 or steps < 16):
        problems.append(
            f"fidelity.uvlm.steps_per_cycle: {steps} - time_extrapolation runs a second time "
            "at half the steps; allowed: an even number >= 16, or time_extrapolation: false"
        )
    design = block["design"]
    if design["kind"] == "sobol":
        for key in ("n_train", "n_test"):
            n = design[key]
            if n & (n - 1):
                problems.append(
                    f"fidelity.design.{key}: {n} - design 'sobol' needs a power of two; "
                    "use kind 'lhs' or 'random' otherwise"
                )
    _check_fidelity_sobol(config, block, problems)
    _check_operating_points(config, block, problems)
    zero_lift = config["model"]["aero"]["zero_lift_angle"]
    if zero_lift != 0:
        problems.append(
            f"model.aero.zero_lift_angle: {zero_lift} - the fidelity stage's UVLM wing is a flat "
            "plate; allowed: 0 while fidelity.enabled is true"
        )


def _check_fidelity_sobol(config: Mapping, block: Mapping, problems: list[str]) -> None:
    """The UVLM-level Sobol job: its targets are fitted, and the sensitivity stage's operating
    point (same study) lies inside the fidelity box for every species of the stage."""
    sob = block.get("sobol") or {}
    if not sob.get("enabled", False):
        return
    extra = [t for t in sob["targets"] if t not in block["targets"]]
    if extra:
        problems.append(
            f"fidelity.sobol.targets: {extra} have no multi-fidelity surrogate; allowed: "
            f"targets of fidelity.targets {list(block['targets'])}"
        )
    sens = config.get("sensitivity")
    if not isinstance(sens, Mapping) or not sens.get("enabled", True):
        problems.append(
            "fidelity.sobol.enabled: true - the job analyses the sensitivity stage's operating "
            "points; allowed: false while sensitivity.enabled is false"
        )
        return
    if sens.get("study") != block.get("study"):
        problems.append(
            f"fidelity.sobol: sensitivity.study {sens.get('study')!r} differs from "
            f"fidelity.study {block.get('study')!r}; allowed: the same study (the indices "
            "sit beside each other), or fidelity.sobol.enabled: false"
        )
    op, inputs = sens["operating_point"], block["inputs"]
    species = block.get("species") or (config["studies"].get(block.get("study")) or {}).get(
        "species", []
    )
    values = {"voltage": [op["voltage"]]}
    values["speed"] = [op["speed"][sp] for sp in species if sp in op["speed"]]
    missing = [sp for sp in species if sp not in op["speed"]]
    if missing:
        problems.append(
            f"fidelity.sobol: no sensitivity.operating_point.speed for {', '.join(missing)}; "
            "allowed: a speed [m/s] for every fidelity species, or fidelity.sobol.enabled: false"
        )
    for name, vals in values.items():
        rng = inputs[name]
        bad = [v for v in vals if not rng["min"] <= v <= rng["max"]]
        if bad:
            problems.append(
                f"sensitivity.operating_point.{name}: {bad} outside fidelity.inputs.{name} "
                f"[{rng['min']}, {rng['max']}]; allowed: inside it while fidelity.sobol is "
                "enabled (widen the box, or fidelity.sobol.enabled: false)"
            )


def _check_operating_points(config: Mapping, block: Mapping, problems: list[str]) -> None:
    """The species' operating points: a pitch of their own, or a study with one pitch."""
    points = block.get("operating_points") or {}
    if not points.get("enabled", False) or points.get("pitch") is not None:
        return
    pitch = (config["studies"].get(block.get("study")) or {}).get("pitch")
    one = isinstance(pitch, Mapping) and axis_values(pitch).size == 1
    if not one:
        problems.append(
            f"fidelity.operating_points.pitch: null, but study {block.get('study')!r} has not "
            "one pitch; allowed: a pitch [deg] in [-45, 45], or a study with one pitch"
        )
