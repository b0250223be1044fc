# Source this file (bash) to run things in the tipover environment:
#   source scripts/env.sh
# It activates .venv, the tf2_msgs shim ros2_ws/shims/install if built, and the colcon overlay
# ros2_ws/install, all made by scripts/setup.sh.

_tipover_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [[ ! -f "$_tipover_root/ros2_ws/install/setup.bash" ]]; then
    echo "env.sh: run scripts/setup.sh (or make) first" >&2
    unset _tipover_root
    return 1
fi
# shellcheck source=/dev/null
source "$_tipover_root/.venv/bin/activate"
# The ROS wheels form the underlay: ament index lookups (type support, package shares) need
# the venv prefix. Never source the venv's share/*/local_setup.sh instead.
export AMENT_PREFIX_PATH="$VIRTUAL_ENV"
# the tf2_msgs shim, where setup.sh built it (only when no tf2_msgs was installed)
if [[ -f "$_tipover_root/ros2_ws/shims/install/local_setup.bash" ]]; then
    # shellcheck source=/dev/null
    source "$_tipover_root/ros2_ws/shims/install/local_setup.bash"
fi
# shellcheck source=/dev/null
source "$_tipover_root/ros2_ws/install/setup.bash"
# the `tipover` command (colcon installs console scripts under lib/<package>)
export PATH="$_tipover_root/ros2_ws/install/tipover_predictor/lib/tipover_predictor:$PATH"
unset _tipover_root
