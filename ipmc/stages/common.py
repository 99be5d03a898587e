"""What every stage script does first: send the job's stderr and logging to its log file, and
report a damaged input file, or an output the filesystem refuses (full, read-only), in one
line."""

from __future__ import annotations

import logging
import os
import sys

from ipmc.study import lineage
from ipmc.study.io import CorruptFileError, WriteFailedError


def _excepthook(exc_type, exc, tb) -> None:
    """A :class:`~ipmc.study.io.CorruptFileError` or :class:`~ipmc.study.io.WriteFailedError`
    ends the job with its one-line message (the file, the cause and the fix) in the log and on
    the terminal; anything else with its traceback."""
    if isinstance(exc, CorruptFileError | WriteFailedError):
        line = f"ERROR: {exc}"
        print(line, file=sys.stderr, flush=True)
        if sys.__stderr__ is not None and sys.stderr is not sys.__stderr__:
            print(line, file=sys.__stderr__, flush=True)
        return
    sys.__excepthook__(exc_type, exc, tb)


def log_to(path: str | os.PathLike) -> str | None:
    """Redirect stderr and the root logger to ``path`` (kept open until the process exits).

    Inside a Snakemake job also records the job's identity and its inputs' expected ones
    (:func:`ipmc.study.lineage.from_snakemake`). Returns the command that started the
    workflow (``IPMC_WORKFLOW_COMMAND``, set by ``workflow/rules/common.smk``), for the
    outputs' ``history``.
    """
    try:
        sys.stderr = open(path, "w", buffering=1)
    except OSError as exc:  # a full or read-only results/: one line, not a traceback
        print(f"ERROR: {path}: cannot be written: {exc.strerror or exc}", file=sys.stderr)
        raise SystemExit(1) from None
    sys.excepthook = _excepthook
    logging.basicConfig(
        stream=sys.stderr,
        level=logging.INFO,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        force=True,
    )
    # the job's identity, stamped on what it writes, and its inputs' expected identities,
    # checked on every verified read (ipmc.study.lineage: no foreign file is used silently)
    lineage.from_snakemake()
    return os.environ.get("IPMC_WORKFLOW_COMMAND")
