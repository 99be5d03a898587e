# IPMC flapping-wing parametric studies: table of contents.
#
# Run everything: ``snakemake --profile workflow/profiles/default``; one study: add the target
# ``results/cubes/operating_grid.nc``; the tiny CI study: add ``--configfile config/config.yaml
# config/test.yaml`` (an overlay: several --configfile files merge in their order; one alone
# replaces config/config.yaml). A killed run resumes with ``snakemake --unlock`` and the same
# command (the profile sets rerun-incomplete).
#
# Path grammar of results/ (every path a rule writes; see results/README.md):
#
#     results/shards/{study}/{chunk}.nc            chunk {chunk} (0, 1, ...) of study {study}:
#                                                  outputs of a contiguous range of design points
#                                                  (targets of `all`: a deleted shard is rebuilt)
#     results/cubes/{study}.nc                     the study's cube: design x outputs, provenance
#     results/logs/{rule}/{study}_{chunk}.log      log of one chunk job
#     results/logs/{rule}/{study}.log              log of one merge job
#     results/surrogates/{species}/data.nc         surrogate designs of a species, solver outputs
#                                                  (a target of `all`, like the shards)
#     results/surrogates/{species}/{target}.nc     GP surrogate of one target (+ .json: audit)
#     results/logs/{rule}/{species}[_{target}].log log of one surrogate job
#     results/design/shards/{chunk}.nc             chunk {chunk} of the design search's sample:
#                                                  front candidates, counts, evaluated points
#     results/design/candidates.nc                 every chunk's front candidates, merged
#     results/design/sample.nc                     the evaluated sample, geometry x condition
#     results/design/fronts/{front}.nc             one front ({front}: self_propelled | towed)
#     results/design/lowest_voltage.nc             lowest self-propelled lifting voltage per geometry
#     results/design/front.nc                      both fronts, robustness, picks, the species
#     results/design/uvlm/{pick}.nc                the UVLM recheck of one pick of the main front
#     results/design/uvlm.nc                       the UVLM recheck of every pick
#     results/design/mf/points.nc                  the multi-fidelity search's initial, held-out
#                                                  and candidate points with their strip values
#     results/design/mf/uvlm/{round}_{block}.json  UVLM runs of one job of a round of that search
#     results/design/mf/rounds/{round}.nc          the batch a round's acquisition chose
#     results/design/mf_audit.nc                   the design-space surrogate's held-out audit
#     results/design/mf/search.nc                  every UVLM run of the search, the verified front
#     results/logs/{rule}/design[_{chunk}|_{front}|_{pick}].log  log of one design job
#     results/fidelity/{species}/design.nc         UVLM design points of a species, strip values
#     results/fidelity/{species}/uvlm/{block}.json the UVLM runs of one job (points_per_job
#                                                  consecutive design points; targets of `all`)
#     results/fidelity/{species}.nc                both fidelities side by side (CF cube)
#     results/fidelity/{species}/{target}.nc       multi-fidelity surrogate (+ .json: audit)
#     results/fidelity/{species}/operating_points.nc  the nominal wing at the operating points,
#                                                  both fidelities
#     results/fidelity/{species}_sobol.nc          UVLM-level Sobol indices
#     results/logs/{rule}/{species}[_{block}].log  log of one fidelity job
#
# {study} is a key of `studies` in the config (enabled), {rule} the rule's name. The number of
# chunks of a study is ceil(design points / chunk_size), known when the DAG is built; the design
# search has ceil(n_geometries / (chunk_size / n_conditions)) chunks.
#
# Adding a stage: one workflow/rules/<stage>.smk, one config section, one schema section under
# $defs, and its target function in `rule all`.

from pathlib import Path

from snakemake.utils import min_version, update_config

from ipmc.study.config import check_config, check_sources, load_configs
from ipmc.study.cost import check_cost
from ipmc.study.io import check_writable, remove_stale_temporaries

min_version("9.0")


# The default study, unless the command line names the config: one --configfile is a whole
# study; several merge in their order (`--configfile config/config.yaml config/test.yaml`: the
# tiny study, an overlay of the default one).
if not workflow.overwrite_configfiles:

    configfile: "config/config.yaml"


# Snakemake's YAML reader keeps the last copy of a key given twice: read every config file and
# --config entry again with one that refuses it (file, line, key path).
check_sources(workflow.configfiles, workflow.config_settings.config_args)
# The config is the project's merge of those files (ipmc.study.config.load_configs: Snakemake's
# merge, plus a mapping holding `_replace: true` replacing the one beneath), then the --config
# entries over it, as Snakemake applies them; updated in place (the rules read this `config`).
# (--replace-workflow-config: Snakemake discards the Snakefile's configfile; so does this)
_replaced = workflow.config_settings.replace_workflow_config
_files = workflow.overwrite_configfiles if _replaced else workflow.configfiles
_merged = load_configs(*_files) if _files else {}
update_config(_merged, dict(workflow.config_settings.config))
config.clear()
config.update(_merged)
# ipmc.study.config: validates against workflow/schemas/config.schema.yaml and fills its
# defaults (what snakemake.utils.validate does, so the Snakefile does not call it a second
# time), names the key path, the value and what is allowed, refuses .nan/.inf, and checks what
# JSON schema cannot (min <= max, whole steps, Sobol counts, cross-references).
check_config(config, Path(workflow.basedir) / "workflow/schemas/config.schema.yaml")
# points, jobs, CPU time and disk of every study, refused above execution.max_points and
# execution.max_core_hours before the DAG is built
check_cost(config)


include: "workflow/rules/common.smk"
include: "workflow/rules/structure.smk"
include: "workflow/rules/sweep.smk"
include: "workflow/rules/montecarlo.smk"
include: "workflow/rules/reproduction.smk"
include: "workflow/rules/surrogate.smk"
include: "workflow/rules/fidelity.smk"
include: "workflow/rules/sensitivity.smk"
include: "workflow/rules/calibration.smk"
include: "workflow/rules/design.smk"
include: "workflow/rules/design_mf.smk"
include: "workflow/rules/report.smk"


# A read-only or full results/ stops in one line before any job (ipmc.study.io.check_writable).
# Temporaries of writers killed in an earlier run (ipmc.study.io writes `.{name}.*.tmp` and
# renames; a writer deletes its own target's leftovers, this the rest).
onstart:
    check_writable("results")
    remove_stale_temporaries("results")


rule all:
    input:
        study_cubes(),
        study_shard_targets(),
        surrogate_data_targets(),
        reproduction_targets(),
        surrogate_targets(),
        fidelity_targets(),
        uncertainty_targets(),
        sensitivity_targets(),
        sensitivity_maps_targets(),
        calibration_targets(),
        calibration_reproduction_targets(),
        design_targets(),
        design_mf_targets(),
        REPORT,
