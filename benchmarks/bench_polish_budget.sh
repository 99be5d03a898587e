#!/usr/bin/env bash
# The polishing budget against the answer: the default study's towed front polished with the
# budget of config/config.yaml and with twice its samples (refine_n_local and converge_n_local
# doubled), from the same candidates, in a fresh temporary directory (never results/).
#
#   benchmarks/bench_polish_budget.sh
#
# Runs the design sample's chunks once (snakemake -j2, results/design/candidates.nc), copies the
# run, polishes the towed front in both copies at once (one core each), then prints each front's
# size, net lift, power range, hypervolume and job CPU time (benchmarks/compare_fronts.py).
set -euo pipefail
cd "$(dirname "$0")/.."
SNAKEMAKE=${SNAKEMAKE:-.venv/bin/snakemake}
PYTHON=${PYTHON:-.venv/bin/python}
dir=$(mktemp -d "${TMPDIR:-/tmp}/bench_polish.XXXXXX")
trap 'rm -rf "$dir"' EXIT
run() {  # run DIR CONFIGS... TARGET
    local where=$1 target=${*: -1}
    "$SNAKEMAKE" -j"${JOBS:-1}" --snakefile Snakefile --directory "$where" \
        --configfile "${@:2:$#-2}" --workflow-profile workflow/profiles/default "$target" \
        >"$where.log" 2>&1 || { tail -n 40 "$where.log"; exit 1; }
}
echo "# bench_polish_budget: commit $(git rev-parse --short HEAD), $(nproc) cores, load before $(cut -d' ' -f1-3 /proc/loadavg)"
mkdir -p "$dir/default"
JOBS=2 run "$dir/default" config/config.yaml results/design/candidates.nc
cp -a "$dir/default" "$dir/double"
"$PYTHON" - "$dir/double.yaml" <<'PY'
import sys

import yaml

polish = yaml.safe_load(open("config/config.yaml"))["design"]["polish"]
double = {k: 2 * polish[k] for k in ("refine_n_local", "converge_n_local")}
yaml.safe_dump({"design": {"polish": double}}, open(sys.argv[1], "w"))
print("# budgets: config.yaml", {k: polish[k] for k in double}, "| doubled", double)
PY
front=results/design/fronts/towed.nc
log=results/logs/design_polish/design_towed.log
run "$dir/default" config/config.yaml "$front" &
first=$!
run "$dir/double" config/config.yaml "$dir/double.yaml" "$front" &
second=$!
wait "$first"
wait "$second"
echo "# load after $(cut -d' ' -f1-3 /proc/loadavg)"
"$PYTHON" benchmarks/compare_fronts.py "config.yaml=$dir/default/$front:$dir/default/$log" \
    "doubled=$dir/double/$front:$dir/double/$log"
