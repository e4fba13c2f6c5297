"""The fault scenarios' own summary: at the end of any pytest run that ran some, the list of
fault scenarios with their outcome and the line `N passed, N failed` (issue 11)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
FAULTS_DIR = "tests/faults/"
_outcomes = {}


def pytest_runtest_logreport(report):
    if not report.nodeid.startswith(FAULTS_DIR):
        return
    if report.when == "call" or report.outcome != "passed":
        # a failure in setup (the episode did not run) fails the scenario too
        previous = _outcomes.get(report.nodeid)
        if previous != "failed":
            _outcomes[report.nodeid] = report.outcome


def pytest_terminal_summary(terminalreporter):
    if not _outcomes:
        return
    tr = terminalreporter
    tr.section("fault scenarios")
    for nodeid, outcome in _outcomes.items():
        tr.write_line(f"{outcome.upper():8} {nodeid[len(FAULTS_DIR) :]}")
    passed = sum(o == "passed" for o in _outcomes.values())
    failed = sum(o == "failed" for o in _outcomes.values())
    skipped = sum(o == "skipped" for o in _outcomes.values())
    from metrics import WORST

    for name, (value, unit, what) in sorted(WORST.items()):
        tr.write_line(f"worst {name}: {value:.1f} {unit}" + (f" ({what})" if what else ""))
    tr.write_line(f"{passed} passed, {failed} failed" + (f" ({skipped} skipped)" if skipped else ""))


def pytest_configure(config):
    config.addinivalue_line("markers", "long_fault: a fault scenario only `make test-faults` runs")


def pytest_collection_modifyitems(config, items):
    import os

    if os.environ.get("FRUITPACK_FAULTS_LONG") == "1":
        return
    skip = pytest.mark.skip(reason="long fault scenario: make test-faults")
    for item in items:
        if "long_fault" in item.keywords:
            item.add_marker(skip)
