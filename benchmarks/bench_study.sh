#!/usr/bin/env bash
# Wall and CPU time of a whole study with every stage, as `make study` runs it (snakemake -j2
# behind workflow/profiles/default), in a fresh temporary directory (never results/).
#
#   benchmarks/bench_study.sh                                      # the default study
#   benchmarks/bench_study.sh config/config.yaml config/test.yaml  # the tiny study of the tests
#
# The arguments are the --configfile list (default: config/config.yaml). The .venv must exist
# (`make env`); its build is not timed. CPU time is that of every job (user + system of the
# snakemake process and its children, by /usr/bin/time); on a shared machine the wall time
# grows with the load of other work (printed before and after), the CPU time much less.
set -euo pipefail
cd "$(dirname "$0")/.."
SNAKEMAKE=${SNAKEMAKE:-.venv/bin/snakemake}
JOBS=${JOBS:-2}
CONFIGS=("$@")
[ ${#CONFIGS[@]} -gt 0 ] || CONFIGS=(config/config.yaml)
dir=$(mktemp -d "${TMPDIR:-/tmp}/bench_study.XXXXXX")
trap 'rm -rf "$dir"' EXIT

echo "# bench_study: --configfile ${CONFIGS[*]}, -j$JOBS, $(nproc) cores, $(date -u +%Y-%m-%dT%H:%MZ), commit $(git rev-parse --short HEAD)"
echo "# load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
/usr/bin/time -f "%e %U %S" -o "$dir/time" "$SNAKEMAKE" -j"$JOBS" --snakefile Snakefile \
    --directory "$dir" --configfile "${CONFIGS[@]}" --workflow-profile workflow/profiles/default \
    >"$dir/log" 2>&1 || { tail -n 40 "$dir/log"; exit 1; }
echo "# load average after:  $(cut -d' ' -f1-3 /proc/loadavg)"
read -r wall user sys <"$dir/time"
steps=$(grep -Eo '[0-9]+ of [0-9]+ steps \(100%\) done' "$dir/log" | tail -n 1 | cut -d' ' -f3)
awk -v w="$wall" -v u="$user" -v s="$sys" -v n="${steps:-?}" 'BEGIN {
    printf "whole study: %.0f s wall (%.1f min), %.0f s CPU (%.0f s user + %.0f s system), %s jobs\n",
        w, w / 60, u + s, u, s, n
}'
