#!/usr/bin/env bash
# MUMPS's statistics (delayed pivots, flops, time per phase) for a command that solves with
# IPOPT on Debian's MUMPS: builds scripts/bench/mumps_stats/mumps_stats.c into a temporary
# folder and runs the command with it preloaded. The figures go to stderr at the end, one line
# per analysis (one per IPOPT solve) and the totals. Needs gcc and Debian's MUMPS headers
# (libmumps-headers-dev, installed with libmumps-seq-dev). E.g., the table of "The 2D fine
# stage's KKT systems without MUMPS's delayed pivots" in docs/benchmarks.md:
#
#   scripts/bench/mumps_stats.sh target/release/predgait simulate --model M --config C \
#     --speed 1.124 --guess OUT/mesh-25 --mesh 100 --out DIR --quiet
#
# MUMPS_STATS_ICNTL="12=2" sets MUMPS's ICNTL entries before each analysis (an experiment).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
[[ $# -gt 0 ]] || { echo "usage: $0 COMMAND [ARGS...]" >&2; exit 2; }
build="$(mktemp -d)"
trap 'rm -rf "$build"' EXIT
gcc -O2 -Wall -shared -fPIC -o "$build/mumps_stats.so" "$here/mumps_stats/mumps_stats.c" -ldl
LD_PRELOAD="$build/mumps_stats.so${LD_PRELOAD:+:$LD_PRELOAD}" "$@"
