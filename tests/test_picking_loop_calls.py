"""The picking loop's service calls (fruitpack_ros.cell_io.RosCellIO.call): a node killed while the request is written must make the loop wait for it, not end the loop.
rospy raises TransportTerminated there, which is no ROSException (the node-death fault test
once lost the loop to it)."""

import pytest

rospy = pytest.importorskip("rospy")
from rospy.exceptions import TransportTerminated  # noqa: E402

from fruitpack.loop.errors import DependencyDown, StepFailed  # noqa: E402
from fruitpack_ros.cell_io import RosCellIO  # noqa: E402


class FakeService:
    resolved_name = "/fruitpack/segment"

    def __init__(self, outcome):
        self.outcome = outcome

    def __call__(self, *args):
        if isinstance(self.outcome, Exception):
            raise self.outcome
        return self.outcome


class Health:
    def __init__(self, down):
        self.down, self.asked = down, []

    def require(self, names=None):
        self.asked.append(list(names or []))
        if self.down:
            raise DependencyDown(f"{names[0]} is down (no publisher)")


def cell_with(health):
    cell = object.__new__(RosCellIO)  # no ROS node: only what call() uses
    cell.timeout, cell.health = 5.0, health
    return cell


@pytest.mark.parametrize("error", [TransportTerminated("32Broken pipe"), rospy.ServiceException("closed")])
def test_a_call_cut_off_by_a_dying_node_waits_for_it(error):
    health = Health(down=True)
    with pytest.raises(DependencyDown, match="/fruitpack/segment"):
        cell_with(health).call(FakeService(error))
    assert health.asked == [["/fruitpack/segment"]]


def test_a_call_that_fails_with_its_node_up_is_a_failed_step_and_an_answer_is_returned():
    with pytest.raises(StepFailed, match="Broken pipe"):
        cell_with(Health(down=False)).call(FakeService(TransportTerminated("32Broken pipe")))
    assert cell_with(Health(down=False)).call(FakeService("answer")) == "answer"
