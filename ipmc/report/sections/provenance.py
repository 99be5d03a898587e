"""Section "Provenance": how to reproduce the study, the config and its sha256, the git commit,
the seeds and provenance attributes of every file, the timings per rule, the package versions
(the list of :data:`ipmc.study.provenance.PROVENANCE_PACKAGES`)."""

from __future__ import annotations

from ipmc.report import reader as R
from ipmc.report.blocks import Paragraph, Preformatted, Section, Table, fmt, number_cell, text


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
