"""Picked designs of a front, with honest flags; other designs (the species) read against it.

Picks, among the front designs that satisfy every constraint of their front (a design outside
the model's validity is never picked):

- ``most_net_lift``: the largest net lift of the pair;
- ``least_power``: the smallest aerodynamic input power of the pair;
- ``best_lift_per_power``: the largest ``net_lift_pair / power_pair`` among ``power_pair > 0``;
- ``lowest_voltage``: the smallest drive voltage (ties: more net lift);
- ``most_robust``: the largest lower bound of ``P(net lift > 0 and thrust >= 0)`` under
  uncertainty (:mod:`ipmc.analysis.design_search.robust`; ties: larger estimate, then more
  net lift); only when robustness statistics are given.

Flags of every picked (or compared) design:

- ``at_bound`` (pick, variable): -1 / +1 where the variable lies within ``tol`` (default 1e-3,
  0.1 % of its range [choice]: above the last local-sampling radius of the polishing, ~1e-4,
  far below any design difference that matters) of its lower / upper bound: the optimum may lie
  beyond the box; ``physical_limit`` marks a bound that is also the end of the variable's
  physical domain (a clamp length of 0), where nothing lies beyond;
- ``outside_validity``: flapping angle above the model-validity limit;
- ``negative_power``: ``power_pair < 0``, explained in :data:`NEGATIVE_POWER`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from ipmc.analysis.design_search.front import (
    DEFAULT_OBJECTIVES,
    Constraints,
    front_gap,
    objective_matrix,
)
from ipmc.analysis.design_search.space import OUTPUTS, VARIABLES, DesignSpace, evaluate
from ipmc.physics import checks as _checks
from ipmc.physics.units import rad_to_deg
from ipmc.study.formats.design_search import PICKS

__all__ = ["BOUND_TOL", "NEGATIVE_POWER", "PICKS", "bound_flags", "compare_points", "pick_designs"]

BOUND_TOL = 1e-3
"""Distance to a bound, in the unit box, within which a variable is flagged at it."""

NEGATIVE_POWER = (
    "negative input power: the flow does work on the wing (it extracts energy from the "
    "oncoming air like a wind-milling or towed plate); in this model it occurs only with "
    "thrust < 0, i.e. for towed or gliding wings, never for a self-propelled one"
)
"""The explanation the report gives next to a design with ``power_pair < 0``."""


def bound_flags(space: DesignSpace, u, tol: float = BOUND_TOL) -> tuple[np.ndarray, np.ndarray]:
    """``at_bound`` (k, d) int8 (-1 lower, +1 upper, 0 inside) and ``physical_limit`` (k, d)
    int8 (1 where that bound is also the physical domain's end) of unit-box points ``u``."""
    u = np.atleast_2d(np.asarray(u, dtype=float))
    tol = float(_checks.check_in_range("tol", tol, 0.0, 0.5))
    at = np.where(u <= tol, -1, np.where(u >= 1.0 - tol, 1, 0)).astype(np.int8)
    # the only variable whose box bound can be a physical end is the clamp length at 0
    physical_lower = np.array(
        [n == "clamp_length" and lo == 0.0 for n, lo in zip(space.names, space.lower, strict=True)]
    )
    physical = ((at == -1) & physical_lower[None, :]).astype(np.int8)
    return at, physical


def _describe_bounds(names, at_row, physical_row) -> str:
    parts = [
        f"{n} at {'lower' if a < 0 else 'upper'} bound" + (" (physical limit)" if p else "")
        for n, a, p in zip(names, at_row, physical_row, strict=True)
        if a
    ]
    return "; ".join(parts) if parts else "none"


def _pick_index(front: xr.Dataset, robust: xr.Dataset | None) -> dict[str, int]:
    """Index along ``design`` of every pick (-1 where nothing qualifies)."""
    eligible = (front["lifts"].values == 1) & (front["valid"].values == 1)
    if front.attrs.get("front") == "self_propelled":
        eligible &= front["self_propelled"].values == 1
    lift = front["net_lift_pair"].values
    power = front["power_pair"].values

    def best(score, *tiebreak):
        keys = [k for k in (*tiebreak[::-1], score)]
        candidates = np.flatnonzero(eligible & np.isfinite(score))
        if not candidates.size:
            return -1
        order = np.lexsort(tuple(-np.asarray(k)[candidates] for k in keys))
        return int(candidates[order[0]])

    with np.errstate(divide="ignore", invalid="ignore"):
        per_power = np.where(power > 0, lift / power, np.nan)
    index = {
        "most_net_lift": best(lift),
        "least_power": best(-power),
        "best_lift_per_power": best(per_power),
        "lowest_voltage": best(-front["voltage"].values, lift),
    }
    if robust is not None:
        index["most_robust"] = best(
            robust["p_success_lower"].values, robust["p_success"].values, lift
        )
    return index


def pick_designs(
    space: DesignSpace,
    front: xr.Dataset,
    robust: xr.Dataset | None = None,
    *,
    tol: float = BOUND_TOL,
) -> xr.Dataset:
    """The picked designs of a front Dataset
    (:func:`~ipmc.analysis.design_search.search.front_dataset`) along ``pick``.

    Every variable of ``front`` (and of ``robust``, the same designs' robustness statistics)
    at the picked design, plus ``design`` (its index on the front), ``at_bound``,
    ``physical_limit`` (pick, variable), ``outside_validity``, ``negative_power`` and the text
    ``bound_summary``. A pick that nothing qualifies for is left out.
    """
    if robust is not None and robust.sizes.get("design") != front.sizes["design"]:
        raise ValueError("robust must hold the statistics of the front's designs (same length)")
    index = {k: v for k, v in _pick_index(front, robust).items() if v >= 0}
    names = [p for p in PICKS if p in index]
    rows = np.array([index[p] for p in names], dtype=int)
    source = front.merge(robust) if robust is not None else front
    picked = source.isel(design=rows).rename({"design": "pick"})
    picked = picked.assign_coords(pick=("pick", np.array(names, dtype=str)))
    picked["design"] = (
        "pick",
        rows,
        {"units": "1", "long_name": "index of the design on the front"},
    )
    at, physical = bound_flags(space, picked["u"].values, tol)
    picked["at_bound"] = (
        ("pick", "variable"),
        at,
        {
            "units": "1",
            "flag_values": np.array([-1, 0, 1], dtype=np.int8),
            "flag_meanings": "lower_bound inside upper_bound",
            "long_name": f"variable within {tol:g} of the box's range from a bound",
        },
    )
    picked["physical_limit"] = (
        ("pick", "variable"),
        physical,
        {"units": "1", "long_name": "that bound is the physical limit"},
    )
    picked["bound_summary"] = (
        "pick",
        np.array([_describe_bounds(space.names, a, p) for a, p in zip(at, physical, strict=True)]),
    )
    picked["outside_validity"] = (
        "pick",
        (picked["valid"].values == 0).astype(np.int8),
        {"units": "1", "long_name": "flapping angle above the limit"},
    )
    picked["negative_power"] = (
        "pick",
        (picked["power_pair"].values < 0).astype(np.int8),
        {"units": "1", "long_name": "power_pair < 0", "comment": NEGATIVE_POWER},
    )
    picked.attrs.update(front.attrs)
    picked.attrs["bound_tol"] = tol
    return picked


def compare_points(
    space: DesignSpace,
    designs: Mapping[str, Mapping[str, float]],
    front: xr.Dataset,
    *,
    constraints: Constraints,
) -> xr.Dataset:
    """Other designs (e.g. the seed's species at their operating points) against a front.

    ``designs`` maps a label to physical values [SI, rad] of every design variable. Returns,
    along ``point``, the variables (degrees for angles), every output, the constraint flags,
    ``in_box`` (1 when every variable lies inside the space's bounds), ``front_net_lift_at_power``
    (the front's largest net lift at no more power) and ``front_power_at_net_lift`` (its least
    power for at least the net lift), NaN where no front design qualifies.
    """
    labels = list(designs)
    values = {
        n: np.array([float(designs[k].get(n, space.fixed.get(n, np.nan))) for k in labels])
        for n in VARIABLES
    }
    outputs = evaluate(space, values)
    flags = constraints.check(outputs)
    edges = space.bounds_at_edges()
    data = {}
    for n, info in VARIABLES.items():
        v = rad_to_deg(values[n]) if info.units == "rad" else values[n]
        data[n] = ("point", v, {"units": info.edge_units, "long_name": info.long_name})
    in_box = np.all(
        [(data[n][1] >= edges[n][0]) & (data[n][1] <= edges[n][1]) for n in VARIABLES], axis=0
    )
    for n, (units, long_name) in OUTPUTS.items():
        v = rad_to_deg(outputs[n]) if units == "rad" else outputs[n]
        data[n] = (
            "point",
            v,
            {"units": "degree" if units == "rad" else units, "long_name": long_name},
        )
    for flag in ("self_propelled", "lifts", "valid"):
        data[flag] = ("point", flags[flag].astype(np.int8), {"units": "1"})
    data["in_box"] = (
        "point",
        in_box.astype(np.int8),
        {"units": "1", "long_name": "every variable inside the design space's bounds"},
    )
    front_F = objective_matrix(
        {k: front[k].values for k in ("net_lift_pair", "power_pair")}, DEFAULT_OBJECTIVES
    )
    f1, f2 = front_gap(front_F, objective_matrix(outputs, DEFAULT_OBJECTIVES))
    data["front_net_lift_at_power"] = (
        "point",
        -f1,
        {"units": "N", "long_name": "largest net lift of a front design with no more power"},
    )
    data["front_power_at_net_lift"] = (
        "point",
        f2,
        {"units": "W", "long_name": "least power of a front design with at least the net lift"},
    )
    return xr.Dataset(data, coords={"point": ("point", np.array(labels, dtype=str))})
