# Stage `reproduction`: the seed's three-species comparison (model.md sec. 5) with the
# config's nominal model: every seed number beside the project's, the ratio and a note; and
# the mode shapes and natural frequencies the report draws as the seed's Fig. 7.
#
#     results/reproduction/seed_comparison.json    rows of ipmc.analysis.reproduction.reproduce
#     results/reproduction/mode_shapes.nc          ipmc.stages.reproduction.mode_shapes
#     results/logs/reproduction/reproduction.log


REPRODUCTION = "results/reproduction/seed_comparison.json"
MODE_SHAPES = "results/reproduction/mode_shapes.nc"

reproduction_targets = lambda: [REPRODUCTION, MODE_SHAPES]


rule reproduction:
    output:
        comparison=REPRODUCTION,
        mode_shapes=MODE_SHAPES,
    log:
        "results/logs/reproduction/reproduction.log",
    benchmark:
        "results/benchmarks/reproduction/reproduction.tsv"
    params:
        code=code_of("reproduce"),
        model=config["model"],
    script:
        "../scripts/reproduce.py"
