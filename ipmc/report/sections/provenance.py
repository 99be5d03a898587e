"""Section "Provenance": how to reproduce the study, the config and its sha256, the git commit,
the seeds and provenance attributes of every file, the points without numbers of every file
that counts them (the strip theory's validity domain among the reasons), the timings per rule,
the package versions (the list of :data:`ipmc.study.provenance.PROVENANCE_PACKAGES`)."""

from __future__ import annotations

from ipmc.report import reader as R
from ipmc.report.blocks import Paragraph, Preformatted, Section, Table, fmt, number_cell, text
from ipmc.study.cube import REASONS
from ipmc.study.validity import OUTSIDE

_DESIGN_OUTSIDE = "n_outside_strip_validity"  # the design files' count (COUNTS)


def build(study: R.Study, sec: Section) -> None:
    prov = study.provenance
    sec.blocks.append(Paragraph("Reproduce this study with:"))
    sec.blocks.append(Preformatted(prov.get("command", "")))
    if prov.get("command_ran"):
        sec.blocks.append(Paragraph("The command that ran: " + prov["command_ran"]))
    sec.blocks.append(
        Table(
            "provenance-table",
            "Run identity.",
            ["item", "value"],
            [
                [text("config file(s)"), text(prov.get("config_path", "–"))],
                [text("config sha256"), text(prov.get("config_sha256", "–"))],
                [text("git commit"), text(prov.get("git_commit", "–"))],
                [text("generated"), text(prov.get("generated", "–"))],
            ],
        )
    )
    sec.blocks.append(Preformatted(prov.get("config_yaml", "")))
    sec.blocks.append(_files_table(study))
    sec.blocks.extend(_invalid_points(study))
    sec.blocks.append(_timings(study))
    sec.blocks.append(
        Table(
            "versions-table",
            "Package versions.",
            ["package", "version"],
            [[text(k), text(v)] for k, v in prov.get("versions", {}).items()],
        )
    )


def _files_table(study: R.Study) -> Table:
    rows = []
    for key, ds in sorted(study.datasets.items()):
        a = ds.attrs
        if not any(k in a for k in ("seed", "config_sha256", "source")):
            continue
        rows.append(
            [
                text(study.shown_path(key)),
                text(a.get("seed", "–")),
                text(str(a.get("config_sha256", "–"))[:16]),
                text(a.get("source", "–")),
            ]
        )
    return Table(
        "seeds-table",
        "Seeds and provenance attributes of every study file "
        "(config sha256 shortened to 16 hex digits).",
        ["file", "seed", "config sha256", "source"],
        rows,
    )


def _timings(study: R.Study):
    if not study.benchmarks:
        return Paragraph(
            "No benchmark files were given: timings per rule are not available for this run."
        )
    rows = [
        [
            text(rule),
            number_cell(b.get("s")),
            number_cell(b.get("max_rss")),
            number_cell(b.get("cpu_time")),
            text(b.get("jobs", 1)),
        ]
        for rule, b in sorted(study.benchmarks.items())
    ]
    total = sum(float(b.get("s") or 0) for b in study.benchmarks.values())
    return Table(
        "timings-table",
        f"Wall time per rule from Snakemake's benchmark files (sum over jobs; total "
        f"{fmt(total)} s of job time).",
        ["rule", "wall time [s]", "max RSS [MB]", "CPU time [s]", "jobs"],
        rows,
    )


def _invalid_points(study: R.Study) -> list:
    """The points without numbers of every file that counts them: a sentence with the total
    outside the strip theory's validity domain, and a table per file (reason counts)."""
    names = [REASONS[k] for k in REASONS if k]
    rows, n_points, n_outside = [], 0, 0
    for key, ds in sorted(study.datasets.items()):
        a = ds.attrs
        counts = [a.get(f"n_invalid_{n}") for n in names]
        if _DESIGN_OUTSIDE in a:  # the design search counts only its validity exclusions
            counts = [None] * (len(names) - 1) + [a[_DESIGN_OUTSIDE]]
        if "n_points" not in a or all(c is None for c in counts):
            continue
        n_points += int(a["n_points"])
        n_outside += int(counts[-1] or 0)
        rows.append(
            [text(study.shown_path(key)), text(int(a["n_points"]))]
            + [text("–" if c is None else int(c)) for c in counts]
        )
    if not rows:
        return []
    intro = Paragraph(
        f"Points without numbers. {n_outside} of the {n_points} points these files "
        "hold lie outside the strip theory's validity domain (docs/validity.md: the plunge "
        "ratio hd/U, the reduced frequency, the aspect ratio; invalid_reason "
        f"{OUTSIDE}): like every invalid point they have no outputs (NaN), and no statistic, "
        "fit, index, front or number of this report uses them."
    )
    table = Table(
        "invalid-points-table",
        "Invalid points per file and reason (the cubes' invalid_reason codes; – where a file "
        "does not count a reason).",
        ["file", "points", *names],
        rows,
    )
    return [intro, table]
