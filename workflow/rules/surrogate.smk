# Stage `surrogate` (issue 6): Gaussian-process surrogates of the solver per species and target,
# over the inputs of the `surrogates.study` Monte-Carlo study plus voltage and speed (and pitch),
# trained and audited on fresh space-filling designs run through the solver. Config section
# `surrogates`.
#
#     results/surrogates/{species}/data.nc        ipmc.stages.surrogate.training_data: training, test
#                                                 and candidate designs, solver outputs
#     results/surrogates/{species}/{target}.nc    ipmc.stages.surrogate.fit_target + save: training
#                                                 set and hyperparameters (no pickle)
#     results/surrogates/{species}/{target}.json  audit (per refinement round too), test-set
#                                                 predictions, training-set sha256, versions, seed
#     results/logs/{rule}/{species}[_{target}].log, results/benchmarks/{rule}/... (.tsv)


SURROGATE_DATA = "results/surrogates/{species}/data.nc"
SURROGATE = "results/surrogates/{species}/{target}.nc"
SURROGATE_AUDIT = "results/surrogates/{species}/{target}.json"

# Target functions of the stage (lambdas, not defs: `snakemake --lint` wants defs in common.smk).
surrogate_species = lambda: (
    list(
        config["surrogates"]["species"]
        or config["studies"][config["surrogates"]["study"]]["species"]
    )
    if config["surrogates"]["enabled"]
    else []
)
surrogate_target_names = lambda: list(config["surrogates"]["targets"])
# the designs and solver outputs, targets of `all` so that a deleted data.nc is rebuilt
surrogate_data_targets = lambda: expand(SURROGATE_DATA, species=surrogate_species())
surrogate_targets = lambda: expand(
    [SURROGATE, SURROGATE_AUDIT],
    species=surrogate_species(),
    target=surrogate_target_names(),
)
# The per-target surrogates of a species, for workflow/rules/sensitivity.smk: [] when the species
# has none, or when they do not model the sensitivity stage's inputs (another study or
# aerodynamic method) or share no target with it (its comparison would be meaningless).
surrogate_files = lambda species: (
    expand(SURROGATE, species=species, target=surrogate_target_names())
    if species in surrogate_species()
    and config["surrogates"]["study"] == config["sensitivity"]["study"]
    and config["surrogates"]["method"] == config["sensitivity"]["method"]
    and set(surrogate_target_names()) & set(config["sensitivity"]["targets"])
    else []
)


rule surrogate_data:
    output:
        SURROGATE_DATA,
    log:
        "results/logs/surrogate_data/{species}.log",
    benchmark:
        "results/benchmarks/surrogate_data/{species}.tsv"
    wildcard_constraints:
        species=name_regex(surrogate_species()),
    params:
        code=code_of("surrogate_data"),
        spec=lambda wildcards: spec(config["surrogates"]["study"]),
        settings=config["surrogates"],
    script:
        "../scripts/surrogate_data.py"


rule surrogate_fit:
    input:
        SURROGATE_DATA,
    output:
        surrogate=SURROGATE,
        audit=SURROGATE_AUDIT,
    log:
        "results/logs/surrogate_fit/{species}_{target}.log",
    benchmark:
        "results/benchmarks/surrogate_fit/{species}_{target}.tsv"
    wildcard_constraints:
        species=name_regex(surrogate_species()),
        target=name_regex(surrogate_target_names()),
    params:
        code=code_of("surrogate_fit"),
        expected=expected_inputs,
        settings=config["surrogates"],
    script:
        "../scripts/surrogate_fit.py"
