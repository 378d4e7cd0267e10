#!/usr/bin/env bash
# Run every test of the workspace (installs what it needs first: scripts/setup.sh --tests).
# The tests run `python3`; with the venv's bin directory first on PATH that is the venv's python,
# which has OpenSim 4.6 (the system's python3 need not have it, and Debian's may not get it).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${PREDGAIT_VENV:-$root/.venv}"
[[ $venv == /* ]] || venv="$PWD/$venv"
export PREDGAIT_VENV="$venv"
cd "$root"
scripts/setup.sh --tests
export PATH="$venv/bin:$PATH"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --quiet -- -D warnings
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
set +e
cargo test --workspace -- --show-output 2>&1 | tee "$log"
status=${PIPESTATUS[0]}
# The Python package (crates/python + python/predgait): pip builds this checkout with maturin into
# the venv, then pytest runs its tests.
if "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "$root"; then
  "$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests 2>&1 | tee -a "$log"
  pystatus=${PIPESTATUS[0]}
else
  echo "the Python package did not build"
  pystatus=1
fi
((status != 0)) || status=$pystatus
set -e
# One closing line over all test binaries (cargo prints one per binary).
# Tests that skip (a ../shared file absent) print a line starting with SKIP.
# pytest's closing line ("6 passed, 1 skipped in 0.7s") counts too.
awk '/^test result:/ { for (i = 1; i <= NF; i++) { if ($i ~ /^passed;?$/) p += $(i-1); if ($i ~ /^failed;?$/) f += $(i-1); if ($i ~ /^ignored;?$/) g += $(i-1) } }
     /^[0-9]+ (passed|failed|skipped)/ && / in [0-9.]+s/ { for (i = 1; i <= NF; i++) { if ($i ~ /^passed,?$/) p += $(i-1); if ($i ~ /^failed,?$/) f += $(i-1); if ($i ~ /^skipped,?$/) g += $(i-1) } }
     /^SKIP / { s += 1 }
     END { printf "tests: %d passed, %d failed, %d skipped\n", p - s, f, g + s }' "$log"
exit "$status"
