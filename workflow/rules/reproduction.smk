# Stage `reproduction`: the seed's three-species comparison (model.md sec. 5) with the
# config's nominal model: every seed number beside the project's, the ratio and a note.
#
#     results/reproduction/seed_comparison.json    rows of ipmc.analysis.reproduction.reproduce
#     results/logs/reproduction/reproduction.log


REPRODUCTION = "results/reproduction/seed_comparison.json"

reproduction_targets = lambda: [REPRODUCTION]


rule reproduction:
    output:
        REPRODUCTION,
    log:
        "results/logs/reproduction/reproduction.log",
    benchmark:
        "results/benchmarks/reproduction/reproduction.tsv"
    params:
        model=config["model"],
    script:
        "../scripts/reproduce.py"
