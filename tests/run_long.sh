#!/usr/bin/env bash
# `make test-long`: the scenarios too long for CI's `make test` (SPEC: soaks, full-scene
# episodes, the full fault matrix), run before resolving the issues that own them. Today the
# full-scene demo episode (tests/long/). Results as JUnit XML under build/test-results/long.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RESULTS="$ROOT/build/test-results/long"
# shellcheck disable=SC1091
source "$ROOT/tests/test_env.sh"
rc=0
echo "=== pytest tests/long ==="
python -m pytest -p no:cacheprovider -o addopts="-ra -p no:dash" --junitxml="$RESULTS/pytest-long.xml" -q tests/long || rc=1
exit $rc
