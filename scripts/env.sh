# Source this file (bash or zsh) to use rotor_sim from your own shell:
#     source scripts/env.sh
# It activates .venv (made by scripts/setup.sh) and the colcon workspace.
if [ -n "${BASH_SOURCE:-}" ]; then _rs_here="${BASH_SOURCE[0]}"; else _rs_here="${(%):-%x}"; fi
_rs_root="$(cd "$(dirname "$_rs_here")/.." && pwd)"
if [ ! -x "$_rs_root/.venv/bin/python" ] || [ ! -d "$_rs_root/ros_ws/install" ]; then
    echo "rotor_sim: run $_rs_root/scripts/setup.sh first" >&2
else
    # colcon's and venv's scripts read unset variables: relax `set -u` while sourcing them
    case $- in *u*) _rs_u=1; set +u ;; *) _rs_u=0 ;; esac
    unset _ROS_WHEELS_BOOTSTRAP_COMPLETE
    # shellcheck disable=SC1091
    . "$_rs_root/.venv/bin/activate"
    if [ -n "${ZSH_VERSION:-}" ]; then _rs_sh=zsh; else _rs_sh=bash; fi
    # shellcheck disable=SC1090
    . "$_rs_root/ros_ws/install/local_setup.$_rs_sh"
    export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
    export ROTOR_SIM_ROOT="$_rs_root"
    [ "$_rs_u" = 1 ] && set -u
fi
unset _rs_here _rs_root _rs_sh _rs_u
