#!/usr/bin/env bash
# Reproduce Simulations 1-5 of the seed paper into DIR (default paper_out).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python -m rotor_sim paper --out "${1:-paper_out}" "${@:2}"
