#!/usr/bin/env bash
# The main job on the embedded default model (the registry-shipped
# gait9dof18musc): a predictive simulation of its gait (examples/demo-gait9.toml:
# one gait cycle, 25 mesh intervals, PredSim's quasi-random guess, the 2d
# strategy) written to out/demo/ (summary.json, kinematics.mot and
# kinematics.svg, grf.mot, muscles.sto, settings.toml); then the model itself:
# printed, evaluated at its default state, its MTU-length surrogates fitted.
# Extra arguments are passed to `predgait simulate`. Installs only what the demo
# needs (scripts/setup.sh without --tests).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
scripts/setup.sh
cargo build --release --quiet -p predgait
bin=target/release/predgait
$bin simulate --config examples/demo-gait9.toml --speed 1.2 --mesh 25 --out out/demo "$@"
echo "summary: out/demo/summary.json; joint angles: out/demo/kinematics.svg"
echo
$bin model inspect
echo
$bin model eval
echo
$bin model surrogates
