"""Compatibility: the public names of :mod:`ipmc.analysis.surrogate` (``load``, ``predict``,
...)."""

from ipmc.analysis.surrogate import (  # noqa: F401
    Prediction,
    Surrogate,
    audit,
    fit,
    load,
    predict,
    save,
)
