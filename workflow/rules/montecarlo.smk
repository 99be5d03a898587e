# Stage `montecarlo`: sampled uncertain inputs on a grid of operating conditions.


rule solve_monte_carlo:
    output:
        SHARD,
    log:
        "results/logs/solve_monte_carlo/{study}_{chunk}.log",
    benchmark:
        "results/benchmarks/solve_monte_carlo/{study}_{chunk}.tsv"
    wildcard_constraints:
        study=studies_of("monte_carlo"),
        chunk=r"\d+",
    group:
        "solve"
    params:
        code=code_of("solve_chunk"),
        spec=lambda wildcards: spec(wildcards.study),
        bounds=chunk_range,
    script:
        "../scripts/solve_chunk.py"


rule merge_monte_carlo:
    input:
        study_shards,
    output:
        CUBE,
    log:
        "results/logs/merge_monte_carlo/{study}.log",
    benchmark:
        "results/benchmarks/merge_monte_carlo/{study}.tsv"
    wildcard_constraints:
        study=studies_of("monte_carlo"),
    params:
        code=code_of("merge_cube"),
        expected=expected_inputs,
        spec=lambda wildcards: spec(wildcards.study),
    script:
        "../scripts/merge_cube.py"
