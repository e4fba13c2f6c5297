#!/usr/bin/env python3
"""rostest, end to end: the picking loop through every node of sim.launch places all 3 apples
of its crate in distinct tray cells, with no contact between the arm (beyond its fingers) and
the table, crate or tray, within the test's time limit. On the way, a dynparam change of the
cloud's voxel size takes effect at the loop's next cycle, and one of the loop's own tunables
(velocity scaling, grip force) from the cycle after the one it came in; at the end, one of the
segmentation threshold applies to the segmentation service's next request."""

import json
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from dynamic_reconfigure.client import Client
from sensor_msgs import point_cloud2
from sensor_msgs.msg import Image, PointCloud2
from std_msgs.msg import String

from fruitpack_msgs.msg import ExecutePlanActionGoal, GraspActionGoal, SimFruitArray, SimStatus
from fruitpack_msgs.srv import Segment

WALL_LIMIT_S = 840.0
VOXEL_AFTER = 0.004  # m, from fruitpack.yaml's 0.005
LOOP_AFTER = {"velocity_scaling": 0.8, "grip_force": 12.0}  # from fruitpack.yaml's 1.0 and apple's 10 N


def shared_cells(cloud, leaf):
    """Share of points of a voxel-filtered cloud (in the frame it was filtered in) that share
    a `leaf` grid cell with another: 0 at the filter's own leaf size (one centroid a cell),
    more at a coarser one."""
    pts = np.array(list(point_cloud2.read_points(cloud, field_names=("x", "y", "z"), skip_nans=True)))
    if len(pts) < 100:
        return None
    _, inverse, counts = np.unique(
        np.floor(pts / leaf).astype(np.int64), axis=0, return_inverse=True, return_counts=True
    )
    return float(np.mean(counts[inverse.ravel()] > 1))


