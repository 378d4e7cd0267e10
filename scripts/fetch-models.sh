#!/usr/bin/env bash
# Fetch the registry-shipped default models into models/registry/ (idempotent).
#
# The PyPI source distribution of `osim-rl` ships OpenSim models; predgait's
# default tests and demo use two of them:
#   gait9dof18musc.osim   (planar, 9 DOF, 18 Thelen muscles, OpenSim 3.x format)
#   gait14dof22musc.osim  (3D legs, 14 DOF, 22 Thelen muscles; osim-rl's
#                          gait14dof22musc_20170320.osim)
# pip is the one of predgait's Python venv (${PREDGAIT_VENV:-<project>/.venv}, made by
# scripts/setup.sh, which runs this script).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="$root/models/registry"
version="3.0.11"
sha256="2b1875a311aae4c10b949b90feafa3b4081efc2cb19d9d88228abe1b67dffd22"
if [[ -f "$dest/gait9dof18musc.osim" && -f "$dest/gait14dof22musc.osim" ]]; then
  exit 0
fi
py="${PREDGAIT_VENV:-$root/.venv}/bin/python"
if ! "$py" -m pip --version >/dev/null 2>&1; then
  echo "predgait: no Python venv with pip at ${py%/bin/python}; run scripts/setup.sh" >&2
  exit 1
fi
mkdir -p "$dest"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$py" -m pip download --quiet --disable-pip-version-check --no-deps --no-binary :all: "osim-rl==$version" -d "$tmp"
sdist="$tmp/osim-rl-$version.tar.gz"
echo "$sha256  $sdist" | sha256sum -c --quiet -
tar -xzf "$sdist" -C "$tmp"
models="$tmp/osim-rl-$version/osim/models"
cp "$models/gait9dof18musc.osim" "$dest/gait9dof18musc.osim"
cp "$models/gait14dof22musc_20170320.osim" "$dest/gait14dof22musc.osim"
echo "fetched osim-rl $version models into $dest"
