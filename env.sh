# Source this file (`source ./env.sh`) to put fruitpack into the current shell: the venv,
# the built catkin workspace and the ROS settings, as devel/setup.bash does.
FRUITPACK_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
export FRUITPACK_ROOT
if [ ! -f "$FRUITPACK_ROOT/.venv/bin/activate" ] || [ ! -f "$FRUITPACK_ROOT/catkin_ws/devel/setup.bash" ]; then
  echo "fruitpack is not set up yet: run 'make setup' in $FRUITPACK_ROOT" >&2
  return 1 2>/dev/null || exit 1
fi
# ROS's setup scripts read unset variables: relax `set -u` while they run.
case $- in *u*) _fruitpack_nounset=1; set +u ;; *) _fruitpack_nounset= ;; esac
# shellcheck disable=SC1091
source "$FRUITPACK_ROOT/catkin_ws/devel/setup.bash"
# shellcheck disable=SC1091
VIRTUAL_ENV_DISABLE_PROMPT=1 source "$FRUITPACK_ROOT/.venv/bin/activate"
export ROS_PYTHON_VERSION=3
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export PYOPENGL_PLATFORM="${PYOPENGL_PLATFORM:-egl}"
export YOLO_OFFLINE=1
export YOLO_CONFIG_DIR="${YOLO_CONFIG_DIR:-$FRUITPACK_ROOT/build/ultralytics}"
[ -n "$_fruitpack_nounset" ] && set -u
unset _fruitpack_nounset