class PickingLoopSimTest(unittest.TestCase):
    """One episode, watched from the start (setUpClass); the tests read what was seen."""

    @classmethod
    def setUpClass(cls):
        cls.lock = threading.Lock()
        cls.attempts, cls.summary, cls.truth, cls.status = [], None, None, None
        cls.changed_at = None  # sim time of the dynparam change
        cls.before, cls.after = [], []  # (kind, value) seen before / after the change
        cls.clouds = 0
        # The loop's goals in the order they came, with the attempts between them:
        # ("attempt", index) | ("velocity_scaling", v) | ("grip_force", f) | ("loop_change", None).
        cls.sequence = []
        rospy.Subscriber(
            "/fruitpack/execute_plan/goal",
            ExecutePlanActionGoal,
            lambda m: cls._note("velocity_scaling", m.goal.velocity_scaling),
            queue_size=20,
        )
        rospy.Subscriber(
            "/franka_gripper/grasp/goal",
            GraspActionGoal,
            lambda m: cls._note("grip_force", m.goal.force),
            queue_size=20,
        )
        rospy.Subscriber("/fruitpack/loop/attempt", String, cls.on_attempt, queue_size=10)
        rospy.Subscriber("/fruitpack/loop/summary", String, cls.on_summary, queue_size=1)
        rospy.Subscriber("/sim/fruit", SimFruitArray, lambda m: setattr(cls, "truth", m), queue_size=1)
        rospy.Subscriber("/sim/status", SimStatus, lambda m: setattr(cls, "status", m), queue_size=1)
        rospy.Subscriber("/fruitpack/cloud", PointCloud2, cls.on_cloud, queue_size=1, buff_size=2**24)
        start = time.time()
        while cls.summary is None and time.time() - start < WALL_LIMIT_S and not rospy.is_shutdown():
            time.sleep(0.5)
        cls.wall = time.time() - start
        time.sleep(1.5)
        for a in cls.attempts:
            rospy.loginfo("attempt %s: %s", a["index"], a["reason"])
        rospy.loginfo("loop summary after %.0f s: %s", cls.wall, cls.summary)

    @classmethod
    def _note(cls, kind, value):
        with cls.lock:
            cls.sequence.append((kind, value))

    @classmethod
    def on_attempt(cls, msg):
        cls.attempts.append(json.loads(msg.data))
        cls._note("attempt", cls.attempts[-1]["index"])
        if cls.changed_at is None:
            # A finer voxel, as a coarser one leaves fewer than the radius filter's 25
            # neighbours in 15 mm. (The segmentation threshold is changed at the end, test_3:
            # the shipped model scores every apple above 0.9, so no threshold that keeps the
            # loop going shows a change in its segmentations.)
            Client("/cloud_registration", timeout=10).update_configuration({"voxel_size": VOXEL_AFTER})
            cls.changed_at = rospy.Time.now()
            cls._note("loop_change", None)
            cls.loop_config = Client("/picking_loop", timeout=10).update_configuration(LOOP_AFTER)

    @classmethod
    def on_summary(cls, msg):
        cls.summary = json.loads(msg.data)

    @classmethod
    def _seen(cls, stamp, item):
        with cls.lock:
            (cls.after if cls.changed_at is not None and stamp > cls.changed_at else cls.before).append(item)

    @classmethod
    def on_cloud(cls, msg):
        cls.clouds += 1
        if cls.clouds % 5 == 0:
            shared = shared_cells(msg, 0.005)
            if shared is not None:
                cls._seen(msg.header.stamp, ("shared_5mm", shared))

    def test_1_a_voxel_size_change_takes_effect_at_the_next_cycle(self):
        self.assertIsNotNone(self.changed_at, "no attempt came, so nothing was changed")
        kinds = lambda seen, k: [v for kind, v in seen if kind == k]  # noqa: E731
        before, after = kinds(self.before, "shared_5mm"), kinds(self.after, "shared_5mm")
        # Medians over the clouds: a depth frame stamped just before the change may be filtered
        # just after it.
        rospy.loginfo(
            "points sharing a 5 mm cell (median over clouds): %.3f before (voxel 0.005), %.3f after (voxel %.3f)",
            np.median(before),
            np.median(after),
            VOXEL_AFTER,
        )
        # One centroid a 5 mm cell, but for centroids at a cell's edge, which the float32 voxel grid
        # and this float64 floor may place apart (0.000 to 0.035 measured); 4 mm centroids: many
        # 5 mm cells hold two (0.75 to 0.79).
        self.assertLess(np.median(before), 0.1)
        self.assertGreater(np.median(after), 0.2)

    def test_1b_loop_tunables_apply_from_the_cycle_after_the_change(self):
        """The change comes in while the loop is in a cycle (the one after attempt 0, or its
        start): every goal after the next attempt carries the new values, every goal before the
        change the old ones."""
        self.assertIsNotNone(self.changed_at, "no attempt came, so nothing was changed")
        for k, v in LOOP_AFTER.items():
            self.assertAlmostEqual(self.loop_config[k], v, msg="the loop's configuration did not take it")
        seq = list(self.sequence)
        change = seq.index(("loop_change", None))
        attempts_after = [i for i, (kind, _) in enumerate(seq) if kind == "attempt" and i > change]
        self.assertGreaterEqual(len(attempts_after), 2, f"no cycle after the change's: {seq}")
        before = seq[:change]
        later = seq[attempts_after[0] + 1 :]
        for kind, old in (("velocity_scaling", 1.0), ("grip_force", 10.0)):
            self.assertTrue(any(k == kind for k, _ in later), f"no {kind} goal after the change's cycle")
            self.assertEqual({v for k, v in before if k == kind}, {old}, seq)
            self.assertEqual({round(v, 6) for k, v in later if k == kind}, {LOOP_AFTER[kind]}, seq)

    def test_2_three_apples_end_in_three_cells_without_arm_contact(self):
        self.assertIsNotNone(self.summary, f"the loop did not finish in {WALL_LIMIT_S:.0f} s of wall time")
        self.assertEqual(self.summary["placed"], 3, self.summary["stop_reason"])
        tray = [(f.cell_row, f.cell_col) for f in self.truth.fruit if f.location == "tray"]
        self.assertEqual(len(tray), 3, [(f.id, f.location) for f in self.truth.fruit])
        self.assertEqual(len(set(tray)), 3, f"two apples share a cell: {tray}")
        self.assertEqual(self.status.arm_contact_steps, 0, self.status.last_arm_contact)

    def test_3_a_segmentation_threshold_change_applies_to_the_next_request(self):
        """The camera's image now (the final view: the placed apples in the tray) segmented, the
        threshold set between its two lowest scores, segmented again: one instance fewer."""
        segment = rospy.ServiceProxy("/fruitpack/segment", Segment)
        image = rospy.wait_for_message("/camera/color/image_raw", Image, timeout=30)
        first = segment(image)
        self.assertTrue(first.success, first.message)
        scores = sorted(first.segmentation.scores)
        self.assertGreaterEqual(len(scores), 2, f"the tray view shows {len(scores)} instances")
        threshold = (scores[0] + scores[1]) / 2
        client = Client("/segmentation", timeout=10)
        old = client.get_configuration(timeout=10)["segmentation_threshold"]
        try:
            client.update_configuration({"segmentation_threshold": threshold})
            second = segment(image)
        finally:
            client.update_configuration({"segmentation_threshold": old})
        rospy.loginfo(
            "scores %s; threshold %.3f: %d instances", np.round(scores, 3), threshold, len(second.segmentation.scores)
        )
        self.assertTrue(second.success, second.message)
        self.assertEqual(len(second.segmentation.scores), len(scores) - 1)
        self.assertGreaterEqual(min(second.segmentation.scores), threshold)


if __name__ == "__main__":
    rospy.init_node("test_picking_loop_sim")
    rostest.rosrun("fruitpack_bringup", "picking_loop_sim", PickingLoopSimTest)
