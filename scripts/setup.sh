#!/usr/bin/env bash
# Install what predgait needs on a fresh Debian machine (idempotent; apt only for what is missing,
# through sudo when not root).
#
#   scripts/setup.sh          what the demo (scripts/run.sh) needs: gcc, pkg-config, IPOPT from
#                             Debian (coinor-libipopt-dev, libopenblas-dev), python3 + python3-venv,
#                             a Python virtual environment with pip, and the registry models
#                             (scripts/fetch-models.sh) in models/registry/.
#   scripts/setup.sh --tests  also what the tests (scripts/test.sh) need: slurm-wlm, munge and
#                             chromium from Debian, OpenSim 4.6's Python package, pytest and pandas in the
#                             venv.
#
# The venv lives at ${PREDGAIT_VENV:-<project>/.venv} (ignored by git): pip never touches the
# system's python3 (Debian's refuses that, PEP 668). A broken or half-made venv is re-created.
# A Rust toolchain (cargo, via rustup; rust-toolchain.toml pins the version) is expected.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
tests=0
case "${1:-}" in
  "") ;;
  --tests) tests=1 ;;
  *) echo "usage: scripts/setup.sh [--tests]" >&2; exit 2 ;;
esac
venv="${PREDGAIT_VENV:-$root/.venv}"
[[ $venv == /* ]] || venv="$PWD/$venv"
export PREDGAIT_VENV="$venv"

need_apt=()
need_pkg() { dpkg -s "$1" >/dev/null 2>&1 || need_apt+=("$1"); }
command -v cc >/dev/null || need_apt+=(gcc)
command -v pkg-config >/dev/null || need_apt+=(pkg-config)
# IPOPT 3.11 with MUMPS (predictive simulation), linked via pkg-config.
need_pkg coinor-libipopt-dev
need_pkg libopenblas-dev
# python3 with venv + ensurepip (Debian splits them off into python3-venv).
command -v python3 >/dev/null || need_apt+=(python3)
python3 -c "import venv, ensurepip" >/dev/null 2>&1 || need_apt+=(python3-venv)
if ((tests)); then
  # The study's integration tests: a single-node Slurm (scripts/slurm-local.sh) and headless
  # Chromium rendering the HTML report (~25 s to install together).
  need_pkg slurm-wlm
  need_pkg munge
  command -v chromium >/dev/null || need_apt+=(chromium)
fi
if ((${#need_apt[@]})); then
  if [[ $(id -u) -ne 0 ]]; then SUDO=sudo; else SUDO=; fi
  $SUDO apt-get update -qq
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_apt[@]}"
fi

# The venv: usable when its python runs inside it and has pip; otherwise (interrupted creation,
# its base python removed or upgraded) it is made anew. Only a directory that is empty or looks
# like a venv (pyvenv.cfg) is ever removed.
py="$venv/bin/python"
venv_ok() { "$py" -c "import sys; sys.exit(sys.prefix == sys.base_prefix)" >/dev/null 2>&1 && "$py" -m pip --version >/dev/null 2>&1; }
if ! venv_ok; then
  if [[ -e $venv ]]; then
    if [[ -f $venv/pyvenv.cfg || -z $(ls -A "$venv" 2>/dev/null) ]]; then
      echo "predgait: re-creating the broken Python venv $venv"
      rm -rf "$venv"
    else
      echo "predgait: $venv exists but is not a Python venv; remove it or set PREDGAIT_VENV" >&2
      exit 1
    fi
  fi
  python3 -m venv "$venv"
  venv_ok || { echo "predgait: could not create a working Python venv at $venv" >&2; exit 1; }
fi
pip=("$py" -m pip --quiet --disable-pip-version-check)

if ((tests)); then
  # OpenSim 4.6's Python package: the tests that load predgait's written models in OpenSim itself
  # (they skip without it). ~4 s from PyPI.
  "$py" -c "import opensim" >/dev/null 2>&1 || "${pip[@]}" install opensim==4.6
  # pytest for the Python package's tests (python/tests; scripts/test.sh builds the package).
  "$py" -c "import pytest" >/dev/null 2>&1 || "${pip[@]}" install pytest
  # pandas for Result.to_pandas's test (optional for users).
  "$py" -c "import pandas" >/dev/null 2>&1 || "${pip[@]}" install pandas
fi
"$root/scripts/fetch-models.sh"

# Checked last, so that everything else is in place when it is missing.
if ! command -v cargo >/dev/null; then
  echo "predgait: cargo (Rust toolchain) is required; install it with rustup (https://rustup.rs)" >&2
  exit 1
fi
if ! (cd "$root" && cargo --version >/dev/null 2>&1); then
  echo "predgait: cargo cannot run the pinned toolchain (rust-toolchain.toml);" \
    "install it with: rustup toolchain install 1.95.0 -c rustfmt -c clippy" >&2
  exit 1
fi
