"""lookup_transform_wall_clock on a real tf2_ros.Buffer: it waits in wall seconds for a
transform that comes late, and fails with tf2's own error when none comes."""

import threading
import time

import pytest

rospy = pytest.importorskip("rospy")
tf2_ros = pytest.importorskip("tf2_ros")
from geometry_msgs.msg import TransformStamped  # noqa: E402

from fruitpack.tf_lookup import lookup_transform_wall_clock  # noqa: E402


def _flange_at(stamp: rospy.Time, z: float) -> TransformStamped:
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, "panda_link0", "panda_link8"
    t.transform.translation.z = z
    t.transform.rotation.w = 1.0
    return t


def test_waits_in_wall_time_for_a_transform_that_comes_late():
    buffer = tf2_ros.Buffer(rospy.Duration(30.0), debug=False)  # debug: a service, needs a master
    buffer.set_transform(_flange_at(rospy.Time(10.0), 0.50), "test")
    wanted = rospy.Time(10.2)  # a camera stamp the arm's state has not reached yet
    threading.Timer(0.3, lambda: buffer.set_transform(_flange_at(rospy.Time(10.4), 0.70), "test")).start()
    start = time.monotonic()
    t = lookup_transform_wall_clock(buffer, "panda_link0", "panda_link8", wanted, timeout_s=3.0)
    waited = time.monotonic() - start
    assert 0.25 < waited < 2.0
    assert t.transform.translation.z == pytest.approx(0.60, abs=1e-9)  # interpolated at the stamp


def test_raises_tf2s_error_after_the_timeout_when_it_never_comes():
    buffer = tf2_ros.Buffer(rospy.Duration(30.0), debug=False)  # debug: a service, needs a master
    buffer.set_transform(_flange_at(rospy.Time(10.0), 0.50), "test")
    start = time.monotonic()
    with pytest.raises(tf2_ros.ExtrapolationException, match="extrapolation"):
        lookup_transform_wall_clock(buffer, "panda_link0", "panda_link8", rospy.Time(11.0), timeout_s=0.4)
    assert 0.35 < time.monotonic() - start < 1.5
