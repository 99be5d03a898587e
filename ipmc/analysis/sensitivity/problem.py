"""Problems, the unit-cube to input mapping and the argument checks shared by the analyses.

A *problem* is a SALib problem dict ``{"names": [...], "bounds": [[low, high], ...]}``
(``num_vars`` optional). The samplers draw in the unit hypercube of the problem
(:func:`unit_problem`); :func:`to_inputs` maps those samples to the model's inputs, linearly
onto ``bounds`` or through a ``transform`` (e.g. the Monte-Carlo design's inverse CDFs,
:func:`ipmc.study.experiments.uncertain_inputs`), in which case ``bounds`` are not used.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from ipmc.physics.checks import check_choice, check_in_range, check_int_at_least

Model = Callable[[Mapping[str, np.ndarray]], Mapping[str, np.ndarray]]
"""``model(inputs) -> outputs``: input name -> ``(n, *grid_shape)`` array, target -> array
broadcastable to that shape; called with all samples (or ``chunk_size`` rows) at once."""

Transform = Callable[[np.ndarray], Mapping[str, np.ndarray]]
"""``transform(u) -> inputs``: unit-cube samples ``(n, D)`` to the model's input arrays."""

NONFINITE_POLICIES = ("nan", "drop_blocks")
"""Policies for non-finite model outputs (see :mod:`ipmc.analysis.sensitivity`)."""

TARGET_DIM = "target"
"""Dimension of the model outputs in every result Dataset (Sobol, Morris, maps, comparison)."""

INPUT_DIM = "input"
"""Dimension of the uncertain inputs in every result Dataset."""

__all__ = [
    "INPUT_DIM",
    "NONFINITE_POLICIES",
    "TARGET_DIM",
    "Model",
    "Transform",
    "check_problem",
    "make_problem",
    "to_inputs",
    "unit_problem",
]


def make_problem(bounds: Mapping[str, Sequence[float]]) -> dict:
    """Build a SALib problem dict from ``{name: (low, high)}`` (insertion order kept)."""
    if not isinstance(bounds, Mapping):
        raise TypeError(f"bounds must map input names to (low, high), got {type(bounds).__name__}")
    names = list(bounds)
    rows = [[float(bounds[n][0]), float(bounds[n][1])] for n in names]
    return check_problem({"num_vars": len(names), "names": names, "bounds": rows})


def check_problem(problem: Mapping) -> dict:
    """A validated copy of a SALib problem: ``num_vars``, ``names`` (str), ``bounds`` (lists).

    Raises TypeError for a non-mapping and ValueError for missing keys, no or repeated names,
    bounds of the wrong shape or not finite with ``low < high``, or an inconsistent ``num_vars``.
    """
    if not isinstance(problem, Mapping):
        raise TypeError(
            f"problem must be a dict with 'names' and 'bounds' (SALib format), got "
            f"{type(problem).__name__}"
        )
    if "names" not in problem or "bounds" not in problem:
        raise ValueError(
            f"problem must be a dict with 'names' and 'bounds' (SALib format), got {problem!r}"
        )
    names = [str(n) for n in problem["names"]]
    if len(names) == 0:
        raise ValueError("problem['names'] must list at least one input, got []")
    if len(set(names)) != len(names):
        raise ValueError(f"problem['names'] must be unique, got {names!r}")
    bounds = np.asarray(problem["bounds"], dtype=float)
    if bounds.shape != (len(names), 2):
        raise ValueError(
            f"problem['bounds'] must have shape ({len(names)}, 2) (one [low, high] per name), "
            f"got shape {bounds.shape}"
        )
    for name, (low, high) in zip(names, bounds, strict=True):
        if not (np.isfinite(low) and np.isfinite(high) and low < high):
            raise ValueError(
                f"bounds of input {name!r} must be finite with low < high, got [{low}, {high}]"
            )
    num_vars = problem.get("num_vars", len(names))
    if num_vars != len(names):
        raise ValueError(f"problem['num_vars'] = {num_vars!r} but {len(names)} names are given")
    return {"num_vars": len(names), "names": names, "bounds": bounds.tolist()}


def unit_problem(problem: Mapping) -> dict:
    """The same problem on the unit hypercube (what the samplers draw from)."""
    p = check_problem(problem)
    return {"num_vars": p["num_vars"], "names": p["names"], "bounds": [[0.0, 1.0]] * p["num_vars"]}


def to_inputs(
    u: np.ndarray, problem: Mapping, transform: Transform | None
) -> dict[str, np.ndarray]:
    """Map unit-cube samples ``u`` ``(n, D)`` to the model's input dict (name -> ``(n,)``).

    With ``transform``, ``transform(u)`` must return every name of the problem; otherwise each
    column is mapped linearly onto its ``[low, high]``.
    """
    if transform is not None:
        inputs = dict(transform(u))
        missing = [n for n in problem["names"] if n not in inputs]
        if missing:
            raise ValueError(f"transform did not return inputs {missing!r}")
        return {n: np.asarray(inputs[n], dtype=float) for n in problem["names"]}
    bounds = np.asarray(problem["bounds"])
    x = bounds[:, 0] + u * (bounds[:, 1] - bounds[:, 0])
    return {n: x[:, j] for j, n in enumerate(problem["names"])}


# --------------------------------------------------------------------------------------------
# argument checks shared by sobol, morris and the maps
# --------------------------------------------------------------------------------------------


check_integer = check_int_at_least
"""An integer >= ``minimum``: TypeError for a non-integer, ValueError below ``minimum``
(:func:`ipmc.physics.checks.check_int_at_least`)."""


def check_n_base(n_base) -> int:
    """``n_base``: a power of 2, >= 2 (the Sobol' sequence's balance)."""
    check_integer("n_base", n_base, 2)
    if n_base & (n_base - 1):
        raise ValueError(
            f"n_base must be a power of 2 (Sobol' sequence balance), got {n_base!r}; "
            f"allowed: 2, 4, 8, ..., e.g. {2 ** int(np.ceil(np.log2(n_base)))}"
        )
    return int(n_base)


def check_callable(name: str, value, *, optional: bool = False) -> None:
    """TypeError unless ``value`` is callable (or ``None`` when ``optional``)."""
    if value is None and optional:
        return
    if not callable(value):
        raise TypeError(f"{name} must be callable, got {type(value).__name__}")


def check_analysis(seed, n_bootstrap, conf_level, nonfinite) -> None:
    """Arguments shared by the Sobol, Morris and map analyses."""
    check_integer("seed", seed, 0)
    check_integer("n_bootstrap", n_bootstrap, 10)
    check_in_range("conf_level", conf_level, 0.5, 0.999)
    check_choice("nonfinite", nonfinite, NONFINITE_POLICIES)
