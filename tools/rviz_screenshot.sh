#!/usr/bin/env bash
# A screenshot of rviz while a short headless demo runs, on a virtual display:
#   tools/rviz_screenshot.sh [OUT.png] [SECONDS] [demo args...]
# e.g. tools/rviz_screenshot.sh results/rviz.png 240 --count 3
# Takes the screenshot SECONDS after the demo starts, then stops the demo.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="${1:-$ROOT/results/rviz_screenshot.png}"
WAIT="${2:-240}"
shift $(( $# > 2 ? 2 : $# ))
DISPLAY_NUM=:97
Xvfb "$DISPLAY_NUM" -screen 0 1600x1000x24 >/dev/null 2>&1 &
XVFB=$!
demo_pid=""
rviz_pid=""
cleanup() {
  [ -n "$rviz_pid" ] && kill "$rviz_pid" 2>/dev/null || true
  [ -n "$demo_pid" ] && kill -INT "$demo_pid" 2>/dev/null && wait "$demo_pid" 2>/dev/null || true
  kill "$XVFB" 2>/dev/null || true
}
trap cleanup EXIT
export DISPLAY="$DISPLAY_NUM"
source "$ROOT/env.sh"
DEMO_OUT="$ROOT/results/rviz_demo"
rm -f "$DEMO_OUT/roslaunch.log"
fruitpack demo --out "$DEMO_OUT" "$@" &
demo_pid=$!
# rviz joins the demo's master (a free port the demo picks, named in its roslaunch log).
uri=""
for ((s = 0; s < 60; s++)); do
  sleep 1
  uri=$(grep -ao 'ROS_MASTER_URI=http://[^/]*/' "$DEMO_OUT/roslaunch.log" 2>/dev/null | head -1 | cut -d= -f2 || true)
  [ -z "$uri" ] || break
done
[ -n "$uri" ] || { echo "the demo's master did not show up" >&2; exit 1; }
ROS_MASTER_URI="$uri" rosrun rviz rviz -d "$ROOT/catkin_ws/src/fruitpack_bringup/rviz/fruitpack.rviz" __name:=rviz_screenshot >/dev/null 2>&1 &
rviz_pid=$!
for ((s = 0; s < WAIT; s += 10)); do
  sleep 10
  kill -0 "$demo_pid" 2>/dev/null || { echo "the demo ended before the screenshot" >&2; break; }
done
python - "$OUT" <<'EOF'
import os, sys
from PIL import ImageGrab
ImageGrab.grab(xdisplay=os.environ["DISPLAY"]).save(sys.argv[1])
print("screenshot:", sys.argv[1])
EOF
