"""A job's log (ipmc.stages.common.log_to) ends with the job's own resource use, read back by
read_resources, so that a study's time can be summed per rule from its logs."""

from __future__ import annotations

import subprocess
import sys
import textwrap

from ipmc.stages.common import RESOURCES, read_resources

# burns a known amount of CPU in the process itself and in a child, then exits
SCRIPT = textwrap.dedent(
    """
    import subprocess, sys, time
    from ipmc.stages.common import log_to

    log_to(sys.argv[1])
    end = time.process_time() + 0.3
    while time.process_time() < end:
        pass
    subprocess.run([sys.executable, "-c",
        "import time\\nend = time.process_time() + 0.3\\nwhile time.process_time() < end: pass"])
    """
)


def test_the_last_line_of_a_job_log_is_its_resource_use_children_included(tmp_path):
    log = tmp_path / "job.log"
    subprocess.run([sys.executable, "-c", SCRIPT, str(log)], check=True)
    last = log.read_text().splitlines()[-1]
    assert RESOURCES in last
    r = read_resources(last)
    # 0.3 s of its own busy loop and 0.3 s of the child's, plus the imports: the process and
    # its child both count (RUSAGE_CHILDREN), and the sum is the user + system split
    assert r["cpu"] >= 0.6 and abs(r["cpu"] - r["user"] - r["system"]) < 2e-3
    assert r["wall"] >= 0.6 and r["peak_rss_mib"] > 10.0


def test_other_lines_are_not_resource_lines():
    assert read_resources("2026-12-22 INFO ipmc: wrote results/cubes/x.nc") is None
