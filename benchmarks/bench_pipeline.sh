#!/usr/bin/env bash
# Wall time of a whole study (default: config/config.yaml, all four studies, both methods)
# with `snakemake -j1` and `-j2`, and the speed-up of its fan-out stage (the chunk jobs).
#
#   benchmarks/bench_pipeline.sh [configfile]
#
# Each run goes to a fresh temporary directory (never results/). A run has two invocations:
# the fan-out (`--until` the solve rules: every chunk job) and then the merge of the cubes;
# each includes Snakemake's own start-up (~3 s). The speed-up is fan-out(-j1) / fan-out(-j2);
# on a shared machine it is only meaningful when the load average stays near 0 (printed).
# Targets (issue 5): the whole study < 10 min with -j2; fan-out speed-up >= 1.6.
set -euo pipefail
cd "$(dirname "$0")/.."
SNAKEMAKE=${SNAKEMAKE:-.venv/bin/snakemake}
CONFIG=${1:-config/config.yaml}
SOLVE_RULES=(solve_frequency_response solve_operating_grid solve_material_sweeps solve_monte_carlo)

now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }

run() {  # run <jobs> -> prints "<fan-out s> <merge s> <total s> <chunk jobs>"
    local jobs=$1 dir t0 t1 t2 n
    dir=$(mktemp -d "${TMPDIR:-/tmp}/bench_pipeline.XXXXXX")
    local args=(--snakefile Snakefile --directory "$dir" --configfile "$CONFIG"
                --workflow-profile workflow/profiles/default --quiet all)
    t0=$(now)
    "$SNAKEMAKE" -j"$jobs" "${args[@]}" --until "${SOLVE_RULES[@]}" >"$dir/fanout.out" 2>&1
    t1=$(now)
    "$SNAKEMAKE" -j"$jobs" "${args[@]}" >"$dir/merge.out" 2>&1
    t2=$(now)
    n=$(find "$dir/results/shards" -name '[0-9]*.nc' | wc -l)
    echo "$(elapsed "$t0" "$t1") $(elapsed "$t1" "$t2") $(elapsed "$t0" "$t2") $n"
    rm -rf "$dir"
}

echo "# bench_pipeline: $CONFIG on $(nproc) cores, $(date -u +%Y-%m-%dT%H:%MZ)"
echo "# load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
awk '$1 > 0.5 { print "# WARNING: the machine is busy; other work inflates the times (and the speed-up)" }' /proc/loadavg
read -r f1 m1 w1 n1 < <(run 1)
read -r f2 m2 w2 n2 < <(run 2)
echo "# load average after:  $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| jobs | fan-out [s] | merge [s] | total wall [s] | chunk jobs |"
echo "|---|---|---|---|---|"
echo "| -j1 | $f1 | $m1 | $w1 | $n1 |"
echo "| -j2 | $f2 | $m2 | $w2 | $n2 |"
echo
awk -v a="$f1" -v b="$f2" -v w="$w2" 'BEGIN {
    s = a / b
    printf "fan-out speed-up -j2 over -j1: %.2f (target >= 1.6: %s)\n", s, (s >= 1.6 ? "met" : "NOT met")
    printf "whole study with -j2: %.1f min (target < 10 min: %s)\n", w / 60, (w < 600 ? "met" : "NOT met")
}'
