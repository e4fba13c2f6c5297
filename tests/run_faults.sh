#!/usr/bin/env bash
# `make test-faults`: every fault scenario of tests/faults against the real nodes, the long
# ones too (the partition between two network namespaces, which needs root, and the soak); the
# quick ones are also part of `make test`. Ends with the list of scenarios and
# "N passed, N failed"; JUnit XML under build/test-results/faults.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RESULTS="$ROOT/build/test-results/faults"
# shellcheck disable=SC1091
source "$ROOT/tests/test_env.sh"
mkdir -p "$RESULTS"
FRUITPACK_FAULTS_LONG=1 python -m pytest -p no:cacheprovider --junitxml="$RESULTS/pytest-faults.xml" -q tests/faults
