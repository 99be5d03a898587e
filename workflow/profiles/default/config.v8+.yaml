# Local runs on a 2-core workstation; every command of the README runs behind it:
#   snakemake --profile workflow/profiles/default [targets]
#             [--configfile config/config.yaml config/test.yaml]   (the tiny study)
# (or --workflow-profile; Snakemake looks for `profiles/default` beside the Snakefile by
# itself, and this one lives under workflow/, so name it). Threads and resources live here,
# not in config/config.yaml.
cores: 2
# Greedy job selection: Snakemake's default (ilp) solves a linear program with CBC, in a
# subprocess, at every scheduling round; with two cores it has little to choose, and in the
# default study it was most of the snakemake process's own CPU (py-spy of a run: 100 of 150
# busy samples of the main thread in pulp/CBC). The tiny study's four cubes (12 jobs,
# `snakemake --configfile config/config.yaml config/test.yaml --scheduler ilp|greedy
# results/cubes/{operating_grid,monte_carlo,frequency_response,material_sweeps}.nc`, load ~5):
# 40 s wall with ilp, 33 s with greedy; the whole study: benchmarks/bench_study.sh.
scheduler: greedy
printshellcmds: true
show-failed-logs: true
# A run killed mid-way leaves its running jobs marked incomplete: recompute those, keep the rest
# (`snakemake --unlock`, then the same command). Safe: ipmc.study.io renames a file into place
# only when it is whole and sealed, so an "incomplete" output is at worst recomputed.
rerun-incomplete: true
latency-wait: 5
default-resources:
  mem_mb: 1000
  runtime: 10
set-threads:
  solve_frequency_response: 1
  solve_operating_grid: 1
  solve_material_sweeps: 1
  solve_monte_carlo: 1
  merge_frequency_response: 1
  merge_sweep: 1
  merge_monte_carlo: 1
  design_chunk: 1
  design_merge: 1
  design_sample: 1
  design_polish: 1
  design_lowest_voltage: 1
  design_front: 1
  design_uvlm: 1
  design_uvlm_merge: 1
  # one UVLM run per job, numba pinned to one thread: two single-thread jobs use the 2 cores
  # better than one two-thread job (docs/model.md sec. 6.8)
  fidelity_uvlm: 1
