#!/usr/bin/env bash
# `make test` after setup: every runner writes JUnit XML under build/test-results, each runs
# even when an earlier one failed, and junit_summary.py gives the verdict and the closing line.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RESULTS="$ROOT/build/test-results"
# shellcheck disable=SC1091
source "$ROOT/tests/test_env.sh"

section() { printf '\n=== %s (at %d s) ===\n' "$*" "$SECONDS"; }  # seconds since the tests began

section "style: ruff check, ruff format --check, clang-format"
# One JUnit case per check; what each reports is printed here.
style_case() {  # name, command...
  local name=$1; shift
  if out=$("$@" 2>&1); then
    echo "<testsuite><testcase name=\"$name\"/></testsuite>" > "$RESULTS/style-$name.xml"
  else
    echo "$out" | tail -40
    echo "<testsuite><testcase name=\"$name\"><failure message=\"$name reported problems\"/></testcase></testsuite>" \
      > "$RESULTS/style-$name.xml"
  fi
}
style_case ruff-check ruff check "$ROOT"
style_case ruff-format ruff format --check "$ROOT"
mapfile -t cpp_files < <(git -C "$ROOT" ls-files '*.cpp' '*.hpp' '*.h')
style_case clang-format clang-format --dry-run -Werror "${cpp_files[@]/#/$ROOT/}"

# pytest exit 5 = nothing collected; 2-4 = interrupted, internal or usage error; a signal
# leaves no XML at all: each of these is a failure here, not a pass.
pytest_tier() {  # name, pytest arguments...
  local name=$1; shift
  python -m pytest -p no:cacheprovider --junitxml="$RESULTS/pytest-$name.xml" -q --durations=15 "$@"
  local rc=$?
  if [ $rc -ne 0 ] && [ $rc -ne 1 ] || [ ! -s "$RESULTS/pytest-$name.xml" ]; then
    echo "pytest ($name) did not complete (exit $rc)"
    echo "<testsuite><testcase name=\"pytest $name run\"><failure message=\"pytest exit $rc\"/></testcase></testsuite>" > "$RESULTS/pytest-$name-run.xml"
  fi
}

section "pytest unit (src_py/tests, on every core)"
# These start no ROS master and write only under tmp_path, so they run in parallel; a file's
# cases stay on one worker so that its module fixtures (a settled sim, a model) are built once.
pytest_tier unit -n "$(nproc)" --dist loadfile src_py/tests

section "pytest integration and faults (tests)"
# One at a time: each brings up a master and a simulation that want both cores.
pytest_tier ros tests

section "gtest (src_cpp)"
"$ROOT/build/core/fruitpack_core_tests" --gtest_output="xml:$RESULTS/gtest-core.xml" || true
[ -f "$RESULTS/gtest-core.xml" ] || echo '<testsuite><testcase name="fruitpack_core_tests"><failure message="did not run"/></testcase></testsuite>' > "$RESULTS/gtest-core.xml"

section "catkin_lint -W2"
if catkin_lint -W2 catkin_ws/src 2> "$RESULTS/catkin_lint.log"; then
  echo '<testsuite><testcase name="catkin_lint -W2 clean"/></testsuite>' > "$RESULTS/catkin-lint.xml"
else
  cat "$RESULTS/catkin_lint.log"
  echo '<testsuite><testcase name="catkin_lint -W2 clean"><failure message="catkin_lint reported problems"/></testcase></testsuite>' > "$RESULTS/catkin-lint.xml"
fi
grep -v "rosdep" "$RESULTS/catkin_lint.log" || true

section "catkin test (rostest)"
find catkin_ws/build -path '*/test_results/*' -name '*.xml' -delete 2>/dev/null
# One package at a time: rostests bring up whole simulations and share two cores.
catkin test --workspace catkin_ws -p 1 --continue-on-failure --no-status --no-notify --summarize > "$RESULTS/catkin_test.log" 2>&1
rc=$?
grep -E '^\[test\]|RESULT|FAILURE|ERROR' "$RESULTS/catkin_test.log" || true
# A build failure of the test targets leaves no result files: catkin's own verdict counts too.
if [ $rc -ne 0 ]; then
  echo "<testsuite><testcase name=\"catkin test\"><failure message=\"catkin test exit $rc\"/></testcase></testsuite>" > "$RESULTS/catkin-test-run.xml"
fi
mkdir -p "$RESULTS/catkin"
for d in catkin_ws/build/*/test_results; do
  [ -d "$d" ] && cp -r "$d/." "$RESULTS/catkin/"
done

section "summary"
python tests/junit_summary.py "$RESULTS"
