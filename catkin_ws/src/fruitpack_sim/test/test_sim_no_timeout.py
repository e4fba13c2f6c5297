#!/usr/bin/env python3
"""rostest: with command_timeout 0 the sim keeps the last command forever, like a plain
JointGroupVelocityController. This is the hazard the hardware issue documents, shown."""

import unittest

import rospy
import rostest
from sim_test_helpers import SimClient


class NoTimeoutTest(unittest.TestCase):
    def test_arm_keeps_moving_after_commands_stop(self):
        rospy.init_node("test_sim_no_timeout")
        sim = SimClient()
        sim.joints.wait(timeout=60)
        sim.send([0, 0, 0.25, 0, 0, 0, 0])
        sim.wait_sim(0.2)
        sim.send(None)
        q_stop = sim.q()[2]
        sim.wait_sim(0.5)
        js = sim.joints.wait()
        self.assertGreater(abs(js.velocity[2]), 0.2, "the arm stopped although no timeout is configured")
        self.assertGreater(sim.q()[2] - q_stop, 0.1)


if __name__ == "__main__":
    rostest.rosrun("fruitpack_sim", "sim_no_timeout", NoTimeoutTest)
