#!/usr/bin/env python3
"""rostest: the inspection through ROS (issue 33). The sim's inspection/trigger gives each
station camera one frame, stamped alike, with its camera_info; grading_node, with the shipped
defect model, grades a held apple with a rot spot a reject and a sound one not, from frames
rendered as the station sees them; malformed requests get success = false with a reason and the
node keeps answering."""

import threading
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import Point, Pose
from sensor_msgs.msg import CameraInfo, Image
from std_srvs.srv import Trigger

from fruitpack.robot.pose_fields import fill_pose
from fruitpack.sim.inspection import fruit_views, top_down_grasp
from fruitpack.sim.scene import sample_scene
from fruitpack.sim.world import SimWorld
from fruitpack.workcell import R_STATION, load_workcell
from fruitpack_msgs.srv import GradeFruit, GradeFruitRequest

CAMERAS = list(load_workcell()["inspection"]["cameras"])


def image_msg(rgb):
    h, w = rgb.shape[:2]
    return Image(height=h, width=w, encoding="rgb8", step=3 * w, data=np.ascontiguousarray(rgb).tobytes())


def info_msg(k):
    return CameraInfo(width=k.width, height=k.height, K=[k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0])


def pose_msg(R, p):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return fill_pose(Pose(), T)


def up_in_body(seed):
    """World up in fruit 0's body frame once the crate of `seed` has settled."""
    from fruitpack.robot.transforms import quaternion_to_matrix

    world = SimWorld(sample_scene("apple", 5, seed, realism="field"), robot="free_hand")
    world.settle()
    w, x, y, z = world.fruit_quats()[0]
    world.close()
    return quaternion_to_matrix([x, y, z, w]).T @ np.array([0.0, 0.0, 1.0])


def request_for(defect=None, seed=31, yaw=0.3):
    """A GradeFruitRequest of fruit 0 of a field crate, as the loop sends it; `defect` (kind,
    diameter m) put on the side it shows up in the crate (the crate view sees it; the defect
    patch is visual only, so the crate settles alike)."""
    scene = sample_scene("apple", 5, seed, realism="field")
    scene.fruits[0].defects = []
    if defect is not None:
        kind, diameter = defect
        d = {"kind": kind, "direction": list(up_in_body(seed)), "diameter": diameter, "rgb": [0.42, 0.27, 0.12]}
        scene.fruits[0].defects = [d]
    world = SimWorld(scene, robot="free_hand")
    world.settle()
    found, radius = fruit_views(world, 0, yaw)
    world.close()
    crate, station = found[0], found[1:]
    hold = np.asarray(load_workcell()["inspection"]["hold_point"], float)
    req = GradeFruitRequest(fruit="apple", radius=radius)
    req.crate_image, req.crate_info = image_msg(crate.frame.rgb), info_msg(crate.frame.intrinsics)
    fill_pose(req.crate_camera, crate.frame.camera_pose)
    req.crate_centre = Point(*crate.centre)
    req.grasp_pose = pose_msg(top_down_grasp(yaw), crate.centre)
    req.station_cameras = [v.camera[len("inspect_") :] for v in station]
    req.station_images = [image_msg(v.frame.rgb) for v in station]
    req.station_infos = [info_msg(v.frame.intrinsics) for v in station]
    req.hold_pose = pose_msg(R_STATION, hold)
    return req


class GradingNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_grading_node")
        rospy.wait_for_service("/fruitpack/grade_fruit", 60)
        rospy.wait_for_service("/inspection/trigger", 60)
        cls.grade = rospy.ServiceProxy("/fruitpack/grade_fruit", GradeFruit)
        cls.rotten, cls.sound = request_for(("rot", 0.026)), request_for()

    def test_1_a_trigger_gives_each_station_camera_one_frame_stamped_alike(self):
        got, lock = {}, threading.Lock()

        def keep(kind, name):
            def cb(msg):
                with lock:
                    got.setdefault(msg.header.stamp.to_nsec(), {})[(kind, name)] = msg

            return cb

        subs = [rospy.Subscriber(f"/inspection/{n}/color/image_raw", Image, keep("image", n)) for n in CAMERAS]
        subs += [rospy.Subscriber(f"/inspection/{n}/color/camera_info", CameraInfo, keep("info", n)) for n in CAMERAS]
        rospy.sleep(1.0)  # the subscriptions connected
        res = rospy.ServiceProxy("/inspection/trigger", Trigger)()
        self.assertTrue(res.success, res.message)
        secs, nsecs = (int(v) for v in res.message.split("."))
        stamp = rospy.Time(secs, nsecs).to_nsec()
        deadline = rospy.get_time() + 10.0
        while rospy.get_time() < deadline and len(got.get(stamp, {})) < 2 * len(CAMERAS):
            rospy.sleep(0.05)
        for s in subs:
            s.unregister()
        frames = got.get(stamp, {})
        self.assertEqual(len(frames), 2 * len(CAMERAS), sorted(frames))
        cam = load_workcell()["camera"]
        fy = cam["height"] / 2 / np.tan(np.radians(cam["fovy_deg"]) / 2)
        for n in CAMERAS:
            image, info = frames[("image", n)], frames[("info", n)]
            self.assertEqual((image.encoding, image.width, image.height), ("rgb8", cam["width"], cam["height"]))
            self.assertEqual(image.header.frame_id, f"inspect_{n}_optical_frame")
            self.assertAlmostEqual(info.K[4], fy, delta=0.5)
            self.assertGreater(np.frombuffer(bytes(image.data), np.uint8).std(), 5.0)  # a scene, not a blank

    def test_2_a_held_apple_with_a_rot_spot_is_a_reject_and_a_sound_one_is_not(self):
        res = self.grade(self.rotten)
        self.assertTrue(res.success, res.message)
        self.assertTrue(res.reject, res.message)
        self.assertIn("rot", res.defect_kinds)
        self.assertGreater(res.coverage, 0.7)
        side = np.array([res.best_side.x, res.best_side.y, res.best_side.z])
        self.assertAlmostEqual(float(np.linalg.norm(side)), 1.0, places=3)
        res = self.grade(self.sound)
        self.assertTrue(res.success, res.message)
        self.assertFalse(res.reject, res.message)
        self.assertEqual(res.grade, "extra_fancy", res.message)

    def test_3_malformed_requests_get_an_error_and_the_node_stays_up(self):
        def changed(**kw):
            req = self.sound
            out = GradeFruitRequest()
            for slot in out.__slots__:
                setattr(out, slot, kw.get(slot, getattr(req, slot)))
            return out

        bad_image = Image(height=4, width=4, encoding="mono8", step=4, data=bytes(16))
        for req, words in (
            (changed(radius=0.0), "no held fruit's"),
            (changed(fruit="durian"), "no grading standard"),
            (changed(station_cameras=["under_the_belt"] * len(CAMERAS)), "unknown inspection camera"),
            (changed(station_images=[]), "differ in length"),
            (changed(crate_image=bad_image), "encoding"),
            (changed(hold_pose=Pose()), "the hold pose"),
        ):
            res = self.grade(req)
            self.assertFalse(res.success, words)
            self.assertIn(words, res.message)
        self.assertTrue(self.grade(self.sound).success)


if __name__ == "__main__":
    rostest.rosrun("fruitpack_perception", "grading_node", GradingNodeTest)
