#!/usr/bin/env python3
"""rostest: the segmentation node with the shipped model on the sim's wrist camera over the
crate: its instances overlap the sim's true masks; malformed images get success = false with a
reason on the service and are dropped on the topic, and the node keeps answering."""

import time
import unittest

import numpy as np
import rospy
import rostest
from sensor_msgs.msg import Image

from fruitpack.motion import make_motion_planner
from fruitpack.robot import load_robot_params
from fruitpack.vision.image_codec import decode_image
from fruitpack.workcell import view_pose
from fruitpack_msgs.msg import InstanceSegmentation
from fruitpack_msgs.srv import Segment
from fruitpack_ros.sim_arm import place_arm


def ids_of(msg):
    ids, why = decode_image(msg.encoding, msg.width, msg.height, msg.step, msg.data, ("mono8",))
    assert ids is not None, why
    return ids


class SegmentationNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_segmentation_node")
        plan = make_motion_planner().viewpoint(load_robot_params().ready_pose, view_pose("top"))
        assert plan["feasible"], plan["reason"]
        cls.at_view = place_arm(plan["states"][-1])
        rospy.wait_for_service("/fruitpack/segment", 60)
        cls.segment = rospy.ServiceProxy("/fruitpack/segment", Segment)

    def test_1_instances_match_the_true_masks(self):
        colours = {}
        sub = rospy.Subscriber("/camera/color/image_raw", Image, lambda m: colours.__setitem__(m.header.stamp, m))
        truth_msg = rospy.wait_for_message("/sim/instance_mask", Image, timeout=60)
        # the colour frame of the same moment, taken at the view
        while truth_msg.header.stamp not in colours or truth_msg.header.stamp < self.at_view:
            truth_msg = rospy.wait_for_message("/sim/instance_mask", Image, timeout=60)
        sub.unregister()
        colour = colours[truth_msg.header.stamp]
        res = self.segment(colour)
        self.assertTrue(res.success, res.message)
        seg = res.segmentation
        n = len(seg.scores)
        self.assertEqual(len(seg.class_names), n)
        self.assertEqual(len(seg.boxes), n)
        ids = ids_of(seg.instances)
        self.assertEqual(ids.shape, (colour.height, colour.width))
        self.assertEqual(int(ids.max()), n)
        truth, why = decode_image(
            truth_msg.encoding, truth_msg.width, truth_msg.height, truth_msg.step, truth_msg.data, ("mono16",)
        )
        self.assertIsNotNone(truth, why)
        # Every well-visible orange is found: its best instance IoU at least 0.7.
        ious = []
        for label in np.unique(truth):
            t = truth == label
            if label == 0 or t.sum() < 1500:
                continue
            best = max(((ids == k) & t).sum() / ((ids == k) | t).sum() for k in range(1, n + 1)) if n else 0.0
            ious.append(best)
        rospy.loginfo("segmentation node: %d instances, IoUs with the truth %s", n, np.round(ious, 3))
        self.assertGreaterEqual(len(ious), 3)
        self.assertGreater(min(ious), 0.7)
        self.assertGreaterEqual(seg.class_names.count("orange"), len(ious))
        topic = rospy.wait_for_message("/fruitpack/segmentation", InstanceSegmentation, timeout=60)
        self.assertEqual(topic.instances.encoding, "mono8")

    def test_2_malformed_images_get_an_error_and_the_node_stays_up(self):
        for image, words in (
            (Image(encoding="mono8", width=4, height=4, step=4, data=bytes(16)), "encoding"),
            (Image(encoding="rgb8", width=0, height=0, step=0, data=b""), "zero size"),
            (Image(encoding="rgb8", width=10, height=10, step=30, data=bytes(20)), "size"),
        ):
            res = self.segment(image)
            self.assertFalse(res.success)
            self.assertIn(words, res.message)
        pub = rospy.Publisher("/camera/color/image_raw", Image, queue_size=1)
        time.sleep(0.5)
        pub.publish(Image(encoding="rgb8", width=0, height=0, step=0, data=b""))
        colour = rospy.wait_for_message("/camera/color/image_raw", Image, timeout=60)
        while colour.width == 0:
            colour = rospy.wait_for_message("/camera/color/image_raw", Image, timeout=60)
        self.assertTrue(self.segment(colour).success)
        rospy.wait_for_message("/fruitpack/segmentation", InstanceSegmentation, timeout=60)


if __name__ == "__main__":
    rostest.rosrun("fruitpack_perception", "segmentation_node", SegmentationNodeTest)
