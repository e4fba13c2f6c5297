#!/usr/bin/env python3
"""rostest: the franka_gripper grasp action on an apple under the fingers succeeds, and the
apple stays in the hand through a 10 cm lift driven by joint-velocity commands."""

import unittest

import actionlib
import numpy as np
import rospy
import rostest
from sim_test_helpers import SimClient, move_tcp

from fruitpack import _core, paths
from fruitpack.robot import load_robot_params
from fruitpack.robot.ik import solve_ik, top_down_grasp_pose
from fruitpack_msgs.msg import GraspAction, GraspEpsilon, GraspGoal, MoveAction, MoveGoal
from fruitpack_msgs.srv import SimReset, SimSetJointPositions

SEED = int(rospy.get_param("/grasp_test_seed", 0))


def fruit_state(sim):
    f = sim.fruit.wait(newer_than=sim.fruit.count, timeout=10).fruit[0]
    return np.array([f.pose.position.x, f.pose.position.y, f.pose.position.z]), f.location


class GripperTest(unittest.TestCase):
    def test_grasp_and_lift_an_apple(self):
        rospy.init_node("test_sim_gripper")
        sim = SimClient()
        sim.joints.wait(timeout=60)
        rospy.wait_for_service("/sim/reset", 10)
        self.assertTrue(rospy.ServiceProxy("/sim/reset", SimReset)("apple", 1, SEED).success)
        apple, where = fruit_state(sim)
        self.assertEqual(where, "crate")

        kin = _core.RobotKinematics.from_file(str(paths.URDF_PATH))
        robot = load_robot_params()
        above = top_down_grasp_pose(apple + [0, 0, 0.12])
        q, ok = solve_ik(kin, above, robot.ready_pose)
        self.assertTrue(ok)
        self.assertTrue(rospy.ServiceProxy("/sim/set_joint_positions", SimSetJointPositions)(q.tolist()).success)
        move = actionlib.SimpleActionClient("/franka_gripper/move", MoveAction)
        grasp = actionlib.SimpleActionClient("/franka_gripper/grasp", GraspAction)
        self.assertTrue(move.wait_for_server(rospy.Duration(10)) and grasp.wait_for_server(rospy.Duration(10)))
        move.send_goal_and_wait(MoveGoal(width=0.08, speed=0.1), rospy.Duration(30))
        self.assertTrue(move.get_result().success)

        limits = robot.velocity_max * 0.5
        self.assertLess(move_tcp(sim, kin, apple + [0, 0, 0.0], limits), 0.004)
        diameter = 0.073  # nominal; epsilon covers the per-seed size range
        grasp.send_goal_and_wait(
            GraspGoal(width=diameter, epsilon=GraspEpsilon(inner=0.01, outer=0.01), speed=0.05, force=20.0),
            rospy.Duration(30),
        )
        result = grasp.get_result()
        self.assertTrue(result.success, result.error)

        move_tcp(sim, kin, apple + [0, 0, 0.10], limits)
        lifted, where = fruit_state(sim)
        self.assertEqual(where, "gripper")
        self.assertGreater(lifted[2] - apple[2], 0.09)
        sim.wait_sim(1.0)
        held, where = fruit_state(sim)
        self.assertEqual(where, "gripper")
        self.assertLess(np.linalg.norm(held - lifted), 0.005)


if __name__ == "__main__":
    rostest.rosrun("fruitpack_sim", "sim_gripper", GripperTest)
