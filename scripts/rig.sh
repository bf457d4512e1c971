#!/usr/bin/env bash
# The README's first command: set up (idempotent), then run the virtual rig
# (simulator, analyzer, recorder) on the default case; prints where the bag goes.
# Extra arguments go to the rig (see ros2 run rotor_sim rig --help).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec ros2 run rotor_sim rig --case 2 "$@"
