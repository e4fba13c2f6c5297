#!/usr/bin/env python3
"""Sum up JUnit XML results from every runner of `make test` into one closing line.

Usage: junit_summary.py FILE_OR_DIR... Prints a line per suite file, then each failed case
with the start of its message (CI shows only the tail of a run), and ends with
``N passed, N failed, N skipped``. Exit status 1 when anything failed, when no test ran at
all, or when a result file is missing or unreadable (a runner that died counts as a failure).
rostest writes both a wrapper (``rostest-*.xml``) and the test's own cases
(``rosunit-*.xml``); the wrapper counts only when the cases are missing, so nothing is
counted twice.
"""

import sys
import xml.etree.ElementTree as ET
from pathlib import Path


def result_files(args):
    for arg in args:
        path = Path(arg)
        if path.is_dir():
            yield from sorted(path.rglob("*.xml"))
        else:
            yield path


def failure_line(case, problem, limit=300):
    """One line naming a failed case and the start of why it failed."""
    text = " ".join(((problem.get("message") or "") + " " + (problem.text or "")).split())
    if len(text) > limit:
        text = text[:limit] + " ..."
    return f"{case.get('classname', '')}.{case.get('name', '?')}: {text}"


def count(path: Path, failures=None):
    """(passed, failed, skipped) of one JUnit file; failed cases are appended to `failures`."""
    root = ET.parse(path).getroot()
    passed = failed = skipped = 0
    for case in root.iter("testcase"):
        problem = case.find("failure") if case.find("failure") is not None else case.find("error")
        if problem is not None:
            failed += 1
            if failures is not None:
                failures.append(f"{path.name}: {failure_line(case, problem)}")
        elif case.find("skipped") is not None or case.get("status") == "notrun":
            skipped += 1
        else:
            passed += 1
    return passed, failed, skipped


def main(argv):
    files = list(result_files(argv))
    # rosunit-NAME.xml holds the cases of the rostest whose wrapper is rostest-test_NAME.xml
    # (or rostest-NAME.xml) in the same folder.
    cases = {(f.parent, f.name[len("rosunit-") :]) for f in files if f.name.startswith("rosunit-")}
    totals = [0, 0, 0]
    failures = []
    for f in files:
        if not f.exists():
            print(f"  {f}: missing (its runner did not finish)")
            totals[1] += 1
            continue
        try:
            p, fl, s = count(f, failures)
        except ET.ParseError as err:
            print(f"  {f}: unreadable ({err})")
            totals[1] += 1
            continue
        if f.name.startswith("rostest-"):
            name = f.name[len("rostest-") :]
            name = name[len("test_") :] if name.startswith("test_") else name
            if (f.parent, name) in cases:
                if fl == 0:
                    continue  # its cases are counted from the rosunit file
                p, s = 0, 0  # a failed wrapper adds its failure, not its cases again
        if f.name.startswith("MISSING-"):
            fl = max(fl, 1)
        print(f"  {f}: {p} passed, {fl} failed, {s} skipped")
        for i, v in enumerate((p, fl, s)):
            totals[i] += v
    if failures:
        print("failed cases:")
        for line in failures:
            print(f"  {line}")
    passed, failed, skipped = totals
    if passed + failed == 0:
        print("no test ran")
        failed = max(failed, 1)
    print(f"{passed} passed, {failed} failed, {skipped} skipped")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
