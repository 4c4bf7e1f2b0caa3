#!/usr/bin/env bash
# Run every benchmark behind docs/performance.md into RESULTS_DIR (one after the other, never two at once),
# then rebuild the page from their JSON files (the .md files are their printout, for reading):
#   bash benchmarks/page/run_all.sh /tmp/bench && python -m benchmarks.page.performance_page /tmp/bench
set -euo pipefail
R="${1:?usage: run_all.sh RESULTS_DIR}"
mkdir -p "$R"
cd "$(dirname "$0")/../.."
for b in pendulum kernels static quadrature; do
  echo "$b start $(date +%T) $(cat /proc/loadavg)" >> "$R/log"
  python -m benchmarks.$b --json "$R/$b.json" > "$R/$b.md" 2> "$R/$b.err"
  echo "$b end $(date +%T) $(cat /proc/loadavg)" >> "$R/log"
done
python -m benchmarks.pendulum --profile ancf24:55:thin:5 --json "$R/profile_ancf24.json" > "$R/profile_ancf24.md"
python -m benchmarks.pendulum --profile crbf12:55:thin:5 --json "$R/profile_crbf12.json" > "$R/profile_crbf12.md"
python benchmarks/page/energy_cmd.py > "$R/energy.txt"
