#!/usr/bin/env python3
"""rostest: the cloud registration node on the sim's camera: clouds in the camera frame and
in world, dynamic_reconfigure takes effect, a malformed image is dropped and the node
keeps running, a region of interest limits the cloud, and a second instance with use_mask
gives one fruit's cloud from a mask of the same stamp."""

import time
import unittest

import numpy as np
import rospy
import rostest
from dynamic_reconfigure.client import Client
from sensor_msgs import point_cloud2
from sensor_msgs.msg import CameraInfo, Image, PointCloud2, RegionOfInterest

from fruitpack.motion import make_motion_planner
from fruitpack.robot import load_robot_params
from fruitpack.vision.image_codec import decode_image, encode_fields
from fruitpack.workcell import crate, view_pose
from fruitpack_msgs.msg import SimFruitArray
from fruitpack_ros.sim_arm import place_arm


class Latest:
    def __init__(self, topic):
        self.msg, self.count = None, 0
        rospy.Subscriber(topic, PointCloud2, self._cb, queue_size=1)

    def _cb(self, m):
        self.msg, self.count = m, self.count + 1

    def next(self, timeout=60.0):
        start, deadline = self.count, time.time() + timeout
        while self.count == start:
            if time.time() > deadline:
                raise AssertionError(f"no cloud within {timeout:.0f} s")
            time.sleep(0.05)
        return self.msg


def xyz(msg):
    return np.array(list(point_cloud2.read_points(msg, ("x", "y", "z"), skip_nans=True)))


ROI_FRAMES = 8  # clouds within which an ROI change must show


class CloudNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_cloud_registration_node")
        # The wrist camera over the crate: the arm at the top view.
        plan = make_motion_planner().viewpoint(load_robot_params().ready_pose, view_pose("top"))
        at_view = place_arm(plan["states"][-1])
        info = rospy.wait_for_message("/camera/aligned_depth_to_color/camera_info", CameraInfo, timeout=60)
        cls.K = np.array(info.K).reshape(3, 3)
        cls.cam = Latest("/fruitpack/cloud")
        cls.world = Latest("/fruitpack/cloud_world")
        while cls.cam.next().header.stamp < at_view or cls.world.next().header.stamp < at_view:
            pass  # clouds of frames taken before the move

    def test_1_clouds_in_the_camera_frame_and_in_world(self):
        cam = self.cam.next()
        self.assertEqual(cam.header.frame_id, "camera_color_optical_frame")
        pts = xyz(cam)
        self.assertGreater(len(pts), 1000)
        self.assertTrue(np.all(pts[:, 2] > 0.25))
        world = xyz(self.world.next())
        self.assertEqual(self.world.msg.header.frame_id, "world")
        lo, hi = crate().inner_bounds()
        in_crate = np.all((world[:, :2] > lo[:2]) & (world[:, :2] < hi[:2]), axis=1) & (world[:, 2] < hi[2] + 0.1)
        self.assertGreater(in_crate.sum(), 100, "the fruit in the crate are in the world cloud")
        self.assertTrue(np.all(world[:, 2] > -0.01), "points under the table top")

    def test_2_voxel_size_reconfigured_at_the_next_frame(self):
        client = Client("/cloud_registration", timeout=30)
        before = len(xyz(self.cam.next()))
        client.update_configuration({"voxel_size": 0.02})
        self.cam.next()  # a frame possibly in flight
        after = len(xyz(self.cam.next()))
        self.assertLess(after, before / 4, f"{after} points at 2 cm voxels vs {before} at 5 mm")
        client.update_configuration({"voxel_size": 0.005})

    def test_3_malformed_depth_is_dropped_and_the_node_stays_up(self):
        pub = rospy.Publisher("/camera/aligned_depth_to_color/image_raw", Image, queue_size=1)
        time.sleep(1.0)
        for encoding, w, h in (("rgb8", 640, 480), ("16UC1", 0, 0), ("16UC1", 10, 10)):
            img = Image(encoding=encoding, width=w, height=h, step=w * 2, data=bytes(w * h * 2))
            img.header.frame_id = "camera_color_optical_frame"
            pub.publish(img)
            time.sleep(0.2)
        self.assertGreater(len(xyz(self.cam.next())), 1000)

    def test_4_a_region_of_interest_limits_the_cloud(self):
        pub = rospy.Publisher("/fruitpack/cloud_roi", RegionOfInterest, queue_size=1, latch=True)
        time.sleep(1.0)
        fx, cx = self.K[0, 0], self.K[0, 2]

        def right_edge(wanted, frames=ROI_FRAMES):
            """The largest column of the next clouds' points, once `wanted` holds for one (or the
            last of `frames` clouds): a loaded machine may filter a frame or two before the ROI
            message is in."""
            for _ in range(frames):
                pts = xyz(self.cam.next())
                u = fx * pts[:, 0] / pts[:, 2] + cx
                if wanted(u):
                    break
            return pts, u

        try:
            pub.publish(RegionOfInterest(x_offset=0, y_offset=0, width=320, height=480))
            pts, u = right_edge(lambda u: u.max() < 323)
            self.assertGreater(len(pts), 300)
            self.assertLess(u.max(), 320 + 3, "points right of the ROI (voxel centroids may shift a pixel)")
            pts, u = right_edge(lambda u: True, 1)
            self.assertLess(u.max(), 320 + 3, "the ROI holds for the following frames")
        finally:
            pub.publish(RegionOfInterest())  # zero width: the whole image again
        _, u = right_edge(lambda u: u.max() > 400)
        self.assertGreater(u.max(), 400)

    def test_5_one_fruit_cloud_from_its_mask(self):
        target = Latest("/fruitpack/target_cloud_world")
        mask_pub = rospy.Publisher("/fruitpack/cloud_mask", Image, queue_size=5)
        time.sleep(1.0)
        truth_msg = rospy.wait_for_message("/sim/instance_mask", Image, timeout=60)
        labels, why = decode_image(
            truth_msg.encoding, truth_msg.width, truth_msg.height, truth_msg.step, truth_msg.data, ("mono16",)
        )
        self.assertIsNotNone(labels, why)
        counts = np.bincount(labels.ravel())
        counts[0] = 0
        label = int(np.argmax(counts))  # the best visible fruit
        mask = ((labels == label) * 255).astype(np.uint8)
        msg = Image(header=truth_msg.header, **encode_fields(mask, "mono8"))
        mask_pub.publish(msg)
        cloud = target.next()
        self.assertEqual(cloud.header.stamp, truth_msg.header.stamp)
        pts = xyz(cloud)
        fruit = [f for f in rospy.wait_for_message("/sim/fruit", SimFruitArray, timeout=30).fruit if f.id == label - 1][
            0
        ]
        centre = np.array([fruit.pose.position.x, fruit.pose.position.y, fruit.pose.position.z])
        dist = np.linalg.norm(pts - centre, axis=1)
        rospy.loginfo(
            "target cloud: %d points of fruit %d (%s), %.1f..%.1f mm from its centre",
            len(pts),
            label - 1,
            fruit.kind,
            1000 * dist.min(),
            1000 * dist.max(),
        )
        self.assertGreater(len(pts), 30)
        self.assertLess(dist.max(), 0.06, "every point on that one fruit (apple radius < 5 cm)")


if __name__ == "__main__":
    rostest.rosrun("fruitpack_perception", "cloud_registration_node", CloudNodeTest)
