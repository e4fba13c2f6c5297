#!/usr/bin/env python3
"""rostest: the simulated Panda's collision reflex through its ROS interface. The open hand
driven down onto the crate wall stops; /franka_state_controller/franka_states says REFLEX;
commands are refused until a goal on /franka_control/error_recovery, then the arm moves again."""

import time
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from sim_test_helpers import Latest, SimClient, move_tcp

from fruitpack import _core, paths
from fruitpack.robot import load_robot_params
from fruitpack.robot.ik import solve_ik, top_down_grasp_pose
from fruitpack.workcell import crate
from fruitpack_msgs.msg import ErrorRecoveryAction, ErrorRecoveryGoal, FrankaState, MoveAction, MoveGoal
from fruitpack_msgs.srv import SimSetJointPositions


class ReflexTest(unittest.TestCase):
    def test_the_arm_stops_on_the_crate_wall_and_moves_again_after_recovery(self):
        rospy.init_node("test_sim_reflex")
        sim = SimClient()
        sim.joints.wait(timeout=60)
        states = Latest("/franka_state_controller/franka_states", FrankaState)
        self.assertEqual(states.wait(timeout=30).robot_mode, FrankaState.ROBOT_MODE_MOVE)
        kin = _core.RobotKinematics.from_file(str(paths.URDF_PATH))
        robot = load_robot_params()
        c = crate()
        wall_x = c.center_xy[0] - c.inner_size[0] / 2 - c.wall / 2
        rim = c.floor_z + c.inner_size[2]
        above = top_down_grasp_pose([wall_x, c.center_xy[1], rim + 0.12], closing_axis=(1.0, 0.0, 0.0))
        q, ok = solve_ik(kin, above, robot.ready_pose)
        self.assertTrue(ok)
        self.assertTrue(rospy.ServiceProxy("/sim/set_joint_positions", SimSetJointPositions)(q.tolist()).success)
        move = actionlib.SimpleActionClient("/franka_gripper/move", MoveAction)
        self.assertTrue(move.wait_for_server(rospy.Duration(10)))
        move.send_goal_and_wait(MoveGoal(width=0.08, speed=0.1), rospy.Duration(30))
        limits = robot.velocity_max * 0.5

        def in_reflex():
            return states.msg is not None and states.msg.robot_mode == FrankaState.ROBOT_MODE_REFLEX

        # Down through the wall's top: the hand lands on it (the fingers straddle it, so the TCP
        # is some 4 cm below the rim when the hand's body touches).
        target = above[:3, 3] - [0, 0, 0.18]
        move_tcp(sim, kin, target, limits, until=in_reflex)
        state = states.wait(newer_than=states.count, timeout=10)
        self.assertEqual(state.robot_mode, FrankaState.ROBOT_MODE_REFLEX)
        self.assertTrue(state.current_errors.joint_reflex or state.current_errors.cartesian_reflex)
        stopped_z = kin.forward(np.array(sim.q()))[2, 3]
        self.assertGreater(stopped_z, target[2] + 0.01, "the hand went on into the wall")
        # Refused while in REFLEX: joint 7 stays put.
        q7 = sim.q()[6]
        sim.send([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3])
        sim.wait_sim(0.5)
        sim.send(None)
        self.assertLess(abs(sim.q()[6] - q7), 1e-3)
        # Error recovery, as franka_control's.
        recovery = actionlib.SimpleActionClient("/franka_control/error_recovery", ErrorRecoveryAction)
        self.assertTrue(recovery.wait_for_server(rospy.Duration(10)))
        self.assertTrue(
            recovery.send_goal_and_wait(ErrorRecoveryGoal(), rospy.Duration(10)) == actionlib.GoalStatus.SUCCEEDED
        )
        deadline = time.time() + 5.0
        while in_reflex() and time.time() < deadline:
            time.sleep(0.02)
        self.assertFalse(in_reflex())
        self.assertLess(move_tcp(sim, kin, above[:3, 3], limits), 0.004)
        self.assertEqual(states.wait(newer_than=states.count, timeout=10).robot_mode, FrankaState.ROBOT_MODE_MOVE)


if __name__ == "__main__":
    rostest.rosrun("fruitpack_sim", "sim_reflex", ReflexTest)
