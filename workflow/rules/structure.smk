# Stage `structure`: the frequency_response studies (tip response vs drive frequency).


rule solve_frequency_response:
    output:
        SHARD,
    log:
        "results/logs/solve_frequency_response/{study}_{chunk}.log",
    benchmark:
        "results/benchmarks/solve_frequency_response/{study}_{chunk}.tsv"
    wildcard_constraints:
        study=studies_of("frequency_response"),
        chunk=r"\d+",
    group:
        "solve"
    params:
        code=code_of("solve_chunk"),
        spec=lambda wildcards: spec(wildcards.study),
        bounds=chunk_range,
    script:
        "../scripts/solve_chunk.py"


rule merge_frequency_response:
    input:
        study_shards,
    output:
        CUBE,
    log:
        "results/logs/merge_frequency_response/{study}.log",
    benchmark:
        "results/benchmarks/merge_frequency_response/{study}.tsv"
    wildcard_constraints:
        study=studies_of("frequency_response"),
    params:
        code=code_of("merge_cube"),
        expected=expected_inputs,
        spec=lambda wildcards: spec(wildcards.study),
    script:
        "../scripts/merge_cube.py"
