# Stage `report`: the self-contained HTML study report (ipmc.report.build.build_report) and
# the main figures as PNG files for Snakemake's own report (`snakemake --report`).


import importlib.util

REPORT = "results/report/index.html"


# The config files of the run for the report's provenance, relative to the working directory
# when inside it (a moved or cloned checkout keeps them, so it does not rerun the report).
report_configfiles = lambda: [
    os.path.relpath(p) if not os.path.relpath(p).startswith("..") else str(p)
    for p in workflow.configfiles
]


# Files of the optional stage `name`: its target function `{name}_targets()`, or [] while the
# stage is absent (a lambda, not a def: `snakemake --lint` wants functions in common.smk).
stage_targets = lambda name: list(globals().get(f"{name}_targets", list)())


rule report:
    input:
        cubes=study_cubes(),
        uncertainty=stage_targets("uncertainty"),
        sensitivity=stage_targets("sensitivity"),
        sensitivity_maps=stage_targets("sensitivity_maps"),
        surrogates=stage_targets("surrogate"),
        fidelity=stage_targets("fidelity_report"),
        fidelity_sobol=stage_targets("fidelity_sobol"),
        fidelity_points=stage_targets("fidelity_points"),
        calibration=stage_targets("calibration"),
        reproduction=stage_targets("reproduction"),
        design=[DESIGN_FRONT] if design_enabled() else [],
        design_uvlm=design_uvlm_targets(),
    output:
        html=report(REPORT, caption="../report/index.rst", category="Study report"),
        fig_08=report(
            "results/report/figures/fig-08.png",
            caption="../report/fig_08.rst",
            category="Reproduction of the seed",
        ),
        fig_13=report(
            "results/report/figures/fig-13.png",
            caption="../report/fig_13.rst",
            category="Reproduction of the seed",
        ),
        fig_15=report(
            "results/report/figures/fig-15.png",
            caption="../report/fig_15.rst",
            category="Reproduction of the seed",
        ),
        fig_mc=report(
            "results/report/figures/fig-mc-net_lift-speed.png",
            caption="../report/fig_mc.rst",
            category="Uncertainty",
        ),
        fig_pit=report(
            "results/report/figures/fig-pit.png",
            caption="../report/fig_pit.rst",
            category="Surrogate audit",
        ),
    log:
        "results/logs/report/report.log",
    benchmark:
        "results/benchmarks/report/report.tsv"
    params:
        code=code_of("report"),
        expected=expected_inputs,
        configfiles=report_configfiles(),
        # the effective config, which the report shows: any change of it reruns the report
        config=config,
        benchmarks="results/benchmarks",
    script:
        "../scripts/report.py"
