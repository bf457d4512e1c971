#!/usr/bin/env bash
# The README's first command: set up (idempotent), then run the virtual rig
# on the default case.  Extra arguments go to the simulator's --ros-args.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec ros2 run rotor_sim simulator --ros-args -p case:=2 "$@"
