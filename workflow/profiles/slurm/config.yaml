# Snakemake 9 profile: run the study on a Slurm cluster through snakemake-executor-plugin-slurm
# (pinned in environment.lock).   snakemake --profile workflow/profiles/slurm
#
# Site settings come from environment variables, read when the profile is loaded (YTE
# templating, enabled by __use_yte__); an unset variable leaves the key out, and the plugin
# then uses the cluster's default partition and guesses the account:
#   IPMC_SLURM_PARTITION   partition of every job          (sbatch -p)
#   IPMC_SLURM_ACCOUNT     account charged for every job   (sbatch -A; checked with sacctmgr)
#   IPMC_SLURM_MEM_MB      memory of a job's first attempt [MB]      (default 2000)
#   IPMC_SLURM_RUNTIME     wall time of a job's first attempt [min]  (default 60)
#   IPMC_SLURM_GROUP_CORES, IPMC_SLURM_GROUP_MEM_MB   size of one group job (see `cores`)
# The repository, its .venv and results/ must be on a filesystem that the compute nodes mount
# at the same path: every job runs this .venv's Python on the shared files.
# Any key below can also be overridden on the command line, e.g. --jobs 20; note that a
# command-line --default-resources replaces the whole default-resources mapping below.
__use_yte__: true
__definitions__:
  - import os

# One Slurm job per Snakemake job (or per group of jobs, see `groups`), submitted with sbatch.
executor: slurm
# At most this many Slurm jobs queued or running at once.
jobs: 100
# A job that fails (out of memory, wall time, node failure) is resubmitted twice; the
# resources below grow with `attempt` (1, 2, 3), so a retry asks for more.
retries: 2
# Outputs written on a compute node appear late on network filesystems (NFS, Lustre):
# wait up to this many seconds [s] for them before calling a job failed.
latency-wait: 60
# Keep going with independent jobs when one fails; the failed chunk is retried above.
keep-going: true
rerun-incomplete: true
printshellcmds: true

default-resources:
  # Memory [MB] and wall time [min] of every job; doubled and tripled on the retries.
  mem_mb: ?f'{os.environ.get("IPMC_SLURM_MEM_MB", "2000")} * attempt'
  runtime: ?f'{os.environ.get("IPMC_SLURM_RUNTIME", "60")} * attempt'
  # Scratch space on the node [MB]: Snakemake's default.
  disk_mb: max(2 * input.size_mb, 1000)
  ?if os.environ.get("IPMC_SLURM_PARTITION"):
    slurm_partition: ?repr(os.environ["IPMC_SLURM_PARTITION"])
  ?if os.environ.get("IPMC_SLURM_ACCOUNT"):
    slurm_account: ?repr(os.environ["IPMC_SLURM_ACCOUNT"])

# Per-rule resources, Python expressions in `attempt` (and `input`, `threads`); they override
# default-resources. One entry per rule of workflow/rules/*.smk.
set-resources:
  # One chunk of a study solved: vectorised numpy over the chunk's points (chunk_size in the
  # config sets the points per job), a few hundred MB.
  solve_frequency_response: &solve
    mem_mb: 2000 * attempt
    runtime: 30 * attempt
  solve_operating_grid: *solve
  solve_material_sweeps: *solve
  solve_monte_carlo: *solve
  # A merge opens the shards lazily (dask chunks) and streams them into the cube, so its
  # memory does not grow with the cube; its wall time does (I/O: ~1 min per GB, generously).
  merge_frequency_response: &merge
    mem_mb: 4000 * attempt
    runtime: max(30, int(input.size_mb / 1000 * 2)) * attempt
  merge_sweep: *merge
  merge_monte_carlo: *merge
  # One block of UVLM runs of the fidelity stage (fidelity.points_per_job points, 8 by
  # default; PteraSoftware with vtk, pyvista and numba loaded, one numba thread): about 3 s of
  # start-up plus 1.5-3.4 s per point at the defaults; an empty numba cache on a node adds
  # ~30 s of compilation once (the cache, ~/.cache/ipmc/numba, is shared through the home
  # directory).
  fidelity_uvlm: &uvlm
    mem_mb: 2000 * attempt
    runtime: 10 * attempt
  # The species' operating points at UVLM fidelity (fidelity.operating_points: 2 points by
  # default), the same kind of job.
  fidelity_points: *uvlm

# The chunked fan-out mapped to Slurm jobs. The chunk rules are in group `solve`
# (workflow/rules/*.smk); here every 8 independent chunk jobs are packed into one Slurm job
# (one sbatch, one queue wait, one Snakemake start-up). Raise the number when chunks take
# seconds, lower it (down to 1) when they take hours. The merges (one per study) form group
# `merge`, up to 4 per Slurm job. The fidelity stage's UVLM jobs (rules fidelity_uvlm,
# points_per_job design points each, and fidelity_points; tens of seconds) are in group
# `uvlm`, 16 per Slurm job (two layers of 8 on the default 8-core group width). An
# alternative for many long chunks is Slurm job arrays (slurm-array-jobs:
# solve_monte_carlo,...), which do not combine with groups.
groups:
  merge_frequency_response: merge
  merge_sweep: merge
  merge_monte_carlo: merge
group-components:
  solve: 8
  merge: 4
  uvlm: 16
# The width of one group job, i.e. what one Slurm job of the group may use: cores and memory
# [MB]. Snakemake stacks the group's jobs in layers that fit this width, asks Slurm for the
# widest layer and for the sum of the layers' runtimes, and runs the layers one after the
# other inside the job. (These limits are "local" in Snakemake's resource scopes: they bound
# one group job, not the whole workflow.)
#   IPMC_SLURM_GROUP_CORES  (default 8)   IPMC_SLURM_GROUP_MEM_MB  (default 16000)
cores: ?int(os.environ.get("IPMC_SLURM_GROUP_CORES", "8"))
resources:
  mem_mb: ?int(os.environ.get("IPMC_SLURM_GROUP_MEM_MB", "16000"))

# Executor options (snakemake --help, section "slurm executor settings").
# First status query this many seconds [s] after submission; afterwards the plugin backs off
# by 10 s per unchanged poll, up to 180 s. Keep it at 40 or more on a shared cluster.
slurm-init-seconds-before-status-checks: 40
# Slurm's log of every job (also successful ones) under .snakemake/slurm_logs/.
slurm-keep-successful-logs: true
