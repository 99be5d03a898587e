# Stage `design`: the design search beyond the three species - over a box of wing geometries
# and operating points, the wings with the most net lift for the least power while they
# propel themselves (ipmc.stages.design_search, ipmc.analysis.design_search). Config section `design`.
#
#     results/design/shards/{chunk}.nc     chunk {chunk} of the nested sample (whole geometries):
#                                          its front candidates (float64), counts and evaluated
#                                          points (float32)
#     results/design/candidates.nc         the candidates of every chunk, checked and merged
#     results/design/sample.nc             the evaluated sample, geometry x condition (float32)
#     results/design/fronts/{front}.nc     one front (self_propelled | towed), exact and polished
#     results/design/lowest_voltage.nc     lowest self-propelled lifting voltage per geometry
#     results/design/strip_front.nc        both strip fronts, robustness, picks, the species
#     results/design/front.nc              strip_front.nc with the verified UVLM-level front
#                                          (design_mf.smk) and the share of picks the UVLM refutes
#     results/design/uvlm/{pick}.nc        the UVLM recheck of one pick of the main front
#     results/design/uvlm.nc               the UVLM recheck of every pick, beside the strip values
#     results/logs/{rule}/design[_{chunk}|_{front}].log, results/benchmarks/{rule}/... (.tsv)


DESIGN_SHARD = "results/design/shards/{chunk}.nc"
DESIGN_CANDIDATES = "results/design/candidates.nc"
DESIGN_SAMPLE = "results/design/sample.nc"
DESIGN_FRONT_PART = "results/design/fronts/{front}.nc"
DESIGN_LOWEST_VOLTAGE = "results/design/lowest_voltage.nc"
DESIGN_STRIP_FRONT = "results/design/strip_front.nc"
DESIGN_FRONT = "results/design/front.nc"
DESIGN_UVLM_PICK = "results/design/uvlm/{pick}.nc"
DESIGN_UVLM = "results/design/uvlm.nc"
DESIGN_FRONTS = FRONTS  # the {front} wildcard: self_propelled, towed
DESIGN_PICKS = PICKS  # the {pick} wildcard: most_net_lift, ...

# Target functions and spec parts of the stage (lambdas, not defs: `snakemake --lint` wants
# defs in common.smk). Each job gets only the part of the spec it computes from, so a change
# of, say, the robustness settings reruns the front job alone.
design_enabled = lambda: bool(config["design"]["enabled"])
design_spec_part = lambda part: design_part(design_spec(config), part)
design_shards = lambda: expand(
    DESIGN_SHARD, chunk=range(design_chunks(design_spec(config)))
)
design_uvlm_enabled = lambda: design_enabled() and bool(
    config["design"]["uvlm"]["enabled"]
)
design_uvlm_targets = lambda: [DESIGN_UVLM] if design_uvlm_enabled() else []
design_targets = lambda: (
    [
        DESIGN_FRONT,
        DESIGN_SAMPLE,
        DESIGN_LOWEST_VOLTAGE,
        *design_shards(),
        *design_uvlm_targets(),
    ]
    if design_enabled()
    else []
)  # the shards too, as the studies' (a deleted shard is rebuilt)


# The chain sample -> chunks -> merge -> polish ends in the study's longest single job (the
# towed front's polishing: local sampling around 64 centres, much of it in separated flow) and
# everything of the design stage waits for it: it runs first, so that the other stages' many
# independent jobs fill the second core meanwhile (the greedy scheduler of the default
# profile takes higher priorities first; without this the polishing started last).
DESIGN_CHAIN_PRIORITY = 10


rule design_chunk:
    output:
        DESIGN_SHARD,
    log:
        "results/logs/design_chunk/design_{chunk}.log",
    benchmark:
        "results/benchmarks/design_chunk/design_{chunk}.tsv"
    wildcard_constraints:
        chunk=r"\d+",
    priority: DESIGN_CHAIN_PRIORITY
    threads: 1
    params:
        code=code_of("design_chunk"),
        spec=lambda wildcards: design_spec_part("sample"),
    script:
        "../scripts/design_chunk.py"


