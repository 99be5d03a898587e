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
# grows with the load of other work (printed before and after), the CPU time much less. Then
# the CPU and wall time per rule, from the last line of every job's log.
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
# Where the time went: each job's log ends with its own CPU and wall time
# (ipmc.stages.common.RESOURCES), summed here per rule, largest CPU first.
PYTHON=${PYTHON:-.venv/bin/python}
"$PYTHON" - "$dir/results/logs" <<'PY'
import sys
from pathlib import Path

from ipmc.stages.common import read_resources

rules = {}
for log in Path(sys.argv[1]).glob("*/*.log"):
    lines = log.read_text(errors="replace").splitlines()
    found = read_resources(lines[-1]) if lines else None
    if found is not None:
        r = rules.setdefault(log.parent.name, {"jobs": 0, "cpu": 0.0, "wall": 0.0, "longest": 0.0})
        r["jobs"] += 1
        r["cpu"] += found["cpu"]
        r["wall"] += found["wall"]
        r["longest"] = max(r["longest"], found["wall"])
total = sum(r["cpu"] for r in rules.values())
print(f"per rule (job logs): {total:.0f} s CPU in {sum(r['jobs'] for r in rules.values())} jobs")
for name, r in sorted(rules.items(), key=lambda kv: -kv[1]["cpu"]):
    print(
        f"  {name:<26} {r['jobs']:>3} jobs {r['cpu']:>8.1f} s CPU {r['wall']:>8.1f} s wall"
        f" (longest job {r['longest']:.1f} s)"
    )
PY
