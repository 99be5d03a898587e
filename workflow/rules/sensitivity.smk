# Stage `sensitivity` (issue 7): uncertainty statistics of the Monte-Carlo cube, Sobol indices
# (solver; with `sensitivity.surrogate` also a surrogate's posterior indices: the surrogate
# stage's global one when it provides them, or a local one fitted in the job, whichever has the
# larger Q^2 at the operating point), Morris screening and total-index maps over a voltage x
# speed grid. Config sections `sensitivity`, `uncertainty`.
#
#     results/uncertainty/{species}.nc          ipmc.analysis.uncertainty.analyze_monte_carlo of the
#                                               `uncertainty.study` cube, one species
#     results/sensitivity/{species}.nc          ipmc.stages.sensitivity.sobol_study: S1/ST with
#                                               bootstrap intervals, Morris, the surrogate's Q^2,
#                                               posterior indices and agreement with the solver
#     results/sensitivity/{species}_maps.nc     ipmc.stages.sensitivity.map_study: ST over (voltage, speed)
#     results/logs/{rule}/{species}.log


UNCERTAINTY = "results/uncertainty/{species}.nc"
SENSITIVITY = "results/sensitivity/{species}.nc"
SENSITIVITY_MAPS = "results/sensitivity/{species}_maps.nc"

# Target functions of the stage (lambdas, not defs: `snakemake --lint` wants defs in common.smk).
uncertainty_species = lambda: (
    config["studies"][config["uncertainty"]["study"]]["species"]
    if config["uncertainty"]["enabled"]
    and config["uncertainty"]["study"] in enabled_studies(config, "monte_carlo")
    else []
)
uncertainty_targets = lambda: expand(UNCERTAINTY, species=uncertainty_species())
sensitivity_species = lambda: (
    config["sensitivity"]["species"] if config["sensitivity"]["enabled"] else []
)
sensitivity_targets = lambda: expand(SENSITIVITY, species=sensitivity_species())
sensitivity_maps_targets = lambda: expand(
    SENSITIVITY_MAPS, species=sensitivity_species()
)
# Global surrogates of a species, when the surrogate stage defines `surrogate_files(species)`
# (netCDF files of ipmc.analysis.surrogate.save, one per target), `sensitivity.surrogate` is true
# and `sensitivity.surrogate_source` is not `local` (which fits its own in the job).
sensitivity_surrogates = lambda wildcards: (
    globals()["surrogate_files"](wildcards.species)
    if config["sensitivity"]["surrogate"]
    and config["sensitivity"]["surrogate_source"] != "local"
    and "surrogate_files" in globals()
    else []
)


rule uncertainty:
    input:
        cube=lambda wildcards: expand(CUBE, study=config["uncertainty"]["study"]),
    output:
        UNCERTAINTY,
    log:
        "results/logs/uncertainty/{species}.log",
    benchmark:
        "results/benchmarks/uncertainty/{species}.tsv"
    wildcard_constraints:
        species=name_regex(uncertainty_species()),
    params:
        code=code_of("uncertainty_summary"),
        expected=expected_inputs,
        settings=config["uncertainty"],
    script:
        "../scripts/uncertainty_summary.py"


rule sensitivity_sobol:
    input:
        surrogates=sensitivity_surrogates,
    output:
        SENSITIVITY,
    log:
        "results/logs/sensitivity_sobol/{species}.log",
    benchmark:
        "results/benchmarks/sensitivity_sobol/{species}.tsv"
    wildcard_constraints:
        species=name_regex(sensitivity_species()),
    params:
        code=code_of("sensitivity_sobol"),
        expected=expected_inputs,
        spec=lambda wildcards: spec(config["sensitivity"]["study"]),
        settings=config["sensitivity"],
    script:
        "../scripts/sensitivity_sobol.py"


rule sensitivity_maps:
    output:
        SENSITIVITY_MAPS,
    log:
        "results/logs/sensitivity_maps/{species}.log",
    benchmark:
        "results/benchmarks/sensitivity_maps/{species}.tsv"
    wildcard_constraints:
        species=name_regex(sensitivity_species()),
    params:
        code=code_of("sensitivity_maps"),
        spec=lambda wildcards: spec(config["sensitivity"]["study"]),
        settings=config["sensitivity"],
    script:
        "../scripts/sensitivity_maps.py"
