# Sourced by run_all.sh and run_long.sh: the repository root, its environment, and ROS_HOME,
# logs and caches inside the build tree; RESULTS (the JUnit directory) is made empty.
# Needs ROOT and RESULTS set by the caller.
cd "$ROOT"
# shellcheck disable=SC1091
source ./env.sh || { echo "env.sh failed: run make setup"; exit 1; }
export ROS_HOME="$ROOT/build/ros_home"
export ROS_LOG_DIR="$ROS_HOME/log"
export MPLCONFIGDIR="$ROOT/build/mpl"
rm -rf "$RESULTS" && mkdir -p "$RESULTS" "$ROS_HOME"
