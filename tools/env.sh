# Source this file (bash) to use the coop workspace: `source tools/env.sh`.
# It activates .venv (ROS 2 Jazzy wheels, numpy, Pinocchio, MuJoCo), sources the colcon
# install/ of coop's packages, and puts coop's command-line tools on PATH:
#   coop-experiment, coop-bag, and a `ros2` shim providing `ros2 run` (only when no real ros2 is on PATH).
_coop_ws="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ ! -f "$_coop_ws/install/setup.bash" ]; then
  echo "coop: $_coop_ws/install/setup.bash not found; run 'make setup' first" >&2
  return 1 2>/dev/null || exit 1
fi
# shellcheck disable=SC1091
source "$_coop_ws/.venv/bin/activate"
export AMENT_PREFIX_PATH="$_coop_ws/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
# shellcheck disable=SC1091
source "$_coop_ws/install/setup.bash"
export COOP_WS="$_coop_ws"
export PATH="$_coop_ws/install/coop_bringup/lib/coop_bringup:$PATH"
if ! command -v ros2 >/dev/null 2>&1; then
  export PATH="$_coop_ws/tools/ros2shim:$PATH"
fi
# DDS discovery stays on this host unless the user says otherwise (Jazzy's setting).
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
unset _coop_ws
