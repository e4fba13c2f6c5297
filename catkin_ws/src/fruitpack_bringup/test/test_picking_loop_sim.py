#!/usr/bin/env python3
"""rostest, end to end: the picking loop through every node of sim.launch places all 3 apples
of its crate in distinct tray cells, with no contact between the arm (beyond its fingers) and
the table, crate or tray, within the test's time limit. On the way, dynparam changes of the
segmentation threshold and of the cloud's voxel size take effect at the loop's next cycle."""
import json
import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from dynamic_reconfigure.client import Client
from fruitpack_msgs.msg import InstanceSegmentation, SimFruitArray, SimStatus
from sensor_msgs import point_cloud2
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import String

WALL_LIMIT_S = 840.0
VOXEL_AFTER = 0.004  # m, from fruitpack.yaml's 0.005


def shared_cells(cloud, leaf):
    """Share of points of a voxel-filtered cloud (in the frame it was filtered in) that share
    a `leaf` grid cell with another: 0 at the filter's own leaf size (one centroid a cell),
    more at a coarser one."""
    pts = np.array(list(point_cloud2.read_points(cloud, field_names=("x", "y", "z"), skip_nans=True)))
    if len(pts) < 100:
        return None
    _, inverse, counts = np.unique(np.floor(pts / leaf).astype(np.int64), axis=0, return_inverse=True,
                                   return_counts=True)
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
        cls.scores_before, cls.threshold = [], None
        rospy.Subscriber("/fruitpack/loop/attempt", String, cls.on_attempt, queue_size=10)
        rospy.Subscriber("/fruitpack/loop/summary", String, cls.on_summary, queue_size=1)
        rospy.Subscriber("/sim/fruit", SimFruitArray, lambda m: setattr(cls, "truth", m), queue_size=1)
        rospy.Subscriber("/sim/status", SimStatus, lambda m: setattr(cls, "status", m), queue_size=1)
        rospy.Subscriber("/fruitpack/segmentation", InstanceSegmentation, cls.on_segmentation, queue_size=5)
        rospy.Subscriber("/fruitpack/cloud", PointCloud2, cls.on_cloud, queue_size=1, buff_size=2 ** 24)
        start = time.time()
        while cls.summary is None and time.time() - start < WALL_LIMIT_S and not rospy.is_shutdown():
            time.sleep(0.5)
        cls.wall = time.time() - start
        time.sleep(1.5)
        for a in cls.attempts:
            rospy.loginfo("attempt %s: %s", a["index"], a["reason"])
        rospy.loginfo("loop summary after %.0f s: %s", cls.wall, cls.summary)

    @classmethod
    def on_attempt(cls, msg):
        cls.attempts.append(json.loads(msg.data))
        if cls.changed_at is None:
            # The threshold: the lower quartile of the instance scores seen so far (the shipped
            # model is confident: a fixed value may lie below all of them). The voxel: finer,
            # as a coarser one leaves fewer than the radius filter's 25 neighbours in 15 mm.
            with cls.lock:
                scores = sorted(cls.scores_before)
            cls.threshold = round(float(np.percentile(scores, 25)), 3) if scores else 0.3
            Client("/segmentation", timeout=10).update_configuration({"segmentation_threshold": cls.threshold})
            Client("/cloud_registration", timeout=10).update_configuration({"voxel_size": VOXEL_AFTER})
            cls.changed_at = rospy.Time.now()

    @classmethod
    def on_summary(cls, msg):
        cls.summary = json.loads(msg.data)

    @classmethod
    def _seen(cls, stamp, item):
        with cls.lock:
            (cls.after if cls.changed_at is not None and stamp > cls.changed_at else cls.before).append(item)

    @classmethod
    def on_segmentation(cls, msg):
        if msg.scores:
            cls._seen(msg.header.stamp, ("min_score", min(msg.scores)))
            if cls.changed_at is None:
                with cls.lock:
                    cls.scores_before.extend(msg.scores)

    @classmethod
    def on_cloud(cls, msg):
        cls.clouds += 1
        if cls.clouds % 5 == 0:
            shared = shared_cells(msg, 0.005)
            if shared is not None:
                cls._seen(msg.header.stamp, ("shared_5mm", shared))

    def test_1_dynparam_changes_take_effect_at_the_next_cycle(self):
        self.assertIsNotNone(self.changed_at, "no attempt came, so nothing was changed")
        kinds = lambda seen, k: [v for kind, v in seen if kind == k]  # noqa: E731
        self.assertTrue(kinds(self.after, "min_score"), "no segmentation after the threshold change")
        rospy.loginfo("segmentation threshold set to %.3f; lowest score before %.3f, after %.3f", self.threshold,
                      min(kinds(self.before, "min_score")), min(kinds(self.after, "min_score")))
        self.assertGreaterEqual(min(kinds(self.after, "min_score")), self.threshold)
        self.assertLess(min(kinds(self.before, "min_score")), self.threshold)  # the old 0.05 let lower ones through
        before, after = kinds(self.before, "shared_5mm"), kinds(self.after, "shared_5mm")
        # Medians over the clouds: a depth frame stamped just before the change may be filtered
        # just after it.
        rospy.loginfo("points sharing a 5 mm cell (median over clouds): %.3f before (voxel 0.005), %.3f after "
                      "(voxel %.3f)", np.median(before), np.median(after), VOXEL_AFTER)
        self.assertLess(np.median(before), 0.02)  # one centroid a 5 mm cell
        self.assertGreater(np.median(after), 0.2)  # 4 mm centroids: many 5 mm cells hold two

    def test_2_three_apples_end_in_three_cells_without_arm_contact(self):
        self.assertIsNotNone(self.summary, f"the loop did not finish in {WALL_LIMIT_S:.0f} s of wall time")
        self.assertEqual(self.summary["placed"], 3, self.summary["stop_reason"])
        tray = [(f.cell_row, f.cell_col) for f in self.truth.fruit if f.location == "tray"]
        self.assertEqual(len(tray), 3, [(f.id, f.location) for f in self.truth.fruit])
        self.assertEqual(len(set(tray)), 3, f"two apples share a cell: {tray}")
        self.assertEqual(self.status.arm_contact_steps, 0, self.status.last_arm_contact)


if __name__ == "__main__":
    rospy.init_node("test_picking_loop_sim")
    rostest.rosrun("fruitpack_bringup", "picking_loop_sim", PickingLoopSimTest)
