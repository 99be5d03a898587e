"""The study report: the study files read through their formats' names
(:mod:`~ipmc.report.reader`), the checked facts behind every conclusion
(:mod:`~ipmc.report.facts`; of a sensitivity file: :mod:`~ipmc.report.sensitivity_facts`), the
blocks and cells of a section (:mod:`~ipmc.report.blocks`), figures (the package
:mod:`~ipmc.report.figures`, matplotlib, one module per section), one module per section with
their registry (:mod:`ipmc.report.sections`) and the self-contained HTML file
(:func:`ipmc.report.build.build_report`, Jinja2 templates in ``templates/``).
"""

from __future__ import annotations

__all__ = ["build_report"]


def build_report(*args, **kwargs):
    """Lazy alias of :func:`ipmc.report.build.build_report` (keeps ``import ipmc`` light)."""
    from ipmc.report.build import build_report as _build

    return _build(*args, **kwargs)
