#!/usr/bin/env python3
"""rostest: the next_best_view node on the sim's wrist camera over a 15-apple crate, the sim's
true masks standing in for the segmentation. From the top view it chooses another reachable
candidate, with a gain for each; after the arm goes there the fused cloud grows and a visited
view is never chosen again; malformed requests get success = false with a reason and the node
keeps answering."""

import time
import unittest

import numpy as np
import rospy
import rostest
from dynamic_reconfigure.client import Client
from sensor_msgs import point_cloud2
from sensor_msgs.msg import CameraInfo, Image, PointCloud2
from visualization_msgs.msg import MarkerArray

from fruitpack.grasping.detection import by_exposure
from fruitpack.motion import make_motion_planner
from fruitpack.nbv import load_nbv_settings
from fruitpack.robot import load_robot_params
from fruitpack.robot.pose_fields import pose_matrix
from fruitpack.vision.image_codec import decode_image, encode_fields
from fruitpack.workcell import view_pose
from fruitpack_msgs.msg import InstanceSegmentation
from fruitpack_msgs.srv import NextBestView, NextBestViewRequest
from fruitpack_ros.sim_arm import place_arm

STARTUP_RETRIES = 5


class NextBestViewNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_next_best_view_node")
        cls.planner = make_motion_planner()
        cls.q = load_robot_params().ready_pose
        rospy.wait_for_service("/fruitpack/next_best_view", 120)
        cls.nbv = rospy.ServiceProxy("/fruitpack/next_best_view", NextBestView)
        cls.candidates = {v.name: v.pose for v in load_nbv_settings().views()}

    @classmethod
    def look_from(cls, T_camera):
        plan = cls.planner.viewpoint(cls.q, T_camera)
        assert plan["feasible"], plan["reason"]
        cls.q = np.array(plan["states"][-1])
        cls.at_view = place_arm(cls.q)

    @classmethod
    def request_now(cls, visited, reset):
        """A request from a cloud and the true masks of one moment at the current view, the target
        the most exposed fruit."""
        masks = {}
        sub = rospy.Subscriber("/sim/instance_mask", Image, lambda m: masks.__setitem__(m.header.stamp, m))
        info = rospy.wait_for_message("/camera/color/camera_info", CameraInfo, timeout=60)
        deadline = time.time() + 60
        while time.time() < deadline:
            cloud = rospy.wait_for_message("/fruitpack/cloud", PointCloud2, timeout=60)
            if cloud.header.stamp >= cls.at_view and cloud.header.stamp in masks:
                break
        sub.unregister()
        truth = masks[cloud.header.stamp]
        labels, why = decode_image(truth.encoding, truth.width, truth.height, truth.step, truth.data, ("mono16",))
        assert labels is not None, why
        seg = InstanceSegmentation(header=cloud.header)
        seg.instances = Image(header=cloud.header, **encode_fields(labels.astype(np.uint8), "mono8"))
        return NextBestViewRequest(
            cloud=cloud,
            camera_info=info,
            segmentation=seg,
            target_id=by_exposure(labels.astype(np.uint8))[0],
            visited=visited,
            reset=reset,
        )

    def test_1_a_view_is_chosen_the_cloud_fuses_and_visited_views_are_skipped(self):
        self.look_from(view_pose("top"))
        res = self.nbv(self.request_now(["top"], True))
        # The node's TF history starts when its listener first hears /tf, which at ten times real
        # time can be seconds of sim time after its service is up: the first clouds may predate it.
        for _ in range(STARTUP_RETRIES):
            if res.success or "no transform" not in res.message:
                break
            res = self.nbv(self.request_now(["top"], True))
        self.assertTrue(res.success, res.message)
        rospy.loginfo("first choice %s (%s), %d fused points", res.view, res.reason, res.fused_points)
        self.assertIn(res.view, self.candidates)
        self.assertNotEqual(res.view, "top")
        self.assertEqual(len(res.gains), len(res.names))
        self.assertGreater(max(res.gains), 0.0)
        self.assertEqual(res.pose.header.frame_id, "world")
        self.assertLess(np.abs(pose_matrix(res.pose.pose) - self.candidates[res.view]).max(), 1e-6)
        markers = rospy.wait_for_message("/fruitpack/nbv_views", MarkerArray, timeout=10)
        self.assertEqual(len(markers.markers), len(res.names))
        first_points = res.fused_points

        self.look_from(self.candidates[res.view])
        visited = ["top", res.view]
        again = self.nbv(self.request_now(visited, False))
        self.assertTrue(again.success, again.message)
        rospy.loginfo("second choice %s (%s), %d fused points", again.view, again.reason, again.fused_points)
        self.assertGreater(again.fused_points, first_points * 1.1, "the second view's cloud is fused in")
        self.assertNotIn(again.view, visited)
        fresh = self.nbv(self.request_now(["top"], True))
        self.assertLess(fresh.fused_points, again.fused_points, "reset forgets the earlier views")
        # Every answer names its policy and the view the predefined order takes; with policy
        # list (dynamic_reconfigure, from the next request on) that is the one chosen.
        self.assertEqual(fresh.policy, load_nbv_settings().policy)
        self.assertIn(fresh.list_view, self.candidates)
        self.assertNotEqual(fresh.list_view, "top")
        client = Client("/next_best_view", timeout=10)
        try:
            client.update_configuration({"policy": "list"})
            listed = self.nbv(self.request_now(["top"], True))
            self.assertEqual((listed.policy, listed.view), ("list", listed.list_view))
            client.update_configuration({"policy": "top"})
            stays = self.nbv(self.request_now(["top"], True))
            self.assertTrue(stays.success, stays.message)
            self.assertEqual(stays.view, "")  # policy top takes no second view
        finally:
            client.update_configuration({"policy": load_nbv_settings().policy})

    def test_2_malformed_requests_get_a_reason_and_the_node_stays_up(self):
        good = self.request_now(["top"], True)

        def variant(**changes):
            req = NextBestViewRequest(**{k: getattr(good, k) for k in good.__slots__})
            for k, v in changes.items():
                setattr(req, k, v)
            return self.nbv(req)

        res = variant(camera_info=CameraInfo(header=good.camera_info.header))
        self.assertFalse(res.success)
        self.assertIn("intrinsics", res.message)
        pts = np.array(list(point_cloud2.read_points(good.cloud, ("x", "y", "z"))))
        pts[::40] = np.nan
        res = variant(cloud=point_cloud2.create_cloud_xyz32(good.cloud.header, pts))
        self.assertFalse(res.success)
        self.assertIn("non-finite", res.message)
        header = type(good.cloud.header)(stamp=good.cloud.header.stamp, frame_id="panda_hand")
        res = variant(cloud=point_cloud2.create_cloud_xyz32(header, pts[:10]))
        self.assertFalse(res.success)
        self.assertIn("is not the camera's", res.message)
        res = variant(target_id=200)
        self.assertFalse(res.success)
        self.assertIn("unknown target id 200", res.message)
        none = variant(target_id=0)
        self.assertTrue(none.success, none.message)
        self.assertIn("no target", none.reason)
        self.assertTrue(variant().success)


if __name__ == "__main__":
    rostest.rosrun("fruitpack_perception", "next_best_view_node", NextBestViewNodeTest)
