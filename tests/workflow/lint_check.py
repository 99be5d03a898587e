"""`snakemake --lint` must report nothing but the one allowed lint.

Run by `make lint` (``python -m tests.workflow.lint_check``) and by tests/workflow/test_lint.py.
Exit status 0 when clean, 1 otherwise (the offending lints are printed).
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))

ALLOWED = {
    "Specify a conda environment or container for each rule.": (
        "the project's environment is the hash-locked pip venv built from environment.lock "
        "(make env); conda channels and container registries are not reachable on the "
        "project's machines, so a conda: or container: directive could never be exercised "
        "(docs/architecture.md, Snakemake habits)"
    ),
}
"""Lint title -> why the project accepts it. Every other lint fails the check."""


def lints(workdir: Path) -> tuple[int, list[tuple[str, str]], str]:
    """Run ``snakemake --lint``; return its exit status, (subject, lint title) pairs, output."""
    proc = subprocess.run(
        [
            SNAKEMAKE,
            "--lint",
            "--snakefile",
            str(REPO / "Snakefile"),
            "--directory",
            str(workdir),
            "--configfile",
            str(REPO / "config" / "config.yaml"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    output = proc.stdout + proc.stderr
    found, subject = [], None
    for line in output.splitlines():
        if line.startswith("Lints for "):
            subject = line[len("Lints for ") :].rstrip(":")
        elif (m := re.match(r"^\s+\* (.+):$", line)) and subject:
            found.append((subject, m.group(1)))
    return proc.returncode, found, output


def main() -> int:
    with tempfile.TemporaryDirectory() as workdir:
        status, found, output = lints(Path(workdir))
    if status != 0 and not found:
        print(f"snakemake --lint failed without reporting lints:\n{output}")
        return 1
    bad = [(s, t) for s, t in found if t not in ALLOWED]
    for subject, title in bad:
        print(f"lint: {subject}: {title}")
    allowed = sorted({t for _, t in found if t in ALLOWED})
    for title in allowed:
        print(f"allowed lint: {title} -- {ALLOWED[title]}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
