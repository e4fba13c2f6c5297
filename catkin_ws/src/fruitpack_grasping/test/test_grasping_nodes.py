#!/usr/bin/env python3
"""rostest: the grasp detector (geometric generator) with the rt machine's collision scoring
on the sim's wrist camera over the crate, the sim's true masks standing in for the
segmentation: the best grasp lies on the target apple and points down; an empty cloud, a
cloud with NaNs and an unknown target id get success = false with a reason, and the node
keeps answering; the generator switched through dynamic_reconfigure answers the next request,
and an unknown one is refused."""

import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from dynamic_reconfigure.client import Client
from geometry_msgs.msg import Pose
from sensor_msgs import point_cloud2
from sensor_msgs.msg import CameraInfo, Image, PointCloud2
from visualization_msgs.msg import MarkerArray

from fruitpack.motion import make_motion_planner
from fruitpack.robot import load_robot_params
from fruitpack.robot.pose_fields import pose_matrix, transform_matrix
from fruitpack.vision.image_codec import decode_image, encode_fields
from fruitpack.workcell import view_pose
from fruitpack_msgs.msg import InstanceSegmentation, SimFruitArray
from fruitpack_msgs.srv import DetectGrasps, DetectGraspsRequest, ScoreGrasps, ScoreGraspsRequest
from fruitpack_ros.sim_arm import place_arm


class GraspingNodesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_grasping_nodes")
        plan = make_motion_planner().viewpoint(load_robot_params().ready_pose, view_pose("top"))
        assert plan["feasible"], plan["reason"]
        cls.at_view = place_arm(plan["states"][-1])
        # The grasp is checked in `world` at the cloud's stamp, which can lie more than tf2's
        # default 10 s of history back once detection has run on a slow machine.
        cls.tf = tf2_ros.Buffer(cache_time=rospy.Duration(600))
        cls.listener = tf2_ros.TransformListener(cls.tf)
        time.sleep(1.0)
        rospy.wait_for_service("/fruitpack/detect_grasps", 90)
        cls.detect = rospy.ServiceProxy("/fruitpack/detect_grasps", DetectGrasps)
        cls.request = cls.matching_request()

    @classmethod
    def matching_request(cls):
        """Cloud, colour, camera_info and true masks of one moment."""
        masks, colours = {}, {}
        subs = [
            rospy.Subscriber("/sim/instance_mask", Image, lambda m: masks.__setitem__(m.header.stamp, m)),
            rospy.Subscriber("/camera/color/image_raw", Image, lambda m: colours.__setitem__(m.header.stamp, m)),
        ]
        info = rospy.wait_for_message("/camera/color/camera_info", CameraInfo, timeout=60)
        deadline = time.time() + 60
        while time.time() < deadline:
            cloud = rospy.wait_for_message("/fruitpack/cloud", PointCloud2, timeout=60)
            if cloud.header.stamp >= cls.at_view and cloud.header.stamp in masks and cloud.header.stamp in colours:
                break
        for s in subs:
            s.unregister()
        truth = masks[cloud.header.stamp]
        labels, why = decode_image(truth.encoding, truth.width, truth.height, truth.step, truth.data, ("mono16",))
        assert labels is not None, why
        seg = InstanceSegmentation(header=cloud.header)
        seg.instances = Image(header=cloud.header, **encode_fields(labels.astype(np.uint8), "mono8"))
        return DetectGraspsRequest(
            cloud=cloud, image=colours[cloud.header.stamp], camera_info=info, segmentation=seg, target_id=0
        )

    def test_1_the_best_grasp_is_on_the_most_exposed_apple(self):
        res = self.detect(self.request)
        self.assertTrue(res.success, res.message)
        self.assertEqual(res.grasp.header.frame_id, "camera_color_optical_frame")
        self.assertEqual(res.generator, "geometric")
        self.assertGreater(len(res.candidates.poses), 5)
        self.assertEqual(len(res.scores), len(res.candidates.poses))
        self.assertTrue(all(a >= b for a, b in zip(res.scores, res.scores[1:])), "best first")
        t = self.tf.lookup_transform("world", res.grasp.header.frame_id, res.grasp.header.stamp, rospy.Duration(5))
        T_world_cam = transform_matrix(t)
        T = T_world_cam @ pose_matrix(res.grasp.pose)
        fruit = [
            f
            for f in rospy.wait_for_message("/sim/fruit", SimFruitArray, timeout=30).fruit
            if f.id == res.target_id - 1
        ][0]
        centre = np.array([fruit.pose.position.x, fruit.pose.position.y, fruit.pose.position.z])
        offset = np.linalg.norm(T[:3, 3] - centre)
        found = (
            f"best grasp {1000 * offset:.1f} mm from apple {fruit.id}'s centre, approach "
            f"{np.round(T[:3, 2], 2)}, width {res.width:.3f}, cloud {res.grasp.header.stamp.to_sec():.2f} s, "
            f"checked at {rospy.get_time():.2f} s"
        )
        rospy.loginfo(found)
        self.assertLess(offset, 0.03, found)
        self.assertLess(T[2, 2], -0.5, "the approach points down: " + found)
        self.assertTrue(0.02 < res.width <= 0.08, found)
        markers = rospy.wait_for_message("/fruitpack/grasp_candidates", MarkerArray, timeout=10)
        self.assertGreater(len(markers.markers), 1)

    def test_2_bad_requests_get_a_reason_and_the_node_stays_up(self):
        # A fresh moment: with nothing to hold it back the sim runs at ten times real time or
        # more, and test_1's request can lie past the detector's TF history by now.
        request = self.matching_request()
        empty = DetectGraspsRequest(**{k: getattr(request, k) for k in request.__slots__})
        empty.cloud = point_cloud2.create_cloud_xyz32(request.cloud.header, [])
        res = self.detect(empty)
        self.assertFalse(res.success)
        self.assertIn("empty", res.message)
        nan = DetectGraspsRequest(**{k: getattr(request, k) for k in request.__slots__})
        pts = np.array(list(point_cloud2.read_points(request.cloud, ("x", "y", "z"))))
        pts[::50] = np.nan
        nan.cloud = point_cloud2.create_cloud_xyz32(request.cloud.header, pts)
        res = self.detect(nan)
        self.assertFalse(res.success)
        self.assertIn("non-finite", res.message)
        unknown = DetectGraspsRequest(**{k: getattr(request, k) for k in request.__slots__})
        unknown.target_id = 99
        res = self.detect(unknown)
        self.assertFalse(res.success)
        self.assertIn("unknown target id 99", res.message)
        self.assertTrue(self.detect(request).success)

    def test_3_the_scoring_service_refuses_mismatched_requests(self):
        score = rospy.ServiceProxy("/fruitpack/score_grasps", ScoreGrasps)
        pose = Pose()
        pose.orientation.w = 1.0
        res = score(ScoreGraspsRequest(cloud=self.request.cloud, grasps=[pose], openings=[]))
        self.assertFalse(res.success)
        self.assertIn("opening", res.message)
        res = score(ScoreGraspsRequest(cloud=self.request.cloud, grasps=[pose], openings=[0.08]))
        self.assertTrue(res.success, res.message)
        self.assertEqual(len(res.body), 1)

    def test_4_the_generator_switched_by_dynparam_answers_the_next_request(self):
        client = Client("/grasp_detector", timeout=30)
        try:
            self.assertEqual(client.update_configuration({"generator": "network"})["generator"], "network")
            request = self.matching_request()
            res = self.detect(request)
            self.assertTrue(res.success, res.message)
            self.assertEqual(res.generator, "network")
            refused = client.update_configuration({"generator": "planner"})
            self.assertEqual(refused["generator"], "network", "an unknown generator must leave the one in force")
            self.assertEqual(self.detect(request).generator, "network")
        finally:
            client.update_configuration({"generator": "geometric"})
        self.assertEqual(self.detect(self.matching_request()).generator, "geometric")


if __name__ == "__main__":
    rostest.rosrun("fruitpack_grasping", "grasping_nodes", GraspingNodesTest)
