#!/usr/bin/env bash
# The two-role install check (issue 31): two fresh clones of this repository's HEAD set up as
# ROLE=rt and ROLE=all, each setup timed; the rt venv is checked for what it must not hold;
# then rt.launch robot:=sim from the rt clone and gpu.launch from the full clone run against
# one master until the loop places a fruit. Usage: tools/role_check.sh WORKDIR [PORT]
# (WORKDIR is made afresh; the logs and times.txt stay in it). Takes about 6 min and two cores.
set -uo pipefail
[ $# -ge 1 ] || { echo "usage: tools/role_check.sh WORKDIR [PORT]" >&2; exit 2; }
SRC="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WORK=$(realpath -m "$1"); PORT=${2:-11391}; LIMIT_S=900
rm -rf "$WORK"; mkdir -p "$WORK"; cd "$WORK" || exit 2
for role in rt all; do
  git clone -q "$SRC" "clone_$role" || exit 2
  start=$SECONDS
  if ! (cd "clone_$role" && make setup ROLE=$role) > "setup_$role.log" 2>&1; then
    echo "make setup ROLE=$role failed (log: $WORK/setup_$role.log)" >&2; exit 1
  fi
  echo "setup ROLE=$role: $((SECONDS - start)) s" | tee -a times.txt
done
# Nothing of the perception or the tests in the rt venv; the sim's stand-in for the robot in it.
if ! clone_rt/.venv/bin/python - <<'PY' | tee rt_venv.txt; then
import importlib.util, sys
absent = ["torch", "onnxruntime", "ultralytics", "pytest", "hypothesis"]
present = ["mujoco", "numpy", "scipy", "cv2"]
wrong = [m for m in absent if importlib.util.find_spec(m)] + [f"no {m}" for m in present if not importlib.util.find_spec(m)]
print("rt venv:", "; ".join(wrong) if wrong else f"none of {absent}, all of {present}")
sys.exit(1 if wrong else 0)
PY
  echo "the rt venv holds what it must not, or lacks the sim" >&2; exit 1
fi
export ROS_MASTER_URI=http://127.0.0.1:$PORT
attempts=$WORK/attempts.jsonl
(cd clone_rt && source env.sh && exec roslaunch -p "$PORT" fruitpack_bringup rt.launch count:=2 seed:=11 \
  max_placed:=1 attempts_path:="$attempts") > rt.log 2>&1 &
rt=$!
(cd clone_all && source env.sh && exec roslaunch --wait fruitpack_bringup gpu.launch) > gpu.log 2>&1 &
gpu=$!
start=$SECONDS; placed=
while [ $((SECONDS - start)) -lt $LIMIT_S ]; do
  if [ -f "$attempts" ] && grep -q '"placed": true' "$attempts"; then placed=$((SECONDS - start)); break; fi
  kill -0 $rt 2>/dev/null || break
  sleep 5
done
kill -INT $rt $gpu 2>/dev/null; sleep 10; kill -KILL $rt $gpu 2>/dev/null
if [ -z "$placed" ]; then echo "no fruit placed across the two installs (logs: $WORK/rt.log, gpu.log)" >&2; exit 1; fi
echo "rt.launch (ROLE=rt) + gpu.launch (ROLE=all) placed a fruit after $placed s" | tee -a times.txt
