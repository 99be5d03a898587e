"""The files of the reproduction stage (``results/reproduction/``): the names their writer
(:mod:`ipmc.stages.reproduction`) and their reader (:mod:`ipmc.report`) share."""

from __future__ import annotations

__all__ = [
    "COMPARISON_ROWS",
    "EIGENVALUE",
    "MODE",
    "MODE_SHAPE",
    "NATURAL_FREQUENCY",
    "SPAN_FRACTION",
]

COMPARISON_ROWS = "rows"
"""Key of the rows of :func:`ipmc.analysis.reproduction.reproduce` in the comparison JSON."""

MODE_SHAPE = "mode_shape"
"""Variable ``(species, mode, span_fraction)`` of ``mode_shapes.nc``: unit tip deflection."""

NATURAL_FREQUENCY = "natural_frequency"
"""Variable ``(species, mode)`` of ``mode_shapes.nc`` [Hz]."""

EIGENVALUE = "eigenvalue"
"""Variable ``(mode,)`` of ``mode_shapes.nc``: ``lambda_n`` of ``cos cosh = -1`` [1]."""

MODE = "mode"
"""Dimension of ``mode_shapes.nc``: mode number n = 1, 2, ..."""

SPAN_FRACTION = "span_fraction"
"""Dimension of ``mode_shapes.nc``: position along the free length x / L_f."""
