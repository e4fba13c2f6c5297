#!/usr/bin/env bash
# `make test-long`: the scenarios too long or not yet reliable enough for CI's `make test`:
# the end-to-end episode rostest (3 apples through sim.launch) and rt.launch + gpu.launch as
# two roslaunch processes, and the ROS-free check that the arm keeps a grasped apple through the
# dispose (tests/long/test_arm_holds_fruit.py, failing until the planner lifts straight). Results as
# JUnit XML under build/test-results/long.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RESULTS="$ROOT/build/test-results/long"
# shellcheck disable=SC1091
source "$ROOT/tests/test_env.sh"
rc=0
echo "=== rostest fruitpack_bringup picking_loop_sim.test ==="
rostest --results-filename picking_loop_sim.xml --results-base-dir "$RESULTS" fruitpack_bringup picking_loop_sim.test || rc=1
echo "=== pytest tests/long ==="
python -m pytest -p no:cacheprovider -o addopts="-ra -p no:dash" --junitxml="$RESULTS/pytest-long.xml" -q tests/long || rc=1
exit $rc
