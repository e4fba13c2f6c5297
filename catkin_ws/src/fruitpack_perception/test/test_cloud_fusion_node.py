#!/usr/bin/env python3
"""rostest: the cloud_fusion node merges two views of an apple-sized sphere on a floor, seen
from above and from the side (two camera frames on TF): the target's points from both views
are labelled, the side view's target is found in its segmentation by the points fused before,
the merged cloud comes back in the asking view's frame, a reset starts anew, and malformed
requests are refused with a reason, add nothing, and leave the node answering."""

import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import TransformStamped
from sensor_msgs import point_cloud2
from sensor_msgs.msg import CameraInfo, Image, PointCloud2

from fruitpack.robot.transforms import look_at_matrix, mat_to_quat
from fruitpack.vision.cloud_codec import labels_from_cloud, xyz_from_cloud
from fruitpack.vision.image_codec import encode_fields
from fruitpack_msgs.msg import InstanceSegmentation
from fruitpack_msgs.srv import FuseViews, FuseViewsRequest

W, H, F = 320, 240, 250.0
K = np.array([[F, 0, W / 2 - 0.5], [0, F, H / 2 - 0.5], [0, 0, 1]])
R_FRUIT, CENTRE = 0.04, np.array([0.0, 0.0, 0.04])
CAMERAS = {"cam_top": (0.0, 0.0, 0.5), "cam_side": (0.45, 0.0, 0.06)}


def pose(eye):
    T = np.eye(4)
    T[:3, :3] = look_at_matrix(np.array(eye, float), CENTRE)
    T[:3, 3] = eye
    return T


def scene():
    """A sphere (the fruit) on a floor patch, sampled every 2 mm."""
    n = 6000
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    ball = np.column_stack([np.sqrt(1 - z**2) * np.cos(phi), np.sqrt(1 - z**2) * np.sin(phi), z]) * R_FRUIT + CENTRE
    g = np.arange(-0.1, 0.1, 0.002)
    x, y = np.meshgrid(g, g)
    floor = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    floor = floor[np.linalg.norm(floor[:, :2], axis=1) > R_FRUIT]
    return ball, floor


