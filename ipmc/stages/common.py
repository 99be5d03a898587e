"""What every stage script does first: send the job's stderr and logging to its log file."""

from __future__ import annotations

import logging
import os
import sys


def log_to(path: str | os.PathLike) -> str | None:
    """Redirect stderr and the root logger to ``path`` (kept open until the process exits).

    Returns the command that started the workflow (``IPMC_WORKFLOW_COMMAND``, set by
    ``workflow/rules/common.smk``), for the outputs' ``history``.
    """
    sys.stderr = open(path, "w", buffering=1)
    logging.basicConfig(
        stream=sys.stderr,
        level=logging.INFO,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        force=True,
    )
    return os.environ.get("IPMC_WORKFLOW_COMMAND")
