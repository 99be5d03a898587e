"""The sections of the study report, one module each, and their registry.

A section is a module with ``build(study, section)``: it fills ``section.blocks`` from the
loaded :class:`~ipmc.report.reader.Study` (or sets ``section.note`` when its inputs are
disabled or missing). :data:`SECTIONS` lists them in order; the titles are numbered from that
order. A new section joins with one line here::

    SectionSpec("fidelity", "Fidelity", fidelity.build),

(after ``from ipmc.report.sections import fidelity``). Its id is the HTML anchor.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ipmc.report.blocks import Note, Section
from ipmc.report.reader import Study
from ipmc.report.sections import (
    calibration,
    comparison,
    design,
    fidelity,
    provenance,
    reproduction,
    sensitivity,
    summary,
    surrogate,
    validity,
)

__all__ = ["SECTIONS", "SECTION_TITLES", "SectionSpec", "build_sections", "numbered_titles"]


@dataclass(frozen=True)
class SectionSpec:
    """One section: its id (HTML anchor), its title (unnumbered) and its builder."""

    id: str
    title: str
    build: Callable[[Study, Section], None]


SECTIONS: tuple[SectionSpec, ...] = (
    SectionSpec("summary", "Summary", summary.build),
    SectionSpec("reproduction", "Reproduction of the seed", reproduction.build),
    SectionSpec("comparison", "The three-species comparison extended", comparison.build),
    SectionSpec("design", "Beyond the three species", design.build),
    SectionSpec("sensitivity", "Sensitivity", sensitivity.build),
    SectionSpec("surrogate", "Surrogate audit", surrogate.build),
    SectionSpec("fidelity", "Fidelity", fidelity.build),
    SectionSpec("calibration", "Calibration", calibration.build),
    SectionSpec("validity", "Where each model holds", validity.build),
    SectionSpec("provenance", "Provenance", provenance.build),
)
"""The report's sections, in order."""


def numbered_titles(specs: Sequence[SectionSpec] = SECTIONS) -> dict[str, str]:
    """``{id: "1. Summary", ...}`` in the order of ``specs``."""
    return {s.id: f"{i}. {s.title}" for i, s in enumerate(specs, start=1)}


SECTION_TITLES = numbered_titles()
"""The numbered title of every section of :data:`SECTIONS`, by id."""


def build_sections(
    study: Study, *, strict: bool = False, specs: Sequence[SectionSpec] = SECTIONS
) -> list[Section]:
    """Every section of ``specs``; unless ``strict``, a failing section becomes a note naming
    the error. A section whose blocks are all notes becomes a section-level note."""
    titles = numbered_titles(specs)
    out = []
    for spec in specs:
        sec = Section(spec.id, titles[spec.id])
        try:
            spec.build(study, sec)
        except Exception as exc:
            if strict:
                raise
            sec = Section(
                spec.id,
                titles[spec.id],
                note=f"left out: this section failed ({type(exc).__name__}: {exc})",
            )
        if sec.blocks and all(isinstance(b, Note) for b in sec.blocks) and not sec.note:
            sec.note = " ".join(dict.fromkeys(b.text for b in sec.blocks))
            sec.blocks = []
        out.append(sec)
    return out
