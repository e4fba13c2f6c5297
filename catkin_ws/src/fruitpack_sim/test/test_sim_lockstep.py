#!/usr/bin/env python3
"""rostest: the sim driven in lockstep by a stamped-command controller, with the hardware's
command timeout (0.02 s): velocities are executed exactly and the arm stops right after the
commands stop."""

import time
import unittest

import rospy
import rostest
from sim_test_helpers import LockstepController, SimClient


class LockstepTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_sim_lockstep")
        cls.sim = SimClient()
        cls.controller = LockstepController()
        cls.sim.joints.wait(timeout=60)
        time.sleep(1.0)  # let the sim see the stamped publisher

    def run_for(self, velocities, seconds, min_wall_s=0.0):
        """Command for `seconds` of sim time, and at least `min_wall_s` of wall time: how far
        the sim runs ahead of the wall clock depends on the machine."""
        start = time.monotonic()
        self.controller.first_stamp = None
        self.controller.velocities = velocities
        self.sim.wait_sim(seconds)
        while time.monotonic() - start < min_wall_s:
            time.sleep(0.01)
        self.controller.velocities = None

    def test_1_joint1_at_0p2_rad_s_for_1_s_moves_0p2_rad_with_a_fresh_command_every_step(self):
        q0 = self.sim.q()[0]
        self.run_for([0.2, 0, 0, 0, 0, 0, 0], 1.0)
        self.sim.wait_sim(0.1)
        moved = self.sim.q()[0] - q0
        # Commanded from the first answered state to the last, then held up to the driver's
        # command timeout (0.02 s); the test's own thread may stop it a little after 1 s.
        commanded = self.controller.last_stamp - self.controller.first_stamp
        self.assertGreaterEqual(commanded, 1.0 - 0.002)
        self.assertAlmostEqual(
            moved,
            0.2 * (commanded + 0.011),
            delta=0.006,
            msg=f"joint 1 moved {moved:.4f} rad in {commanded:.3f} s of commands",
        )
        self.assertGreater(self.controller.answered, 900)

    def test_3_every_step_sees_a_fresh_command_while_the_controller_answers(self):
        t0 = self.sim.joints.wait().header.stamp.to_sec()
        self.run_for([0.0] * 7, 4.0, min_wall_s=3.5)  # the sim reports its status once a second of wall time
        t1 = self.sim.joints.wait().header.stamp.to_sec()
        time.sleep(1.5)
        inside = [s for s in self.sim.status.history if t0 + 0.1 < s.header.stamp.to_sec() <= t1]
        self.assertGreaterEqual(len(inside), 2, "too few status reports inside the window")
        steps = inside[-1].steps - inside[0].steps
        misses = inside[-1].lockstep_misses - inside[0].lockstep_misses
        self.assertGreater(steps, 500)
        self.assertLess(misses, 0.02 * steps, f"{misses} of {steps} steps missed their command")
        rtf = [s.real_time_factor for s in inside[1:]]
        rospy.loginfo("lockstep: %d misses in %d steps, real-time factor %s", misses, steps, rtf)

    def test_4_arm_stops_within_50_ms_of_sim_time_after_commands_stop(self):
        self.run_for([0, 0.3, 0, 0, 0, 0, 0], 0.5)
        self.sim.wait_sim(0.2)
        t_last = self.sim.status.wait(newer_than=self.sim.status.count, timeout=10).last_command_time
        after = [js for js in list(self.sim.joints.history) if js.header.stamp.to_sec() >= t_last]
        self.assertTrue(after and after[0].velocity[1] > 0.25, "no motion at the last command")
        stopped = next(js for js in after if abs(js.velocity[1]) < 1e-3)
        delay = stopped.header.stamp.to_sec() - t_last
        self.assertLess(delay, 0.05, f"still moving {delay:.3f} s after the last command")


if __name__ == "__main__":
    rostest.rosrun("fruitpack_sim", "sim_lockstep", LockstepTest)
