#!/usr/bin/env bash
# How far the quasi-random guess's optimum depends on its start: the `2d` strategy
# (examples/predsim-cp-2d.toml) from the quasi-random guess of BCN_CP1 (1.124 m/s) and gait1018
# (1.2 m/s), its cycle duration (`guess_final_time`, PredSim's rule by speed) multiplied by
# 1 + ε for each ε of BENCH_EPSILONS. ε = 0 is the unperturbed guess, solved on the path of
# scripts/bench/strategy_2d.sh. Prints a markdown table for docs/benchmarks.md. Needs the
# release binary and ../shared.
#
#   cargo build --release -p predgait && scripts/bench/qr_draws.sh [OUT_DIR]
#
# BENCH_EPSILONS (default "0 1e-9 -1e-9 1e-6 -1e-6"); BENCH_PROBLEMS (default "BCN_CP1 gait1018");
# BENCH_JOBS (default 1): solves run at once. With more than one the wall times are not
# benchmarks (the table says so); the iterations and objectives are the same as alone.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
out="${1:-$root/out/bench-qr-draws}"
epsilons="${BENCH_EPSILONS:-0 1e-9 -1e-9 1e-6 -1e-6}"
problems="${BENCH_PROBLEMS:-BCN_CP1 gait1018}"
jobs="${BENCH_JOBS:-1}"
bench_inputs "$shared/models/cp/BCN_CP1_PredSim.osim"
mkdir -p "$out"

model_of() { case $1 in BCN_CP1) echo "$shared/models/cp/BCN_CP1_PredSim.osim" ;; gait1018) echo "$shared/models/predsim/gait1018.osim" ;; *) echo "unknown problem $1" >&2; exit 2 ;; esac; }
speed_of() { case $1 in BCN_CP1) echo 1.124 ;; gait1018) echo 1.2 ;; esac; }

solve() { # problem epsilon -> OUT/problem_eps/ (summary.json, wall.txt)
  local dir="$out/$1_$2" speed tf cfg t0 t1
  speed="$(speed_of "$1")"
  # PredSim's full-cycle duration by speed (predgait_ocp::setup::quasi_random_final_time) × (1 + ε).
  tf="$(python3 -c "import sys; v, e = float(sys.argv[1]), float(sys.argv[2]); t = min(max(0.70 - 0.35 * (v - 0.73) / 2.0, 0.35), 0.70); print(repr(2.0 * t * (1.0 + e)))" "$speed" "$2")"
  cfg="$out/$1_$2.toml"
  sed -e "s/^\[simulation\]$/[simulation]\nguess_final_time = $tf/" "$root/examples/predsim-cp-2d.toml" >"$cfg"
  rm -rf "$dir"
  t0=$(date +%s.%N)
  "$exe" simulate --model "$(model_of "$1")" --config "$cfg" --speed "$speed" --guess quasi-random --out "$dir" --quiet \
    >"$dir.log" 2>&1 || true
  t1=$(date +%s.%N)
  mkdir -p "$dir"
  python3 -c "import sys; print(float(sys.argv[2]) - float(sys.argv[1]))" "$t0" "$t1" >"$dir/wall.txt"
  echo "$tf" >"$dir/guess_final_time.txt"
}

running=0
for p in $problems; do
  for e in $epsilons; do
    solve "$p" "$e" &
    running=$((running + 1))
    if ((running >= jobs)); then
      wait -n
      running=$((running - 1))
    fi
  done
done
wait

[[ $jobs -gt 1 ]] && echo "($jobs solves at a time: the wall times are not benchmarks.)" && echo
echo "| problem | ε | guess_final_time (s) | iterations per stage | wall (s) | status | objective | cycle (s) |"
echo "|---|---:|---:|---|---:|---|---:|---:|"
for p in $problems; do
  for e in $epsilons; do
    PYTHONPATH="$root/scripts/bench" python3 - "$out/${p}_$e" "$p" "$e" <<'EOF'
import sys
from summary_row import iterations_per_stage, read
d, problem, eps = sys.argv[1:]
wall = float(open(f"{d}/wall.txt").read())
tf = float(open(f"{d}/guess_final_time.txt").read())
s = read(f"{d}/summary.json")
if s is None:
    print(f"| {problem} | {eps} | {tf:.11g} | — | {wall:.1f} | no summary (see the log) | — | — |")
    sys.exit()
its = iterations_per_stage(s)
print(f"| {problem} | {eps} | {tf:.11g} | {its} | {wall:.1f} | {s['status']} | {s['objective']:.3f} | {s['gait_cycle_duration']:.3f} |")
EOF
  done
done
