# Stage `design`, the multi-fidelity UVLM-level search (ipmc.stages.design_mf,
# ipmc.stages.design_mf_audit, ipmc.analysis.design_search.mf). Config section `design.mf`.
#
#     results/design/mf/points.nc               initial, held-out and candidate points, strip
#                                               values, the excluded points counted per reason
#     results/design/mf/uvlm/{round}_{block}.json  the UVLM runs of one job of round {round}
#                                               (0: initial and held-out; then the batches;
#                                               targets of `all`, like the shards; one Slurm job each)
#     results/design/mf/rounds/{round}.nc       the batch of round {round} >= 1, chosen on the
#                                               training runs of the earlier rounds
#     results/design/mf_audit.nc                the final surrogate's held-out audit
#     results/design/mf/search.nc               every run beside its prediction, the verified front
#     results/design/front.nc                   strip_front.nc (the strip model's screening) with
#                                               the verified front, the closest design and the
#                                               share of the rechecked picks the UVLM refutes
#     results/logs/{rule}/design[_{round}[_{block}]].log, results/benchmarks/{rule}/... (.tsv)


DESIGN_MF_POINTS = "results/design/mf/points.nc"
DESIGN_MF_BLOCK = "results/design/mf/uvlm/{round}_{block}.json"
DESIGN_MF_ROUND = "results/design/mf/rounds/{round}.nc"
DESIGN_MF_AUDIT = "results/design/mf_audit.nc"
DESIGN_MF_SEARCH = "results/design/mf/search.nc"

design_mf_enabled = lambda: design_enabled() and bool(config["design"]["mf"]["enabled"])
design_mf_spec = lambda: design_spec_part("mf")
design_mf_blocks_of = lambda rounds: [
    DESIGN_MF_BLOCK.format(round=r, block=b)
    for r in rounds
    for b in range(mf_blocks(design_mf_spec(), r))
]
design_mf_all_blocks = lambda: design_mf_blocks_of(
    range(config["design"]["mf"]["rounds"] + 1)
)
design_mf_targets = lambda: (
    [DESIGN_MF_AUDIT, DESIGN_MF_SEARCH, *design_mf_all_blocks()]
    if design_mf_enabled()
    else []
)
# a round's points: round 0 the initial and held-out points, then the round's batch
design_mf_round_input = lambda wildcards: (
    DESIGN_MF_POINTS
    if int(wildcards.round) == 0
    else DESIGN_MF_ROUND.format(round=wildcards.round)
)


# The search's rounds run one after another (each round's batch needs the last one's runs):
# a serial chain, started before the independent jobs of the other stages (below the design
# chain of design.smk, whose single polishing job is longer).
MF_CHAIN_PRIORITY = 5


rule design_mf_points:
    output:
        DESIGN_MF_POINTS,
    log:
        "results/logs/design_mf_points/design.log",
    benchmark:
        "results/benchmarks/design_mf_points/design.tsv"
    priority: MF_CHAIN_PRIORITY
    threads: 1
    params:
        spec=lambda wildcards: design_mf_spec(),
    script:
        "../scripts/design_mf_points.py"


rule design_mf_uvlm:
    input:
        design_mf_round_input,
    output:
        DESIGN_MF_BLOCK,
    log:
        "results/logs/design_mf_uvlm/design_{round}_{block}.log",
    benchmark:
        "results/benchmarks/design_mf_uvlm/design_{round}_{block}.tsv"
    wildcard_constraints:
        round=r"\d+",
        block=r"\d+",
    priority: MF_CHAIN_PRIORITY
    # no Slurm group: a round's UVLM jobs need the previous round's batch file, which needs the
    # previous round's UVLM jobs, so one group `uvlm` would depend on itself (Snakemake refuses
    # it); each of these jobs is its own Slurm job (a block holds several UVLM runs)
    threads: 1
    params:
        expected=expected_inputs,
        spec=lambda wildcards: design_mf_spec(),
    script:
        "../scripts/design_mf_uvlm.py"


rule design_mf_round:
    input:
        points=DESIGN_MF_POINTS,
        blocks=lambda wildcards: design_mf_blocks_of(range(int(wildcards.round))),
    output:
        DESIGN_MF_ROUND,
    log:
        "results/logs/design_mf_round/design_{round}.log",
    benchmark:
        "results/benchmarks/design_mf_round/design_{round}.tsv"
    wildcard_constraints:
        round=r"[1-9]\d*",
    priority: MF_CHAIN_PRIORITY
    threads: 1
    params:
        expected=expected_inputs,
        spec=lambda wildcards: design_mf_spec(),
    script:
        "../scripts/design_mf_round.py"


rule design_mf_audit:
    input:
        points=DESIGN_MF_POINTS,
        blocks=lambda wildcards: design_mf_all_blocks(),
    output:
        audit=DESIGN_MF_AUDIT,
        search=DESIGN_MF_SEARCH,
    log:
        "results/logs/design_mf_audit/design.log",
    benchmark:
        "results/benchmarks/design_mf_audit/design.tsv"
    threads: 1
    params:
        expected=expected_inputs,
        spec=lambda wildcards: design_mf_spec(),
    script:
        "../scripts/design_mf_audit.py"


rule design_front_verified:
    input:
        strip=DESIGN_STRIP_FRONT,
        search=lambda wildcards: [DESIGN_MF_SEARCH] if design_mf_enabled() else [],
        audit=lambda wildcards: [DESIGN_MF_AUDIT] if design_mf_enabled() else [],
        uvlm=lambda wildcards: design_uvlm_targets(),
    output:
        DESIGN_FRONT,
    log:
        "results/logs/design_front_verified/design.log",
    benchmark:
        "results/benchmarks/design_front_verified/design.tsv"
    threads: 1
    params:
        expected=expected_inputs,
        spec=lambda wildcards: design_spec_part("front"),
        mf_spec=lambda wildcards: design_mf_spec(),
    script:
        "../scripts/design_front_verified.py"
