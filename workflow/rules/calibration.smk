# Stage `calibration` (issue 7): fit the uncertain parameters to the seed's reported numbers
# (model.md sec. 5) per species and jointly, and rerun the seed comparison with the fitted
# materials. Config section `calibration`.
#
#     results/calibration/per_species.json      ipmc.stages.calibration.calibration_study: per species
#     results/calibration/joint.json            the joint fit (one material), with the verdict
#     results/calibration/reproduction.json     ipmc.stages.calibration.calibrated_reproduction
#     results/logs/{rule}/calibration.log


CALIBRATION_PER_SPECIES = "results/calibration/per_species.json"
CALIBRATION_JOINT = "results/calibration/joint.json"
CALIBRATION_REPRODUCTION = "results/calibration/reproduction.json"

calibration_enabled = lambda: bool(config["calibration"]["enabled"])
calibration_targets = lambda: (
    [CALIBRATION_PER_SPECIES, CALIBRATION_JOINT] if calibration_enabled() else []
)
calibration_reproduction_targets = lambda: (
    [CALIBRATION_REPRODUCTION] if calibration_enabled() else []
)


rule calibration:
    output:
        per_species=CALIBRATION_PER_SPECIES,
        joint=CALIBRATION_JOINT,
    log:
        "results/logs/calibration/calibration.log",
    benchmark:
        "results/benchmarks/calibration/calibration.tsv"
    params:
        code=code_of("calibration_fit"),
        settings=config["calibration"],
        model=config["model"],
    script:
        "../scripts/calibration_fit.py"


rule calibration_reproduction:
    input:
        per_species=CALIBRATION_PER_SPECIES,
        joint=CALIBRATION_JOINT,
    output:
        CALIBRATION_REPRODUCTION,
    log:
        "results/logs/calibration_reproduction/calibration.log",
    benchmark:
        "results/benchmarks/calibration_reproduction/calibration.tsv"
    params:
        code=code_of("calibration_reproduce"),
        expected=expected_inputs,
        model=config["model"],
        method=config["calibration"]["method"],
    script:
        "../scripts/calibration_reproduce.py"
