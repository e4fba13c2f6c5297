#!/usr/bin/env python3
"""Sum up JUnit XML results from every runner of `make test` into one closing line.

Usage: junit_summary.py FILE_OR_DIR... Prints a line per suite file and ends with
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


def count(path: Path):
    """(passed, failed, skipped) of one JUnit file."""
    root = ET.parse(path).getroot()
    passed = failed = skipped = 0
    for case in root.iter("testcase"):
        if case.find("failure") is not None or case.find("error") is not None:
            failed += 1
        elif case.find("skipped") is not None or case.get("status") == "notrun":
            skipped += 1
        else:
            passed += 1
    return passed, failed, skipped


def main(argv):
    files = list(result_files(argv))
    # rosunit-NAME.xml holds the cases of the rostest whose wrapper is rostest-test_NAME.xml
    # (or rostest-NAME.xml) in the same folder.
    cases = {(f.parent, f.name[len("rosunit-"):]) for f in files if f.name.startswith("rosunit-")}
    totals = [0, 0, 0]
    for f in files:
        if not f.exists():
            print(f"  {f}: missing (its runner did not finish)")
            totals[1] += 1
            continue
        try:
            p, fl, s = count(f)
        except ET.ParseError as err:
            print(f"  {f}: unreadable ({err})")
            totals[1] += 1
            continue
        if f.name.startswith("rostest-"):
            name = f.name[len("rostest-"):]
            name = name[len("test_"):] if name.startswith("test_") else name
            if (f.parent, name) in cases:
                if fl == 0:
                    continue  # its cases are counted from the rosunit file
                p, s = 0, 0  # a failed wrapper adds its failure, not its cases again
        if f.name.startswith("MISSING-"):
            fl = max(fl, 1)
        print(f"  {f}: {p} passed, {fl} failed, {s} skipped")
        for i, v in enumerate((p, fl, s)):
            totals[i] += v
    passed, failed, skipped = totals
    if passed + failed == 0:
        print("no test ran")
        failed = max(failed, 1)
    print(f"{passed} passed, {failed} failed, {skipped} skipped")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
