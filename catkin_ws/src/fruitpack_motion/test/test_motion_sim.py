#!/usr/bin/env python3
"""rostest: the planner and the 1 kHz controller against the simulated Panda. Each of the
four trajectory types runs through the controller and ends within 2 mm of its planned
final pose, joints stay inside their limits, and when joint states stop or the e-stop is
set the commanded velocity ramps to zero within the limits and the SPEC stop-time bound; a
sim that stalls (clock and arm alike) does not stop a plan; a guarded approach onto the apple
stops on contact, short of its goal and of the Panda's reflex."""

import threading
import time
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from dynamic_reconfigure.client import Client
from geometry_msgs.msg import Pose
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64MultiArray
from std_srvs.srv import SetBool

from fruitpack import _core, paths
from fruitpack.motion import tcp_to_camera
from fruitpack.robot import load_robot_params
from fruitpack.robot.ik import top_down_grasp_pose
from fruitpack.robot.params import load_gripper_params
from fruitpack.robot.pose_fields import fill_pose
from fruitpack.workcell import tray, view_pose
from fruitpack_msgs.msg import (
    ControllerStatus,
    ExecutePlanAction,
    ExecutePlanGoal,
    FrankaState,
    MoveAction,
    MoveGoal,
    SimFruitArray,
)
from fruitpack_msgs.srv import PlanTrajectory, PlanTrajectoryRequest, SimFault

ROBOT = load_robot_params()


class StatusWatch:
    def __init__(self):
        self.msg, self.count = None, 0
        rospy.Subscriber("/fruitpack/controller_status", ControllerStatus, self._cb, queue_size=1)

    def _cb(self, msg):
        self.msg, self.count = msg, self.count + 1

    def wait_newer(self, timeout):
        start, deadline = self.count, time.time() + timeout
        while self.count == start and time.time() < deadline:
            time.sleep(0.05)
        return self.msg


class MotionSimTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_motion_sim")
        cls.kin = _core.RobotKinematics.from_file(str(paths.URDF_PATH))
        cls.lock = threading.Lock()
        cls.q = None
        cls.worst_limit = -np.inf
        cls.commands = []
        rospy.Subscriber("/joint_states", JointState, cls._on_state, queue_size=1)
        cls.stamped = []
        cls.estop = rospy.Publisher("/fruitpack/estop", Bool, queue_size=1, latch=True)
        rospy.wait_for_service("/fruitpack/plan_trajectory", 120)
        cls.plan_srv = rospy.ServiceProxy("/fruitpack/plan_trajectory", PlanTrajectory)
        cls.execute = actionlib.SimpleActionClient("/fruitpack/execute_plan", ExecutePlanAction)
        assert cls.execute.wait_for_server(rospy.Duration(60))
        cls.fault = rospy.ServiceProxy("/sim/fault", SimFault)
        cls.status = StatusWatch()
        deadline = time.time() + 30
        while cls.q is None and time.time() < deadline:
            time.sleep(0.05)

    @classmethod
    def _on_state(cls, msg):
        q = np.array(msg.position[:7])
        with cls.lock:
            cls.q = q
            over = np.max(np.maximum(q - ROBOT.position_max, ROBOT.position_min - q))
            cls.worst_limit = max(cls.worst_limit, over)

    @classmethod
    def _on_stamped(cls, msg):
        with cls.lock:
            cls.stamped.append((msg.header.stamp.to_sec(), np.array(msg.velocity)))

    @classmethod
    def _on_command(cls, msg):
        with cls.lock:
            cls.commands.append((time.perf_counter(), np.array(msg.data)))

    def plan(self, kind, targets):
        req = PlanTrajectoryRequest(type=kind, targets=[fill_pose(Pose(), T) for T in targets])
        res = self.plan_srv(req)
        self.assertTrue(res.success and res.feasible, res.reason)
        return res

    def run_plan(self, res, timeout=60.0):
        self.execute.send_goal(ExecutePlanGoal(plan=res.plan, velocity_scaling=1.0))
        self.assertTrue(self.execute.wait_for_result(rospy.Duration(timeout)))
        return self.execute.get_result()

    def final_tcp_error(self, res):
        planned = np.array(res.plan.states).reshape(-1, 7)[-1]
        time.sleep(0.3)
        with self.lock:
            q = self.q.copy()
        return np.linalg.norm(self.kin.forward(q)[:3, 3] - self.kin.forward(planned)[:3, 3])

    def test_1_four_trajectories_end_within_2_mm_of_their_planned_pose(self):
        view = self.plan(PlanTrajectoryRequest.VIEWPOINT, [view_pose("top")])
        result = self.run_plan(view)
        self.assertTrue(result.success, result.reason)
        self.assertLess(self.final_tcp_error(view), 0.002)
        cam = self.kin.forward(self.q) @ tcp_to_camera()
        self.assertLess(np.linalg.norm(cam[:3, 3] - view_pose("top")[:3, 3]), 0.002)

        grasp_pose = top_down_grasp_pose([0.45, -0.26, 0.12])  # above the lone apple's side of the crate
        for kind, targets in (
            (PlanTrajectoryRequest.GRASP, [grasp_pose]),
            (
                PlanTrajectoryRequest.DISPOSE,
                [grasp_pose, top_down_grasp_pose(tray().cell_center_world(1, 2) + [0, 0, 0.075])],
            ),
            (
                PlanTrajectoryRequest.RETURN,
                [top_down_grasp_pose(tray().cell_center_world(1, 2) + [0, 0, 0.075]), view_pose("top")],
            ),
        ):
            res = self.plan(kind, targets)
            result = self.run_plan(res)
            self.assertTrue(result.success, result.reason)
            err = self.final_tcp_error(res)
            rospy.loginfo(
                "trajectory %d: planned in %.1f ms, ends %.2f mm from its plan", kind, res.solve_time_ms, err * 1000
            )
            self.assertLess(err, 0.002, f"trajectory type {kind}")
        self.assertLessEqual(self.worst_limit, 0.0, "a joint left its limits")

    def stop_ramp(self, trigger, stamped=None):
        """Start a long plan, trigger a stop, and return the commands of the ramp to zero."""
        res = self.plan(
            PlanTrajectoryRequest.DISPOSE,
            [
                top_down_grasp_pose([0.45, -0.26, 0.12]),
                top_down_grasp_pose(tray().cell_center_world(2, 3) + [0, 0, 0.075]),
            ],
        )
        # Stretched to 20 s of sim time, and waited on in sim time: the stop must come mid-motion
        # however far ahead of the wall clock the sim runs (the wall-clock waits below add
        # seconds of sim time at ten times real time).
        self.execute.send_goal(ExecutePlanGoal(plan=res.plan, velocity_scaling=0.5))
        rospy.sleep(2.0)  # well into the motion
        # The 1 kHz command streams are only listened to around the stop (this test shares two
        # cores with the sim and the stack).
        with self.lock:
            self.commands.clear()
            self.stamped.clear()
        if stamped:
            sub = rospy.Subscriber(
                "/joint_velocity_controller/command_stamped", JointState, self._on_stamped, queue_size=100
            )
        else:
            sub = rospy.Subscriber(
                "/joint_velocity_controller/command", Float64MultiArray, self._on_command, queue_size=100
            )
        time.sleep(0.3)
        with self.lock:
            self.commands.clear()
            self.stamped.clear()
        trigger()
        time.sleep(1.5)
        sub.unregister()
        with self.lock:
            cmds = list(self.commands) if stamped is None else list(self.stamped)
        self.execute.wait_for_result(rospy.Duration(10))
        return cmds, self.execute.get_result()

    def check_ramp(self, cmds, stamped=False):
        """Every command after the trigger within the acceleration limit, the ramp ending at
        zero, and the controller's own measure of the stop within the SPEC bound. Stamped
        commands carry their control time; the wall-clock watchdog's come 1 ms apart."""
        v = np.array([c for _, c in cmds])
        self.assertGreater(len(v), 5, "no commands after the trigger")
        self.assertTrue(np.all(v[-1] == 0), "the command did not reach zero")
        dt = np.diff([t for t, _ in cmds]) if stamped else np.full(len(v) - 1, 0.001)
        self.assertTrue(np.all(dt > 0))
        acc = np.diff(v, axis=0) / dt[:, None]
        self.assertTrue(np.all(np.abs(acc) <= ROBOT.acceleration_max * (1 + 1e-6)), "acceleration limit exceeded")
        self.assertTrue(np.all(np.abs(v) <= ROBOT.velocity_max), "velocity limit exceeded")
        status = self.status.wait_newer(timeout=5)
        self.assertGreater(status.last_stop_bound_ms, 2.0)
        self.assertLessEqual(status.last_stop_duration_ms, status.last_stop_bound_ms + 1e-6)
        return status.last_stop_duration_ms, status.last_stop_bound_ms

    def test_2_stale_joint_states_ramp_the_command_to_zero(self):
        def stop_states():
            self.assertTrue(self.fault("stop_joint_states", True).success)

        cmds, result = self.stop_ramp(stop_states, stamped=True)
        self.fault("stop_joint_states", False)
        stop_ms, bound_ms = self.check_ramp(cmds, stamped=True)
        rospy.loginfo("stale stop: %.1f ms (bound %.1f ms)", stop_ms, bound_ms)
        self.assertFalse(result.success)
        self.assertIn("stale", result.reason)
        time.sleep(0.5)

    def test_3_estop_ramps_the_command_to_zero(self):
        cmds, result = self.stop_ramp(lambda: self.estop.publish(Bool(data=True)), stamped=True)
        stop_ms, bound_ms = self.check_ramp(cmds, stamped=True)
        rospy.loginfo("e-stop: %.1f ms (bound %.1f ms)", stop_ms, bound_ms)
        self.assertFalse(result.success)
        self.assertIn("e-stop", result.reason)
        # While the e-stop is set, plans are refused.
        res = self.plan(PlanTrajectoryRequest.VIEWPOINT, [view_pose("top")])
        self.execute.send_goal(ExecutePlanGoal(plan=res.plan))
        self.execute.wait_for_result(rospy.Duration(10))
        self.assertIn("e-stop", self.execute.get_result().reason)
        self.estop.publish(Bool(data=False))

    def test_4_bad_requests_are_refused_with_a_reason(self):
        res = self.plan_srv(
            PlanTrajectoryRequest(type=PlanTrajectoryRequest.DISPOSE, targets=[fill_pose(Pose(), np.eye(4))])
        )
        self.assertFalse(res.success)
        self.assertIn("needs 2", res.reason)
        bad = Pose()
        bad.position.x = float("nan")
        res = self.plan_srv(PlanTrajectoryRequest(type=PlanTrajectoryRequest.GRASP, targets=[bad]))
        self.assertFalse(res.success)
        res = self.plan_srv(PlanTrajectoryRequest(type=9, targets=[fill_pose(Pose(), np.eye(4))]))
        self.assertFalse(res.success)
        res = self.plan_srv(
            PlanTrajectoryRequest(
                type=PlanTrajectoryRequest.GRASP,
                gripper_opening=0.5,
                targets=[fill_pose(Pose(), top_down_grasp_pose([0.45, -0.26, 0.12]))],
            )
        )
        self.assertFalse(res.success)
        self.assertIn("gripper opening", res.reason)

    def test_5_dynparam_changes_the_grasp_horizon_of_the_next_plan_and_refuses_bad_values(self):
        client = Client("/planner", timeout=10)
        req = PlanTrajectoryRequest(
            type=PlanTrajectoryRequest.GRASP, targets=[fill_pose(Pose(), top_down_grasp_pose([0.45, -0.26, 0.12]))]
        )
        knots = lambda: self.plan_srv(req).plan.knots  # noqa: E731 (feasible or not, from wherever the arm is)
        self.assertEqual(knots(), 100)
        client.update_configuration({"grasp_pre_grasp_knot": 50, "grasp_knot": 80})
        self.assertEqual(knots(), 80)
        kept = client.update_configuration({"grasp_pre_grasp_knot": 90})  # after the grasp: refused
        self.assertEqual((kept["grasp_pre_grasp_knot"], kept["grasp_knot"]), (50, 80))
        self.assertEqual(knots(), 80)
        client.update_configuration({"grasp_pre_grasp_knot": 40, "grasp_knot": 100})
        self.assertEqual(knots(), 100)

    def test_6_a_stalled_sim_does_not_stop_the_plan(self):
        """Paused for 0.4 s of wall time (the sim's clock and arm stop alike, as on a loaded
        machine): longer than stale_timeout, shorter than stale_wall_timeout."""
        pause = rospy.ServiceProxy("/sim/pause", SetBool)
        before = self.status.wait_newer(timeout=5).stale_stops
        res = self.plan(
            PlanTrajectoryRequest.DISPOSE,
            [
                top_down_grasp_pose([0.45, -0.26, 0.12]),
                top_down_grasp_pose(tray().cell_center_world(0, 1) + [0, 0, 0.075]),
            ],
        )
        self.execute.send_goal(ExecutePlanGoal(plan=res.plan, velocity_scaling=1.0))
        time.sleep(1.0)
        try:
            self.assertTrue(pause(True).success)
            time.sleep(0.4)
        finally:
            pause(False)
        self.assertTrue(self.execute.wait_for_result(rospy.Duration(60)))
        result = self.execute.get_result()
        self.assertTrue(result.success, result.reason)
        self.assertEqual(self.status.wait_newer(timeout=5).stale_stops, before)

    def test_7_a_guarded_approach_stops_on_the_apple_before_the_reflex(self):
        fruit = rospy.wait_for_message("/sim/fruit", SimFruitArray, timeout=30).fruit[0]
        apple = np.array([fruit.pose.position.x, fruit.pose.position.y, fruit.pose.position.z])
        fingers = actionlib.SimpleActionClient("/franka_gripper/move", MoveAction)
        self.assertTrue(fingers.wait_for_server(rospy.Duration(10)))
        fingers.send_goal_and_wait(MoveGoal(width=0.0, speed=0.1), rospy.Duration(30))
        # Closed fingertips aimed at the apple's centre: they meet its top some 3 cm before the goal.
        goal = top_down_grasp_pose(apple + [0, 0, load_gripper_params().fingertip_below_tcp])
        res = self.plan(PlanTrajectoryRequest.GRASP, [goal])
        self.assertGreater(res.descent_knot, 0)
        self.assertLess(res.descent_knot, res.plan.knots)
        peak, modes = [0.0], set()

        def on_state(msg):
            peak[0] = max(peak[0], float(np.linalg.norm(msg.O_F_ext_hat_K[:3])))
            modes.add(msg.robot_mode)

        sub = rospy.Subscriber("/franka_state_controller/franka_states", FrankaState, on_state, queue_size=10)
        self.execute.send_goal(
            ExecutePlanGoal(plan=res.plan, velocity_scaling=1.0, stop_force=10.0, stop_force_from_knot=res.descent_knot)
        )
        self.assertTrue(self.execute.wait_for_result(rospy.Duration(60)))
        result = self.execute.get_result()
        time.sleep(0.5)
        sub.unregister()
        self.assertTrue(result.contact, result.reason)
        self.assertFalse(result.success)
        self.assertIn("contact", result.reason)
        self.assertGreater(result.contact_force, 10.0)
        with self.lock:
            tcp = self.kin.forward(self.q.copy())[:3, 3]
        short = tcp[2] - goal[2, 3]
        rospy.loginfo(
            "guarded approach: stopped %.1f mm above its goal at %.1f N (peak %.1f N)",
            1000 * short,
            result.contact_force,
            peak[0],
        )
        self.assertGreater(short, 0.015, "the hand pressed on through the apple")
        self.assertLess(peak[0], 20.0, "the force reached the Panda's reflex threshold")
        self.assertNotIn(FrankaState.ROBOT_MODE_REFLEX, modes)
        # Back up: the same plan unguarded would have gone on (the next tests start from here).
        up = self.plan(PlanTrajectoryRequest.VIEWPOINT, [view_pose("top")])
        self.assertTrue(self.run_plan(up).success)


if __name__ == "__main__":
    rostest.rosrun("fruitpack_motion", "motion_sim", MotionSimTest)
