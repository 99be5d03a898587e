# Stage `fidelity`: UVLM runs (PteraSoftware) at space-filling designs per species beside the
# strip theory, and a multi-fidelity surrogate rho f_strip + beta + delta per target. Config
# section `fidelity`.
#
#     results/fidelity/{species}/design.nc        ipmc.stages.fidelity.fidelity_design: the
#                                                 training and test points, the strip theory's
#                                                 values at each (total, inviscid, attached
#                                                 fraction)
#     results/fidelity/{species}/uvlm/{block}.json  the UVLM runs of one job (points_per_job
#                                                 consecutive design points,
#                                                 ipmc.stages.fidelity.run_uvlm_block): per point
#                                                 outputs or the reason why not (targets of
#                                                 `all`, like the shards)
#     results/fidelity/{species}.nc               the CF cube: both fidelities side by side
#     results/fidelity/{species}/{target}.nc      the multi-fidelity surrogate (no pickle) and
#     results/fidelity/{species}/{target}.json    its audit: vs strip alone and a UVLM-only GP
#     results/fidelity/{species}/operating_points.nc  the nominal wing at the operating points
#                                                 (fidelity.operating_points) through both
#                                                 fidelities (ipmc.stages.fidelity_points)
#     results/fidelity/{species}_sobol.nc         UVLM-level Sobol indices at the sensitivity
#                                                 stage's operating point (fidelity.sobol) with
#                                                 posterior intervals and the surrogates' audit
#     results/logs/{rule}/{species}[_{block}|_{target}].log, results/benchmarks/{rule}/... (.tsv)


FIDELITY_DESIGN = "results/fidelity/{species}/design.nc"
FIDELITY_BLOCK = "results/fidelity/{species}/uvlm/{block}.json"
FIDELITY_CUBE = "results/fidelity/{species}.nc"
FIDELITY_SURROGATE = "results/fidelity/{species}/{target}.nc"
FIDELITY_AUDIT = "results/fidelity/{species}/{target}.json"
FIDELITY_SOBOL = "results/fidelity/{species}_sobol.nc"
FIDELITY_POINTS = "results/fidelity/{species}/operating_points.nc"

# Target functions of the stage (lambdas, not defs: `snakemake --lint` wants defs in common.smk).
fidelity_species = lambda: (
    list(
        config["fidelity"]["species"]
        or config["studies"][config["fidelity"]["study"]]["species"]
    )
    if config["fidelity"]["enabled"]
    else []
)
fidelity_n_points = lambda: (
    config["fidelity"]["design"]["n_train"] + config["fidelity"]["design"]["n_test"]
)
fidelity_n_blocks = lambda: -(
    -fidelity_n_points() // config["fidelity"]["points_per_job"]
)
# The blocks of points are targets of `all` like the shards: a deleted block file is rerun.
fidelity_sobol_on = lambda: bool(
    config["fidelity"]["enabled"] and config["fidelity"]["sobol"]["enabled"]
)
fidelity_sobol_targets = lambda: (
    expand(FIDELITY_SOBOL, species=fidelity_species()) if fidelity_sobol_on() else []
)
fidelity_points_targets = lambda: (
    expand(FIDELITY_POINTS, species=fidelity_species())
    if config["fidelity"]["enabled"]
    and config["fidelity"]["operating_points"]["enabled"]
    else []
)
fidelity_targets = (
    lambda: expand(
        [FIDELITY_CUBE, FIDELITY_SURROGATE, FIDELITY_AUDIT],
        species=fidelity_species(),
        target=config["fidelity"]["targets"],
    )
    + expand(
        FIDELITY_BLOCK, species=fidelity_species(), block=range(fidelity_n_blocks())
    )
    + fidelity_sobol_targets()
    + fidelity_points_targets()
)
# What the report reads: the cubes and the audits (the JSON beside each surrogate); the
# UVLM-level Sobol files are its input `fidelity_sobol` (fidelity_sobol_targets).
fidelity_report_targets = lambda: expand(
    [FIDELITY_CUBE, FIDELITY_AUDIT],
    species=fidelity_species(),
    target=config["fidelity"]["targets"],
)
fidelity_blocks = lambda wildcards: expand(
    FIDELITY_BLOCK, species=wildcards.species, block=range(fidelity_n_blocks())
)
# What each job depends on, and nothing else (a changed GP setting must not rerun the UVLM):
# the study's input distributions, pitch and model; the design settings; the UVLM settings.
fidelity_spec = lambda: {
    k: v
    for k, v in spec(config["fidelity"]["study"]).items()
    if k in ("name", "kind", "parameters", "pitch", "model")
}
fidelity_design_settings = lambda: {
    k: config["fidelity"][k] for k in ("kinematics", "inputs", "design")
}
fidelity_uvlm_settings = lambda: {
    k: config["fidelity"][k] for k in ("kinematics", "uvlm")
}
fidelity_sobol_settings = lambda: {
    **config["fidelity"]["sobol"],
    "attached_min": config["fidelity"]["attached_min"],
}
fidelity_sobol_surrogates = lambda wildcards: expand(
    FIDELITY_SURROGATE,
    species=wildcards.species,
    target=config["fidelity"]["sobol"]["targets"],
)
fidelity_sobol_audits = lambda wildcards: expand(
    FIDELITY_AUDIT,
    species=wildcards.species,
    target=config["fidelity"]["sobol"]["targets"],
)
fidelity_points_settings = lambda: {
    k: config["fidelity"][k] for k in ("kinematics", "uvlm", "operating_points")
}
fidelity_fit_settings = lambda: {
    k: config["fidelity"][k]
    for k in ("attached_min", "max_iterations", "gp", "calibrate")
}


