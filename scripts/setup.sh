#!/usr/bin/env bash
# Install what predgait needs on a fresh Debian machine (idempotent):
# a Rust toolchain is expected (cargo); python3 + pip fetch the registry models;
# IPOPT comes from Debian (coinor-libipopt-dev, libopenblas-dev, pkg-config); slurm-wlm, munge and
# chromium serve the study tests; pip's opensim 4.6 the tests against OpenSim itself.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
need_apt=()
command -v python3 >/dev/null || need_apt+=(python3)
python3 -m pip --version >/dev/null 2>&1 || need_apt+=(python3-pip)
command -v cc >/dev/null || need_apt+=(gcc)
# IPOPT 3.11 with MUMPS (predictive simulation), linked via pkg-config.
dpkg -s coinor-libipopt-dev >/dev/null 2>&1 || need_apt+=(coinor-libipopt-dev)
dpkg -s libopenblas-dev >/dev/null 2>&1 || need_apt+=(libopenblas-dev)
command -v pkg-config >/dev/null || need_apt+=(pkg-config)
# The study's integration tests: a single-node Slurm (scripts/slurm-local.sh) and headless Chromium
# rendering the HTML report (~25 s to install together).
dpkg -s slurm-wlm >/dev/null 2>&1 || need_apt+=(slurm-wlm)
dpkg -s munge >/dev/null 2>&1 || need_apt+=(munge)
command -v chromium >/dev/null || need_apt+=(chromium)
if ((${#need_apt[@]})); then
  if [[ $(id -u) -ne 0 ]]; then SUDO=sudo; else SUDO=; fi
  $SUDO apt-get update -qq
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_apt[@]}"
fi
if ! command -v cargo >/dev/null; then
  echo "predgait: cargo (Rust toolchain) is required; install it with rustup" >&2
  exit 1
fi
# OpenSim 4.6's Python package: the tests that load predgait's written models in OpenSim itself
# (they skip without it). ~4 s from PyPI.
python3 -c "import opensim" >/dev/null 2>&1 || python3 -m pip install -q --disable-pip-version-check opensim==4.6
"$root/scripts/fetch-models.sh"
