"""Batched evaluation of a model callable on all samples (``chunk_size`` rows per call)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ipmc.analysis.sensitivity.problem import Model, check_callable, check_integer

__all__ = ["evaluate"]


def evaluate(
    model: Model,
    inputs: Mapping[str, np.ndarray],
    *,
    targets: Sequence[str] | None = None,
    chunk_size: int | None = None,
    extra: Mapping[str, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """Evaluate ``model`` on all rows of ``inputs``, ``chunk_size`` rows per call.

    ``extra`` holds arrays that are passed unchanged to every call (the grid coordinates of
    :func:`ipmc.analysis.sensitivity.sensitivity_map`, already shaped to broadcast against the
    inputs). Returns float arrays of shape ``(n, *broadcast_shape)`` for ``targets`` (default:
    every output, in the model's order).
    """
    check_callable("model", model)
    if not isinstance(inputs, Mapping):
        raise TypeError(f"inputs must map input names to arrays, got {type(inputs).__name__}")
    if not inputs:
        raise ValueError("inputs must name at least one input, got {}")
    names = list(inputs)
    n = int(np.shape(inputs[names[0]])[0])
    step = n if chunk_size is None else check_integer("chunk_size", chunk_size, 1)
    pieces: dict[str, list[np.ndarray]] = {}
    for start in range(0, n, step):
        sl = slice(start, min(start + step, n))
        call = {k: np.asarray(v)[sl] for k, v in inputs.items()}
        if extra:
            call.update(extra)
        shape = np.broadcast_shapes(*(np.shape(v) for v in call.values()))
        out = model(call)
        keys = list(out) if targets is None else list(targets)
        for key in keys:
            if key not in out:
                raise ValueError(f"model output has no target {key!r}; it has {sorted(out)!r}")
            pieces.setdefault(key, []).append(
                np.broadcast_to(np.asarray(out[key], dtype=float), shape)
            )
    return {k: np.concatenate(v, axis=0) for k, v in pieces.items()}
