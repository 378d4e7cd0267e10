#!/usr/bin/env bash
# Test double for `predgait personalize` ONLY, in front of the real `predgait simulate`:
#   copy_personalize_then_predgait.sh PREDGAIT personalize P.toml --out DIR
#       copies the participant's `model` (participant.model in P.toml) to DIR/<M>.osim for all eight
#       models (no personalization at all) — a stand-in until `predgait personalize` exists;
#   copy_personalize_then_predgait.sh PREDGAIT <anything else>
#       runs the real PREDGAIT <anything else> (e.g. simulate).
set -euo pipefail
predgait="$1"
shift
if [[ "${1:-}" != personalize ]]; then
  exec "$predgait" "$@"
fi
toml="$2"
out="$4"
model="$(sed -n 's/^model *= *"\(.*\)"/\1/p' "$toml" | head -1)"
[[ -n "$model" ]] || { echo "error: $toml: no model = \"…\"" >&2; exit 1; }
[[ "$model" = /* ]] || model="$(dirname "$toml")/$model"
mkdir -p "$out"
for m in GEN W C G WC WG CG WCG; do cp "$model" "$out/$m.osim"; done
# No parameter changes in any variant (the contract's shape, nothing personalized).
echo '{"models": {"GEN": {}, "W": {}, "C": {}, "G": {}, "WC": {}, "WG": {}, "CG": {}, "WCG": {}}, "changes": []}' >"$out/personalization.json"