rule design_merge:
    input:
        design_shards(),
    output:
        DESIGN_CANDIDATES,
    log:
        "results/logs/design_merge/design.log",
    benchmark:
        "results/benchmarks/design_merge/design.tsv"
    priority: DESIGN_CHAIN_PRIORITY
    threads: 1
    params:
        code=code_of("design_merge"),
        expected=expected_inputs,
        spec=lambda wildcards: design_spec_part("sample"),
    script:
        "../scripts/design_merge.py"


rule design_sample:
    input:
        design_shards(),
    output:
        DESIGN_SAMPLE,
    log:
        "results/logs/design_sample/design.log",
    benchmark:
        "results/benchmarks/design_sample/design.tsv"
    threads: 1
    params:
        code=code_of("design_sample"),
        expected=expected_inputs,
        spec=lambda wildcards: design_spec_part("sample"),
    script:
        "../scripts/design_sample.py"


rule design_polish:
    input:
        DESIGN_CANDIDATES,
    output:
        DESIGN_FRONT_PART,
    log:
        "results/logs/design_polish/design_{front}.log",
    benchmark:
        "results/benchmarks/design_polish/design_{front}.tsv"
    wildcard_constraints:
        front="|".join(DESIGN_FRONTS),
    priority: DESIGN_CHAIN_PRIORITY
    threads: 1
    params:
        code=code_of("design_polish"),
        expected=expected_inputs,
        spec=lambda wildcards: design_spec_part("polish"),
    script:
        "../scripts/design_polish.py"


rule design_lowest_voltage:
    output:
        DESIGN_LOWEST_VOLTAGE,
    log:
        "results/logs/design_lowest_voltage/design.log",
    benchmark:
        "results/benchmarks/design_lowest_voltage/design.tsv"
    threads: 1
    params:
        code=code_of("design_lowest_voltage"),
        spec=lambda wildcards: design_spec_part("lowest_voltage"),
    script:
        "../scripts/design_lowest_voltage.py"


rule design_front:
    input:
        self_propelled=expand(DESIGN_FRONT_PART, front="self_propelled"),
        towed=expand(DESIGN_FRONT_PART, front="towed"),
    output:
        DESIGN_STRIP_FRONT,
    log:
        "results/logs/design_front/design.log",
    benchmark:
        "results/benchmarks/design_front/design.tsv"
    threads: 1
    params:
        code=code_of("design_front"),
        expected=expected_inputs,
        spec=lambda wildcards: design_spec_part("front"),
    script:
        "../scripts/design_front.py"


rule design_uvlm:
    input:
        DESIGN_STRIP_FRONT,
    output:
        DESIGN_UVLM_PICK,
    log:
        "results/logs/design_uvlm/design_{pick}.log",
    benchmark:
        "results/benchmarks/design_uvlm/design_{pick}.tsv"
    wildcard_constraints:
        pick="|".join(DESIGN_PICKS),
    threads: 1
    params:
        code=code_of("design_uvlm"),
        expected=expected_inputs,
        spec=lambda wildcards: design_spec_part("uvlm"),
    script:
        "../scripts/design_uvlm.py"


rule design_uvlm_merge:
    input:
        expand(DESIGN_UVLM_PICK, pick=DESIGN_PICKS),
    output:
        DESIGN_UVLM,
    log:
        "results/logs/design_uvlm_merge/design.log",
    benchmark:
        "results/benchmarks/design_uvlm_merge/design.tsv"
    threads: 1
    params:
        code=code_of("design_uvlm_merge"),
        expected=expected_inputs,
        spec=lambda wildcards: design_spec_part("uvlm"),
    script:
        "../scripts/design_uvlm_merge.py"
