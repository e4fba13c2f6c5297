#!/usr/bin/env python3
"""rostest of the sim node's robot interface: command validation, camera, reset, faults."""
import json
import math
import tempfile
import time
import unittest
from pathlib import Path

import numpy as np
import rospy
import rostest
from sensor_msgs.msg import CameraInfo, Image

from fruitpack_msgs.srv import SimFault, SimReset
from fruitpack.sim.snapshot import take_snapshot
from sim_test_helpers import Latest, SimClient


class SimInterfaceTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_sim_interface")
        cls.sim = SimClient()
        cls.sim.joints.wait(timeout=60)

    def tearDown(self):
        self.sim.send(None)
        self.sim.wait_sim(0.1)

    def test_non_finite_and_wrong_size_commands_are_rejected(self):
        before = self.sim.status.wait(timeout=10).rejected_commands
        q0 = np.array(self.sim.q())
        self.sim.send([math.nan, 0, 0, 0, 0, 0, 0])
        self.sim.wait_sim(0.3)
        self.sim.send([0.1, 0.1])
        self.sim.wait_sim(0.3)
        self.sim.send([0, 0, 0, 0, 0, 0, 50.0])  # over joint 7's velocity limit
        self.sim.wait_sim(0.3)
        self.sim.send(None)
        status = self.sim.status.wait(newer_than=self.sim.status.count + 1, timeout=10)
        self.assertGreater(status.rejected_commands, before + 3)
        q1 = np.array(self.sim.q())
        self.assertTrue(np.all(np.isfinite(q1)))
        self.assertLess(np.max(np.abs(q1 - q0)), 1e-3)

    def test_camera_publishes_colour_aligned_depth_and_intrinsics(self):
        color = Latest("/camera/color/image_raw", Image).wait(timeout=30)
        depth = Latest("/camera/aligned_depth_to_color/image_raw", Image).wait(timeout=30)
        info = Latest("/camera/aligned_depth_to_color/camera_info", CameraInfo).wait(timeout=30)
        self.assertEqual((color.width, color.height, color.encoding), (640, 480, "rgb8"))
        self.assertEqual((depth.width, depth.height, depth.encoding), (640, 480, "16UC1"))
        self.assertEqual(depth.header.frame_id, "camera_color_optical_frame")
        fy = info.K[4]
        self.assertAlmostEqual(2 * math.degrees(math.atan(240.0 / fy)), 55.0, places=3)
        mm = np.frombuffer(depth.data, np.uint16)
        self.assertGreater(np.mean(mm > 0), 0.5)

    def test_reset_with_a_seed_reproduces_sim_snapshot(self):
        reset = rospy.ServiceProxy("/sim/reset", SimReset)
        rospy.wait_for_service("/sim/reset", 10)
        resp = reset("lemon", 6, 11)
        self.assertTrue(resp.success, resp.message)
        with tempfile.TemporaryDirectory() as tmp:
            take_snapshot("lemon", 6, 11, Path(tmp))
            expected = json.loads((Path(tmp) / "scene.json").read_text())["fruits"]
        settled = np.array(json.loads(resp.message)["fruit_positions"])
        np.testing.assert_allclose(settled, [e["position"] for e in expected], atol=1e-9)
        # The running sim publishes that scene (it runs on, so fruit may have rocked a little).
        truth = self.sim.fruit.wait(newer_than=self.sim.fruit.count, timeout=20)
        self.assertEqual(len(truth.fruit), 6)
        for f, e in zip(truth.fruit, expected):
            p = np.array([f.pose.position.x, f.pose.position.y, f.pose.position.z])
            self.assertLess(np.linalg.norm(p - e["position"]), 0.01)
            self.assertEqual((f.kind, f.location), ("lemon", "crate"))
        self.assertFalse(reset("durian", 3, 0).success)

    def test_unknown_fault_is_refused(self):
        fault = rospy.ServiceProxy("/sim/fault", SimFault)
        rospy.wait_for_service("/sim/fault", 10)
        self.assertFalse(fault("melt_robot", True).success)
        self.assertTrue(fault("stop_joint_states", True).success)
        count = self.sim.joints.count
        time.sleep(0.5)
        self.assertLessEqual(self.sim.joints.count - count, 1)
        self.assertTrue(fault("stop_joint_states", False).success)
        self.sim.joints.wait(newer_than=self.sim.joints.count, timeout=5)


if __name__ == "__main__":
    rostest.rosrun("fruitpack_sim", "sim_interface", SimInterfaceTest)