rule fidelity_design:
    output:
        FIDELITY_DESIGN,
    log:
        "results/logs/fidelity_design/{species}.log",
    benchmark:
        "results/benchmarks/fidelity_design/{species}.tsv"
    wildcard_constraints:
        species=name_regex(fidelity_species()),
    params:
        code=code_of("fidelity_design"),
        spec=lambda wildcards: fidelity_spec(),
        settings=fidelity_design_settings(),
    script:
        "../scripts/fidelity_design.py"


rule fidelity_uvlm:
    input:
        FIDELITY_DESIGN,
    output:
        FIDELITY_BLOCK,
    log:
        "results/logs/fidelity_uvlm/{species}_{block}.log",
    benchmark:
        "results/benchmarks/fidelity_uvlm/{species}_{block}.tsv"
    wildcard_constraints:
        species=name_regex(fidelity_species()),
        block=r"\d+",
    group:
        "uvlm"
    threads: 1
    params:
        code=code_of("fidelity_uvlm"),
        expected=expected_inputs,
        model=lambda wildcards: fidelity_spec()["model"],
        settings=fidelity_uvlm_settings(),
        points_per_job=config["fidelity"]["points_per_job"],
    script:
        "../scripts/fidelity_uvlm.py"


rule fidelity_merge:
    input:
        design=FIDELITY_DESIGN,
        points=fidelity_blocks,
    output:
        FIDELITY_CUBE,
    log:
        "results/logs/fidelity_merge/{species}.log",
    benchmark:
        "results/benchmarks/fidelity_merge/{species}.tsv"
    wildcard_constraints:
        species=name_regex(fidelity_species()),
    params:
        code=code_of("fidelity_merge"),
        expected=expected_inputs,
        settings=fidelity_uvlm_settings(),
    script:
        "../scripts/fidelity_merge.py"


rule fidelity_fit:
    input:
        FIDELITY_CUBE,
    output:
        surrogate=FIDELITY_SURROGATE,
        audit=FIDELITY_AUDIT,
    log:
        "results/logs/fidelity_fit/{species}_{target}.log",
    benchmark:
        "results/benchmarks/fidelity_fit/{species}_{target}.tsv"
    wildcard_constraints:
        species=name_regex(fidelity_species()),
        target=name_regex(config["fidelity"]["targets"]),
    params:
        code=code_of("fidelity_fit"),
        expected=expected_inputs,
        settings=fidelity_fit_settings(),
    script:
        "../scripts/fidelity_fit.py"


rule fidelity_sobol:
    input:
        surrogates=fidelity_sobol_surrogates,
        audits=fidelity_sobol_audits,
    output:
        FIDELITY_SOBOL,
    log:
        "results/logs/fidelity_sobol/{species}.log",
    benchmark:
        "results/benchmarks/fidelity_sobol/{species}.tsv"
    wildcard_constraints:
        species=name_regex(fidelity_species()),
    params:
        code=code_of("fidelity_sobol"),
        expected=expected_inputs,
        spec=lambda wildcards: fidelity_spec(),
        settings=fidelity_sobol_settings(),
        # the operating point the strip-theory indices are computed at
        sensitivity=lambda wildcards: {
            "operating_point": config["sensitivity"]["operating_point"]
        },
    script:
        "../scripts/fidelity_sobol.py"


rule fidelity_points:
    output:
        FIDELITY_POINTS,
    log:
        "results/logs/fidelity_points/{species}.log",
    benchmark:
        "results/benchmarks/fidelity_points/{species}.tsv"
    wildcard_constraints:
        species=name_regex(fidelity_species()),
    group:
        "uvlm"
    threads: 1
    params:
        code=code_of("fidelity_points"),
        spec=lambda wildcards: fidelity_spec(),
        settings=fidelity_points_settings(),
    script:
        "../scripts/fidelity_points.py"
