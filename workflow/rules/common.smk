# Helpers shared by the stages (no physics): study specifications, shard lists, targets.

import functools
import os
from pathlib import Path
import shlex
import sys

from snakemake.iocontainers import Wildcards

from ipmc.study.config import (
    enabled_studies,
    name_regex,
    result_spec,
    study_names,
    study_spec,
)
from ipmc.study.config.design_search import (
    design_chunks,
    design_part,
    design_spec,
    mf_blocks,
)
from ipmc.study.experiments import chunk_bounds, n_chunks
from ipmc.study.formats.design_search import FRONTS, PICKS
from ipmc.study.codehash import script_code_sha256
from ipmc.study.lineage import producer_identity

# The command that started the run, for the cubes' `history` attr. It reaches the jobs through
# the environment (not `params:`, which would make -j1 and -j2 runs rerun each other's jobs).
os.environ.setdefault("IPMC_WORKFLOW_COMMAND", shlex.join(sys.argv))

SHARD = "results/shards/{study}/{chunk}.nc"
CUBE = "results/cubes/{study}.nc"


def spec(study):
    """What determines the results of a study (ipmc.study.config.result_spec of its study_spec:
    canonical, without the chunking): the jobs' `params`, so that exactly a change of a result
    reruns them (an axis rewritten in another form or a new chunk_size that keeps the chunks
    does not)."""
    return result_spec(study_spec(config, study))


def chunk_range(wildcards):
    """The flat point range [start, stop) of a chunk job: its second `params` entry."""
    return list(chunk_bounds(study_spec(config, wildcards.study), int(wildcards.chunk)))


def studies_of(*kinds):
    """Wildcard constraint matching the studies of the given kinds (disabled ones too: a
    disabled study is left out of `all` but builds when its cube is asked for)."""
    return name_regex([s for k in kinds for s in study_names(config, k)])


def shards_of(study):
    """Every shard of a study (the number of chunks follows from the config)."""
    return expand(SHARD, study=study, chunk=range(n_chunks(study_spec(config, study))))


def study_shards(wildcards):
    """Input function of a merge: every shard of the study."""
    return shards_of(wildcards.study)


def study_cubes():
    """Target function of this stage: the cube of every enabled study."""
    return expand(CUBE, study=enabled_studies(config))


def study_shard_targets():
    """The shards of every enabled study, targets of `all` so that a deleted shard is rebuilt
    (results/README.md: deleting any part of results/ rebuilds it)."""
    return [shard for study in enabled_studies(config) for shard in shards_of(study)]


@functools.cache
def _producer_identity(path):
    return producer_identity(workflow.rules, path, Wildcards, _producer_identity)


def expected_inputs(wildcards, input):
    """``params: expected`` of the jobs that read pipeline files. For each input, the job
    identity its producer gives it under the current config (ipmc.study.lineage). The
    job's verified reads refuse a file of another identity (a foreign or stale file copied
    over) in one line. It changes only when an input's own job changes, which reruns this
    job anyway."""
    found = {path: _producer_identity(path) for path in input}
    return {path: identity for path, identity in found.items() if identity is not None}


def code_of(script):
    """``params: code`` of the jobs of workflow/scripts/<script>.py. The content hash of the
    package modules that script imports, directly or not (ipmc.study.codehash), so that an
    edit of the code a job runs reruns it (Snakemake itself only watches the script)."""
    return script_code_sha256(
        Path(workflow.basedir) / "workflow" / "scripts" / f"{script}.py"
    )
