# Shared set-up for the scripts in this folder: sourced, not run.
# Debian's ROS tools need Debian's python, not a pyenv one that may come first on PATH.
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH
REPO_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export OMNI_TOPO_WS="${OMNI_TOPO_WS:-$REPO_DIR/.ws}"
export ROS_HOME="${ROS_HOME:-$OMNI_TOPO_WS/ros_home}"
export ROS_LOG_DIR="${ROS_LOG_DIR:-$ROS_HOME/log}"
export ROSCONSOLE_STDOUT_LINE_BUFFERED=1
ws_setup() {
  # catkin's setup.bash reads unset variables: relax -u while sourcing it.
  set +u
  # shellcheck disable=SC1091
  source "$OMNI_TOPO_WS/devel/setup.bash"
  set -u
}
