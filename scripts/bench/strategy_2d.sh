#!/usr/bin/env bash
# The 2D problems by solve strategy: PredSim's (limited-memory Hessian on the 100 intervals) and
# predgait's "2d" (10 intervals limited-memory, a half cycle from the quasi-random guess; 25
# exact; 100 exact), with PredSim's 2D CP
# settings (examples/predsim-cp-2d.toml), one solve at a time; prints a markdown table for
# docs/benchmarks.md. Needs the release binary and ../shared.
#
#   cargo build --release -p predgait && scripts/bench/strategy_2d.sh [OUT_DIR]
#
# BENCH_STRATEGIES (default "predsim 2d-full 2d") picks the strategies' rows, e.g. "2d".
#
# Each IPOPT solve (each stage) has `ipopt.time_limit` = 600 s (BENCH_TIME_LIMIT), so a solve lost
# in a poor basin shows as such in the table instead of holding the bench up.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
out="${1:-$root/out/bench-strategy-2d}"
limit="${BENCH_TIME_LIMIT:-600}"
strategies=" ${BENCH_STRATEGIES:-predsim 2d-full 2d} "
bench_inputs "$shared/models/cp/BCN_CP1_PredSim.osim"
mkdir -p "$out"
bcn="$shared/models/cp/BCN_CP1_PredSim.osim"
ik="$shared/data/cp/BCN_CP1/CP1_T0_10_IK_adjusted.mot"
g1018="$shared/models/predsim/gait1018.osim"

config() { # strategy (2d-full: 2d with the quasi-random guess's stages on the full cycle) -> config file
  local f="$out/$1.toml" name="${1%-full}" extra=""
  [[ $1 == *-full ]] && extra="\nquasi_random_half_cycle = false"
  sed -e "s/^strategy = .*/strategy = \"$name\"\ntime_limit = $limit$extra/" "$root/examples/predsim-cp-2d.toml" >"$f"
  echo "$f"
}

echo "| problem | guess | strategy | iterations per stage | wall (s) | status | objective |"
echo "|---|---|---|---|---:|---|---:|"
run() { # label model speed guess guess-label strategy
  [[ $strategies == *" $6 "* ]] || return 0
  local dir="$out/$1-$6"
  rm -rf "$dir"
  local t0 t1
  t0=$(date +%s.%N)
  "$exe" simulate --model "$2" --config "$(config "$6")" --speed "$3" --guess "$4" --out "$dir" --quiet \
    >"$dir.log" 2>&1 || true
  t1=$(date +%s.%N)
  PYTHONPATH="$root/scripts/bench" python3 - "$dir/summary.json" "$1" "$5" "$6" "$t0" "$t1" <<'EOF'
import sys
from summary_row import iterations_per_stage, read
path, label, guess, strategy, t0, t1 = sys.argv[1:]
s = read(path)
if s is None:
    print(f"| {label} | {guess} | {strategy} | — | {float(t1) - float(t0):.1f} | no summary (see the log) | — |")
    sys.exit()
its = iterations_per_stage(s)
print(f"| {label} | {guess} | {strategy} | {its} | {float(t1) - float(t0):.1f} | {s['status']} | {s['objective']:.3f} |")
EOF
}
run "BCN_CP1" "$bcn" 1.124 "$ik" "child's IK" predsim
run "BCN_CP1" "$bcn" 1.124 "$ik" "child's IK" 2d
run "BCN_CP1-qr" "$bcn" 1.124 quasi-random "quasi-random" predsim
run "BCN_CP1-qr" "$bcn" 1.124 quasi-random "quasi-random" 2d
run "gait1018" "$g1018" 1.2 quasi-random "quasi-random" predsim
run "gait1018" "$g1018" 1.2 quasi-random "quasi-random" 2d-full
run "gait1018" "$g1018" 1.2 quasi-random "quasi-random" 2d
