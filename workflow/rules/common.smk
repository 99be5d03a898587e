# Helpers shared by the stages (no physics): study specifications, shard lists, targets.

import os
import shlex
import sys

from ipmc.study.config import enabled_studies, name_regex, study_names, study_spec
from ipmc.study.design import n_chunks
from ipmc.study.design_config import design_chunks, design_part, design_spec

# The command that started the run, for the cubes' `history` attr. It reaches the jobs through
# the environment (not `params:`, which would make -j1 and -j2 runs rerun each other's jobs).
os.environ.setdefault("IPMC_WORKFLOW_COMMAND", shlex.join(sys.argv))

SHARD = "results/shards/{study}/{chunk}.nc"
CUBE = "results/cubes/{study}.nc"


def spec(study):
    """The study's specification (ipmc.study.config.study_spec): the jobs' one parameter."""
    return study_spec(config, study)


def studies_of(*kinds):
    """Wildcard constraint matching the studies of the given kinds (disabled ones too: a
    disabled study is left out of `all` but builds when its cube is asked for)."""
    return name_regex([s for k in kinds for s in study_names(config, k)])


def study_shards(wildcards):
    """Every shard of a study (the number of chunks follows from the config)."""
    return expand(
        SHARD, study=wildcards.study, chunk=range(n_chunks(spec(wildcards.study)))
    )


def study_cubes():
    """Target function of this stage: the cube of every enabled study."""
    return expand(CUBE, study=enabled_studies(config))


DEBUG_DELAY_S = config["execution"]["debug_delay_s"]
