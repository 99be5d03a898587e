# Stage `sweep`: grid studies, operating_grid and material_sweeps.


rule solve_operating_grid:
    output:
        SHARD,
    log:
        "results/logs/solve_operating_grid/{study}_{chunk}.log",
    benchmark:
        "results/benchmarks/solve_operating_grid/{study}_{chunk}.tsv"
    wildcard_constraints:
        study=studies_of("operating_grid"),
        chunk=r"\d+",
    group:
        "solve"
    params:
        code=code_of("solve_chunk"),
        spec=lambda wildcards: spec(wildcards.study),
        bounds=chunk_range,
    script:
        "../scripts/solve_chunk.py"


rule solve_material_sweeps:
    output:
        SHARD,
    log:
        "results/logs/solve_material_sweeps/{study}_{chunk}.log",
    benchmark:
        "results/benchmarks/solve_material_sweeps/{study}_{chunk}.tsv"
    wildcard_constraints:
        study=studies_of("material_sweeps"),
        chunk=r"\d+",
    group:
        "solve"
    params:
        code=code_of("solve_chunk"),
        spec=lambda wildcards: spec(wildcards.study),
        bounds=chunk_range,
    script:
        "../scripts/solve_chunk.py"


rule merge_sweep:
    input:
        study_shards,
    output:
        CUBE,
    log:
        "results/logs/merge_sweep/{study}.log",
    benchmark:
        "results/benchmarks/merge_sweep/{study}.tsv"
    wildcard_constraints:
        study=studies_of("operating_grid", "material_sweeps"),
    params:
        code=code_of("merge_cube"),
        expected=expected_inputs,
        spec=lambda wildcards: spec(wildcards.study),
    script:
        "../scripts/merge_cube.py"
