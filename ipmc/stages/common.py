"""What every stage script does first: send the job's stderr and logging to its log file,
report a damaged input file, or an output the filesystem refuses (full, read-only), in one
line, and write the job's own resource use as the log's last line."""

from __future__ import annotations

import atexit
import logging
import os
import re
import resource
import sys
import time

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


RESOURCES = "job resources:"
"""Start of a job log's last line: the process's CPU time (its children included) from its
start, its wall time from the log's opening, and its peak resident memory. Snakemake's own
``benchmark:`` files sample a job every 0.5 s for 15 s and every 30 s after that, so their CPU
time misses up to one interval of each job (and the whole of a job shorter than a sample);
these numbers are the kernel's, for planning where a study's time goes
(``benchmarks/bench_study.sh`` sums them per rule)."""

_RESOURCES_LINE = re.compile(
    re.escape(RESOURCES) + r" cpu ([0-9.]+) s \(user ([0-9.]+) s, system ([0-9.]+) s\), "
    r"wall ([0-9.]+) s, peak rss ([0-9.]+) MiB"
)


def _log_resources(start: float) -> None:
    own, children = (
        resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)
    )
    user, system = own.ru_utime + children.ru_utime, own.ru_stime + children.ru_stime
    rss = max(own.ru_maxrss, children.ru_maxrss) / 1024.0  # ru_maxrss is in KiB on Linux
    logging.getLogger("ipmc.stages").info(
        "%s cpu %.3f s (user %.3f s, system %.3f s), wall %.3f s, peak rss %.1f MiB",
        RESOURCES, user + system, user, system, time.perf_counter() - start, rss,
    )  # fmt: skip


def read_resources(line: str) -> dict[str, float] | None:
    """The numbers of a :data:`RESOURCES` line (None: not such a line)."""
    found = _RESOURCES_LINE.search(line)
    if found is None:
        return None
    keys = ("cpu", "user", "system", "wall", "peak_rss_mib")
    return dict(zip(keys, map(float, found.groups()), strict=True))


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
    atexit.register(_log_resources, time.perf_counter())
    return os.environ.get("IPMC_WORKFLOW_COMMAND")
