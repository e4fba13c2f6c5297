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
from sensor_msgs.msg import CameraInfo, Image, JointState
from sim_test_helpers import Latest, SimClient

from fruitpack.sim.snapshot import take_snapshot
from fruitpack_msgs.srv import SimFault, SimReset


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

    def test_decimated_joint_states_are_copies_at_their_rate_and_drive_tf(self):
        """robot_state_publisher reads the decimated copy: its messages are /joint_states messages
        (same stamps and positions), 1 / decimated_state_rate of sim time apart, and TF follows a
        moving joint."""
        import tf2_ros

        full = Latest("/joint_states", JointState, history=3000)
        decimated = Latest("/sim/joint_states_decimated", JointState, history=300)
        decimated.wait(timeout=30)
        full.wait(timeout=30)
        self.sim.send([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3])
        self.sim.wait_sim(0.5)
        self.sim.send(None)
        self.sim.wait_sim(0.2)
        copies = [m for m in list(decimated.history) if m.header.stamp.to_sec() > 0]
        by_stamp = {m.header.stamp.to_nsec(): m for m in list(full.history)}
        stamps = np.array([m.header.stamp.to_sec() for m in copies])
        self.assertGreater(len(stamps), 20)
        period = 1.0 / float(rospy.get_param("/fruitpack_sim/decimated_state_rate"))
        self.assertAlmostEqual(float(np.median(np.diff(stamps))), period, places=4)
        matched = [m for m in copies if m.header.stamp.to_nsec() in by_stamp]
        self.assertGreater(len(matched), 10, "no copy has the stamp of a /joint_states message")
        for m in matched:
            self.assertEqual(list(m.position), list(by_stamp[m.header.stamp.to_nsec()].position))
        buffer = tf2_ros.Buffer()
        tf2_ros.TransformListener(buffer)
        q7 = self.sim.q()[6]  # the arm is at rest again: TF's latest pose is this one
        self.assertGreater(abs(q7 - copies[0].position[6]), 0.1, "joint 7 did not move")
        self.assertAlmostEqual(self._joint7_angle(buffer), q7, delta=0.01)

    @staticmethod
    def _joint7_angle(buffer):
        """Joint 7's angle from TF: the yaw of link7 in link6 (the URDF's joint 7 turns about z)."""
        t = buffer.lookup_transform("panda_link6", "panda_link7", rospy.Time(0), rospy.Duration(10.0))
        r = t.transform.rotation
        from scipy.spatial.transform import Rotation

        m = Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix()
        # panda_joint7 has rpy (pi/2, 0, 0) then a rotation q about z: m = Rx(pi/2) Rz(q)
        rz = Rotation.from_euler("x", -np.pi / 2).as_matrix() @ m
        return float(np.arctan2(rz[1, 0], rz[0, 0]))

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

    def test_shift_a_refill_adds_a_batch_to_the_crate_and_a_swap_keeps_it(self):
        from std_srvs.srv import Trigger

        refill = rospy.ServiceProxy("/sim/refill_crate", Trigger)
        swap = rospy.ServiceProxy("/sim/swap_tray", Trigger)
        rospy.wait_for_service("/sim/refill_crate", 10)
        before = self.sim.fruit.wait(newer_than=self.sim.fruit.count, timeout=20)
        resp = refill()
        self.assertTrue(resp.success, resp.message)
        batch = json.loads(resp.message)["batch"]
        truth = self.sim.fruit.wait(newer_than=self.sim.fruit.count, timeout=20)
        old = {f.id for f in before.fruit}
        new = sorted(f.id for f in truth.fruit if f.id not in old)
        self.assertEqual(new, [1000 * batch + i for i in range(3)])  # ~refill_count: the first fill's 3
        self.assertEqual({f.location for f in truth.fruit}, {"crate"})
        resp = swap()
        self.assertTrue(resp.success, resp.message)
        self.assertEqual(json.loads(resp.message)["fruit"], len(truth.fruit))  # nothing was on the tray
        after = self.sim.fruit.wait(newer_than=self.sim.fruit.count, timeout=20)
        moved = max(
            np.linalg.norm(np.subtract(*[[f.pose.position.x, f.pose.position.y, f.pose.position.z] for f in pair]))
            for pair in zip(sorted(truth.fruit, key=lambda f: f.id), sorted(after.fruit, key=lambda f: f.id))
        )
        self.assertLess(moved, 0.005)
        # The restart point of this moment: the scene as it lies, the shift's tray and batch numbers.
        saved = rospy.ServiceProxy("/sim/save_state", Trigger)()
        self.assertTrue(saved.success, saved.message)
        with open(saved.message) as f:
            state = json.load(f)
        self.assertEqual((state["tray"], state["batch"]), (json.loads(resp.message)["tray"], batch))
        self.assertEqual(sorted(f["id"] for f in state["scene"]["fruits"]), sorted(f.id for f in after.fruit))
        self.assertTrue(all(f["at_rest"] for f in state["scene"]["fruits"]))
        self.assertGreater(state["t"], 0.0)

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
