"""The files of the surrogate stage (``results/surrogates/{species}/``): the names their writer
(:mod:`ipmc.stages.surrogate`) and their reader (:mod:`ipmc.report`) share beside those of the
stored GP itself (:mod:`ipmc.analysis.surrogate`: ``FORMAT``, ``AUDIT_KEY``, ``META_KEY``,
...)."""

from __future__ import annotations

__all__ = ["TEST_PREDICTIONS_KEY"]

TEST_PREDICTIONS_KEY = "test"
"""Key of the held-out predictions (``y``, ``mean``, ``std``, ``lower90``, ``upper90``) that
:func:`ipmc.stages.surrogate.fit_target` adds to the audit."""
