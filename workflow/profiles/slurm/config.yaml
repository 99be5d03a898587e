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

# Per-rule resources, Python expressions in `attempt` (and `input`, `threads`).
set-resources:
  # One chunk of the design solved: vectorised numpy over the chunk's points, small.
  solve_chunk:
    mem_mb: 2000 * attempt
    runtime: 30 * attempt
  # The merge opens the shards lazily (dask chunks) and streams them into one cube, so its
  # memory does not grow with the cube; the wall time does (I/O bound).
  merge_cube:
    mem_mb: 4000 * attempt
    runtime: max(30, int(input.size_mb / 100)) * attempt

# The chunked fan-out mapped to Slurm jobs: the chunk jobs form group `chunks`, and every
# 8 independent chunk jobs are packed into one Slurm job (one sbatch, one queue wait, one
# Snakemake start-up), run one after the other inside it. Raise the number when chunks are
# seconds long, lower it (down to 1) when they are hours long. An alternative for many
# long chunks is job arrays (slurm-array-jobs: solve_chunk), which do not combine with groups.
groups:
  solve_chunk: chunks
group-components:
  chunks: 8

# Executor options (snakemake --help, section "slurm executor settings").
# First status query this many seconds [s] after submission; afterwards the plugin backs off
# by 10 s per unchanged poll, up to 180 s. Keep it at 40 or more on a shared cluster.
slurm-init-seconds-before-status-checks: 40
# Slurm's log of every job (also successful ones) under .snakemake/slurm_logs/.
slurm-keep-successful-logs: true
