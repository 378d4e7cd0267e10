#!/usr/bin/env bash
# predgait on OpenSim Moco's example2DWalking model (../shared/data/moco2d/2D_gait.osim) at
# 1.2 m/s from the quasi-random guess, beside Moco's own solve (scripts/bench/moco_example2d.py);
# prints a markdown table for docs/benchmarks.md. Needs the release binary and ../shared.
#
#   cargo build --release -p predgait && scripts/bench/moco_predgait.sh [OUT_DIR]
#
# The model's lumbarAct CoordinateActuator (control = torque in [-150, 150] N m) is written as an
# ActivationCoordinateActuator (excitation in [-1, 1], optimal_force 150 N m, PredSim's 0.035 s
# activation time constant) into OUT_DIR: predgait refuses a CoordinateActuator.
# Rows: the full cycle on 100 intervals (examples/moco-2d-walking.toml), Moco's own problem size
# (a half cycle on 50 intervals), and the full cycle with the README demo's contact stiffness
# (2.6e6 N/m² instead of the model's 3,067,776). Each IPOPT solve (each stage) has
# `ipopt.time_limit` = 300 s (BENCH_TIME_LIMIT), so a stage lost in a poor basin shows as such.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
shared="$root/../shared"
exe="$root/target/release/predgait"
out="${1:-$root/out/bench-moco}"
limit="${BENCH_TIME_LIMIT:-300}"
export SCOTCH_PTHREAD_NUMBER=1
[[ -x $exe ]] || { echo "build first: cargo build --release -p predgait" >&2; exit 2; }
src="$shared/data/moco2d/2D_gait.osim"
[[ -f $src ]] || { echo "SKIP: $src not found" >&2; exit 0; }
mkdir -p "$out"
model="$out/2D_gait_activation_lumbar.osim"
python3 - "$src" "$model" <<'EOF_PY'
import re, sys
src, dst = sys.argv[1:]
text = open(src).read()
block = re.search(r'<CoordinateActuator name="lumbarAct">.*?</CoordinateActuator>', text, re.S)
if block is None:
    sys.exit(f"{src}: no CoordinateActuator 'lumbarAct'")
replacement = """<ActivationCoordinateActuator name="lumbarAct">
				<min_control>-1</min_control>
				<max_control>1</max_control>
				<coordinate>lumbar</coordinate>
				<optimal_force>150</optimal_force>
				<activation_time_constant>0.035</activation_time_constant>
				<default_activation>0</default_activation>
			</ActivationCoordinateActuator>"""
open(dst, "w").write(text[: block.start()] + replacement + text[block.end() :])
EOF_PY

echo "| problem | intervals | iterations per stage | wall (s) | CPU (s) | status | objective | cycle (s) | stride (m) | stance r/l (%) |"
echo "|---|---:|---|---:|---:|---|---:|---:|---:|---|"
run() { # name label config mesh
  local dir="$out/$1"
  rm -rf "$dir"
  /usr/bin/time -f "%e %U %S" -o "$dir.time" "$exe" simulate --model "$model" --config "$3" --speed 1.2 --mesh "$4" \
    --out "$dir" --quiet >"$dir.log" 2>&1 || true
  python3 - "$dir/summary.json" "$dir.time" "$2" "$4" <<'EOF_PY'
import json, sys
path, timing, label, mesh = sys.argv[1:]
wall, user, system = map(float, open(timing).read().split()[-3:])
try:
    s = json.load(open(path))
except OSError:
    print(f"| {label} | {mesh} | — | {wall:.1f} | {user + system:.1f} | no summary (see the log) | — | — | — | — |")
    sys.exit()
stages = [st["iterations"] for st in s.get("mesh_continuation", [])]
if not s["status"].endswith("not solved)"):
    stages.append(s["iterations"])
st = s.get("stance_percent") or {}
print(f"| {label} | {mesh} | {' + '.join(map(str, stages))} | {wall:.1f} | {user + system:.1f} | {s['status']} | "
      f"{s['objective']:.3f} | {s['gait_cycle_duration']:.3f} | {s['stride_length']:.3f} | {st.get('r', '—')}/{st.get('l', '—')} |")
EOF_PY
}
config() { # name sed-expressions... -> a copy of examples/moco-2d-walking.toml with the time limit
  local f="$out/$1.toml"
  shift
  sed -e "s/^strategy = .*/&\ntime_limit = $limit/" "$@" "$root/examples/moco-2d-walking.toml" >"$f"
  echo "$f"
}
run full "full cycle" "$(config full -e '')" 100
run half "half cycle" "$(config half -e 's/^gait_cycle = .*/gait_cycle = "half"/' \
  -e 's/^final_time_bounds = .*/final_time_bounds = [0.45, 0.9]/')" 50
run full-stiffness "full cycle, contact stiffness 2.6e6" "$(config full-stiffness -e 's/^\[ipopt\]/[contact]\nstiffness = 2.6e6\n\n&/')" 100
