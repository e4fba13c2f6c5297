"""The closing summary of `make test`: counts, the failed cases named, the exit status."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import junit_summary  # noqa: E402

PASSING = '<testsuite><testcase classname="a" name="ok"/><testcase name="skip"><skipped/></testcase></testsuite>'
FAILING = (
    '<testsuite><testcase classname="GraspingNodesTest" name="test_1">'
    '<failure message="0.041 not less than 0.03">Traceback ...</failure></testcase>'
    '<testcase name="test_2"/></testsuite>'
)


def test_the_failed_case_is_named_with_its_message(tmp_path, capsys):
    (tmp_path / "pytest.xml").write_text(PASSING)
    (tmp_path / "rosunit-grasping_nodes.xml").write_text(FAILING)
    assert junit_summary.main([str(tmp_path)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[-1] == "2 passed, 1 failed, 1 skipped"
    assert "rosunit-grasping_nodes.xml: GraspingNodesTest.test_1: 0.041 not less than 0.03 Traceback ..." in out[-2]
    assert out[-3] == "failed cases:"


def test_a_passing_run_lists_no_failures_and_exits_0(tmp_path, capsys):
    (tmp_path / "pytest.xml").write_text(PASSING)
    assert junit_summary.main([str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "failed cases" not in out
    assert out.splitlines()[-1] == "1 passed, 0 failed, 1 skipped"


def test_a_long_message_is_cut(tmp_path, capsys):
    (tmp_path / "x.xml").write_text(
        f'<testsuite><testcase name="t"><error message="{"y" * 1000}"/></testcase></testsuite>'
    )
    assert junit_summary.main([str(tmp_path)]) == 1
    line = capsys.readouterr().out.splitlines()[-2]
    assert line.endswith(" ...") and len(line) < 400