def view(frame, instance_id):
    """(cloud, camera_info, segmentation) of what `frame` sees: the half of the sphere facing it
    and the floor, the sphere's pixels labelled `instance_id`."""
    ball, floor = scene()
    T = pose(CAMERAS[frame])
    eye = T[:3, 3]
    facing = ball[np.einsum("ij,ij->i", ball - CENTRE, eye - ball) > 0]
    # Floor points behind the sphere are hidden: their ray from the eye passes within R of its centre.
    d = floor - eye
    t = np.clip(np.einsum("ij,j->i", d, CENTRE - eye) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    floor = floor[np.linalg.norm(eye + t[:, None] * d - CENTRE, axis=1) > R_FRUIT]
    Tinv = np.linalg.inv(T)
    to_cam = lambda p: p @ Tinv[:3, :3].T + Tinv[:3, 3]  # noqa: E731
    cam_ball, cam_floor = to_cam(facing), to_cam(floor)
    cam_floor = cam_floor[cam_floor[:, 2] > 0.05]
    instances = np.zeros((H, W), np.uint8)
    u = np.rint(F * cam_ball[:, 0] / cam_ball[:, 2] + K[0, 2]).astype(int)
    v = np.rint(F * cam_ball[:, 1] / cam_ball[:, 2] + K[1, 2]).astype(int)
    ok = (u >= 0) & (u < W) & (v >= 0) & (v < H)
    instances[v[ok], u[ok]] = instance_id
    instances[:4, :4] = 1 if instance_id != 1 else 3  # another fruit in a corner
    stamp = rospy.Time.now()
    cloud = point_cloud2.create_cloud_xyz32(rospy.Header(stamp=stamp, frame_id=frame), np.vstack([cam_ball, cam_floor]))
    info = CameraInfo(width=W, height=H, K=K.ravel().tolist())
    info.header = cloud.header
    seg = InstanceSegmentation(
        header=cloud.header, instances=Image(header=cloud.header, **encode_fields(instances, "mono8"))
    )
    return cloud, info, seg


def in_world(msg, frame):
    pts, _ = xyz_from_cloud(msg)
    T = pose(CAMERAS[frame])
    return pts @ T[:3, :3].T + T[:3, 3], labels_from_cloud(msg)[0]


class CloudFusionNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_cloud_fusion_node")
        cls.broadcaster = tf2_ros.StaticTransformBroadcaster()
        msgs = []
        for frame, eye in CAMERAS.items():
            T = pose(eye)
            t = TransformStamped()
            t.header.frame_id, t.child_frame_id = "world", frame
            t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = T[:3, 3]
            w, x, y, z = mat_to_quat(T[:3, :3])
            t.transform.rotation.w, t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z = w, x, y, z
            msgs.append(t)
        cls.broadcaster.sendTransform(msgs)
        rospy.wait_for_service("/fruitpack/fuse_views", 60)
        cls.fuse = rospy.ServiceProxy("/fruitpack/fuse_views", FuseViews)
        rospy.sleep(0.5)

    def call(self, frame, instance_id, target_id, reset):
        cloud, info, seg = view(frame, instance_id)
        return self.fuse(
            FuseViewsRequest(reset=reset, cloud=cloud, camera_info=info, segmentation=seg, target_id=target_id)
        )

    def test_two_views_merge_and_the_target_is_followed_between_them(self):
        top = self.call("cam_top", 2, 2, True)
        self.assertTrue(top.success, top.message)
        self.assertEqual((top.views, top.target_id), (1, 2))
        pts, labels = in_world(top.fused, "cam_top")
        ball = pts[labels == 1]
        self.assertGreater(len(ball), 100)
        # From above only the upper half is seen, each point on the sphere within a voxel.
        self.assertGreater(ball[:, 2].min(), CENTRE[2] - 0.01)
        self.assertLess(np.abs(np.linalg.norm(ball - CENTRE, axis=1) - R_FRUIT).max(), 0.004)
        side = self.call("cam_side", 5, 0, False)  # the side view's segmentation calls the fruit 5
        self.assertTrue(side.success, side.message)
        self.assertEqual((side.views, side.target_id), (2, 5))
        self.assertEqual(side.fused.header.frame_id, "cam_side")
        pts, labels = in_world(side.fused, "cam_side")
        ball = pts[labels == 1]
        # Both views' target points: the top and the side facing +x, down to the floor.
        self.assertGreater(ball[:, 2].max(), CENTRE[2] + 0.03)
        self.assertLess(ball[:, 2].min(), CENTRE[2] - 0.02)
        self.assertGreater(ball[:, 0].max(), CENTRE[0] + 0.035)
        self.assertGreater(side.target_points, top.target_points * 1.3)
        self.assertLess(np.abs(np.linalg.norm(ball - CENTRE, axis=1) - R_FRUIT).max(), 0.004)
        world = rospy.wait_for_message("/fruitpack/fused_cloud", PointCloud2, timeout=5)
        self.assertEqual(world.header.frame_id, "world")
        self.assertEqual(world.width * world.height, side.fused.width * side.fused.height)
        again = self.call("cam_side", 5, 5, True)
        self.assertEqual((again.views, again.target_id), (1, 5))

    def test_malformed_requests_are_refused_and_add_nothing(self):
        self.assertEqual(self.call("cam_top", 2, 2, True).views, 1)
        cloud, info, seg = view("cam_top", 2)
        bad = []
        other = CameraInfo(width=W, height=H, K=K.ravel().tolist())
        other.header.frame_id = "cam_side"
        bad.append(FuseViewsRequest(cloud=cloud, camera_info=other, segmentation=seg))  # frames differ
        small = InstanceSegmentation(instances=Image(**encode_fields(np.zeros((10, 10), np.uint8), "mono8")))
        bad.append(FuseViewsRequest(cloud=cloud, camera_info=info, segmentation=small))
        bad.append(FuseViewsRequest(cloud=cloud, camera_info=info, segmentation=seg, target_id=9))
        nan = point_cloud2.create_cloud_xyz32(cloud.header, [[np.nan, 0.0, 1.0]])
        bad.append(FuseViewsRequest(cloud=nan, camera_info=info, segmentation=seg))
        lost = point_cloud2.create_cloud_xyz32(
            rospy.Header(stamp=cloud.header.stamp, frame_id="nowhere"), [[0, 0, 1.0]]
        )
        lost_info = CameraInfo(width=W, height=H, K=K.ravel().tolist())
        lost_info.header.frame_id = "nowhere"
        bad.append(FuseViewsRequest(cloud=lost, camera_info=lost_info, segmentation=seg))
        bad.append(FuseViewsRequest(cloud=cloud, camera_info=CameraInfo(header=cloud.header), segmentation=seg))
        for req in bad:
            res = self.fuse(req)
            self.assertFalse(res.success)
            self.assertTrue(res.message)
        good = self.call("cam_side", 5, 0, False)
        self.assertTrue(good.success, good.message)
        self.assertEqual((good.views, good.target_id), (2, 5))  # none of the refused ones was added


if __name__ == "__main__":
    rostest.rosrun("fruitpack_perception", "cloud_fusion_node", CloudFusionNodeTest)
