"""Compatibility: the public names of :mod:`ipmc.study.cube` (``ipmc.cube.sweep`` and friends)."""

from ipmc.study.cube import (  # noqa: F401
    FREQUENCY_OUTPUTS,
    PERFORMANCE_OUTPUTS,
    REASONS,
    evaluate_points,
    sweep,
)
