# Local runs on a 2-core workstation; every command of the README runs behind it:
#   snakemake --profile workflow/profiles/default [targets]
#             [--configfile config/config.yaml config/test.yaml]   (the tiny study)
# (or --workflow-profile; Snakemake looks for `profiles/default` beside the Snakefile by
# itself, and this one lives under workflow/, so name it). Threads and resources live here,
# not in config/config.yaml.
cores: 2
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
