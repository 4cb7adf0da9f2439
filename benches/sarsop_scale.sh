#!/usr/bin/env bash
# SARSOP against `mcvi solve` on the same .pomdp files at the same CPU-time limits (SARSOP's --timeout counts CPU time; ours with --cpu-time), one run at a time:
# bounds at b0 (SARSOP's own; ours from the solver and from `--evaluate` simulations) and the peak
# resident memory of the whole process (reading included) from /usr/bin/time -v.
#
# Usage: benches/sarsop_scale.sh POMDPSOL MCVI OUT_TSV SECONDS_LIST FILE...
#   POMDPSOL      SARSOP's solver, built by /work/shared/tools/sarsop/build.sh (outside this repository)
#   MCVI          target/release/mcvi (cargo build --release -p mcvi-solver --features cli --bin mcvi)
#   SECONDS_LIST  time limits, comma-separated, e.g. 10,60
# Env: EVALUATE (episodes for --evaluate, default 10000), THREADS (mcvi threads, default 1: SARSOP
# uses one core). Each row: file states solver seconds lower upper eval_mean eval_ci95 peak_kb wall_s.
set -euo pipefail
pomdpsol=${1:?POMDPSOL}; mcvi=${2:?MCVI}; out=${3:?OUT_TSV}; limits=${4:?SECONDS_LIST}; shift 4
evaluate=${EVALUATE:-10000}; threads=${THREADS:-1}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
[ -s "$out" ] || printf 'file\tstates\tsolver\tseconds\tlower\tupper\teval_mean\teval_ci95\tpeak_kb\twall_s\n' >"$out"
peak() { awk -F': ' '/Maximum resident set size/ {print $2}' "$1"; }
wall() { awk -F': ' '/Elapsed \(wall clock\)/ {n=split($2,p,":"); s=0; for(i=1;i<=n;i++) s=s*60+p[i]; print s}' "$1"; }
for file in "$@"; do
  name=$(basename "$file")
  states=$("$mcvi" info "$file" | sed -E 's/.*: ([0-9]+) states.*/\1/')
  IFS=, read -ra secs <<<"$limits"
  for t in "${secs[@]}"; do
    # SARSOP: the last row of its final table is "time trials backups lower upper precision ...".
    /usr/bin/time -v "$pomdpsol" --timeout "$t" --output "$work/out.policy" "$file" >"$work/s.log" 2>"$work/s.time" || true
    row=$(awk '/SARSOP finishing/ {f=1} f && $1 ~ /^[0-9.]+$/ && NF >= 8 {last=$0} END {print last}' "$work/s.log")
    read -r _ _ _ lb ub _ <<<"$row"
    printf '%s\t%s\tsarsop\t%s\t%s\t%s\t\t\t%s\t%s\n' "$name" "$states" "$t" "${lb:-}" "${ub:-}" \
      "$(peak "$work/s.time")" "$(wall "$work/s.time")" >>"$out"
    /usr/bin/time -v "$mcvi" solve "$file" --seconds "$t" --cpu-time --threads "$threads" --evaluate "$evaluate" --json \
      >"$work/m.json" 2>"$work/m.time" || true
    python3 - "$work/m.json" "$name" "$states" "$t" "$(peak "$work/m.time")" "$(wall "$work/m.time")" >>"$out" <<'EOF'
import json, sys
path, name, states, t, peak, wall = sys.argv[1:]
try:
    r = json.load(open(path))
except Exception:
    r = {}
f = lambda k: "" if k not in r else f"{r[k]:.4f}"
print("\t".join([name, states, "mcvi", t, f("lower_bound"), f("upper_bound"), f("value_mean"), f("value_ci95"), peak, wall]))
EOF
    tail -n 2 "$out" >&2
  done
done
