#!/usr/bin/env python
"""Malformed requests to every service and action of the pipeline (sim.launch with the loop
off): empty, NaN, wrong frame, wrong sizes, out of range. Each must be answered with
success=false and a reason, the node must still answer afterwards, and the arm must not move.

    ROS_MASTER_URI=... python tests/faults/malformed.py REPORT.json

The report: one entry per case (service, case, success, reason, node_up) plus the arm's
largest joint motion over all cases and the nodes that no longer answer at the end."""

import json
import math
import sys
import time

import actionlib
import numpy as np
import rosgraph
import rospy
from actionlib import SimpleGoalState
from geometry_msgs.msg import Pose
from sensor_msgs import point_cloud2
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud2
from std_msgs.msg import Header

from fruitpack_msgs.msg import (
    ExecutePlanAction,
    ExecutePlanGoal,
    GraspAction,
    GraspEpsilon,
    GraspGoal,
    InstanceSegmentation,
    JointPlan,
    MoveAction,
    MoveGoal,
)
from fruitpack_msgs.srv import (
    DetectGrasps,
    DetectGraspsRequest,
    FuseViews,
    FuseViewsRequest,
    NextBestView,
    NextBestViewRequest,
    PlanTrajectory,
    PlanTrajectoryRequest,
    ScoreGrasps,
    ScoreGraspsRequest,
    Segment,
    SegmentRequest,
    SimFault,
    SimReset,
    SimSetJointPositions,
)
from fruitpack_ros.master import wait_for_launch
from fruitpack_ros.probes import node_answers

NAN = float("nan")
SERVICES = {
    "/fruitpack/segment": Segment,
    "/fruitpack/detect_grasps": DetectGrasps,
    "/fruitpack/score_grasps": ScoreGrasps,
    "/fruitpack/plan_trajectory": PlanTrajectory,
    "/fruitpack/next_best_view": NextBestView,
    "/fruitpack/fuse_views": FuseViews,
    "/sim/fault": SimFault,
    "/sim/reset": SimReset,
    "/sim/set_joint_positions": SimSetJointPositions,
}
NODES = [
    "/fruitpack_sim",
    "/planner",
    "/controller",
    "/cloud_registration",
    "/cloud_fusion",
    "/collision_scoring",
    "/segmentation",
    "/grid_detector",
    "/next_best_view",
    "/grasp_detector",
]


def pose(x=0.4, y=0.0, z=0.3, qw=1.0, qx=0.0, qy=0.0, qz=0.0):
    p = Pose()
    p.position.x, p.position.y, p.position.z = x, y, z
    p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z = qw, qx, qy, qz
    return p


def image(width=64, height=48, encoding="bgr8", channels=3, data=None, frame="camera_color_optical_frame"):
    msg = Image(header=Header(frame_id=frame, stamp=rospy.Time(0)), width=width, height=height, encoding=encoding)
    msg.step = width * channels
    msg.data = bytes(msg.step * height) if data is None else data
    return msg


def cloud(points, frame="camera_color_optical_frame"):
    return point_cloud2.create_cloud_xyz32(Header(frame_id=frame, stamp=rospy.Time(0)), points)


def camera_info(k=(500.0, 0.0, 32.0, 0.0, 500.0, 24.0, 0.0, 0.0, 1.0), width=64, height=48):
    return CameraInfo(header=Header(frame_id="camera_color_optical_frame"), width=width, height=height, K=list(k))


def segmentation(width=64, height=48, n=1):
    inst = image(width, height, "mono8", 1, bytes([1] * (width * height)))
    return InstanceSegmentation(
        header=Header(frame_id="camera_color_optical_frame"),
        instances=inst,
        class_names=["apple"] * n,
        class_ids=[0] * n,
        scores=[0.9] * n,
    )


GOOD_POINTS = [(0.01 * i, 0.01 * j, 0.5) for i in range(-5, 5) for j in range(-5, 5)]


def service_cases():
    seg, det, score, plan, nbv, fuse = (
        SegmentRequest,
        DetectGraspsRequest,
        ScoreGraspsRequest,
        PlanTrajectoryRequest,
        NextBestViewRequest,
        FuseViewsRequest,
    )
    moon_info = camera_info()
    moon_info.header.frame_id = "moon"
    return [
        ("/fruitpack/segment", "empty image", seg(image=Image())),
        ("/fruitpack/segment", "data shorter than height x step", seg(image=image(data=bytes(10)))),
        ("/fruitpack/segment", "float depth encoding", seg(image=image(encoding="32FC1", channels=4))),
        ("/fruitpack/segment", "zero size", seg(image=image(width=0, height=0))),
        ("/fruitpack/detect_grasps", "empty request", det()),
        (
            "/fruitpack/detect_grasps",
            "NaN cloud",
            det(
                cloud=cloud([(NAN, NAN, NAN)] * 50),
                image=image(),
                camera_info=camera_info(),
                segmentation=segmentation(),
            ),
        ),
        (
            "/fruitpack/detect_grasps",
            "instances of another size than the image",
            det(cloud=cloud(GOOD_POINTS), image=image(), camera_info=camera_info(), segmentation=segmentation(32, 24)),
        ),
        (
            "/fruitpack/detect_grasps",
            "camera_info K all zero",
            det(
                cloud=cloud(GOOD_POINTS),
                image=image(),
                camera_info=camera_info(k=[0.0] * 9),
                segmentation=segmentation(),
            ),
        ),
        (
            "/fruitpack/detect_grasps",
            "cloud in an unknown frame",
            det(
                cloud=cloud(GOOD_POINTS, frame="moon"),
                image=image(),
                camera_info=camera_info(),
                segmentation=segmentation(),
            ),
        ),
        (
            "/fruitpack/detect_grasps",
            "target id not in the segmentation",
            det(
                cloud=cloud(GOOD_POINTS),
                image=image(),
                camera_info=camera_info(),
                segmentation=segmentation(),
                target_id=7,
            ),
        ),
        (
            "/fruitpack/score_grasps",
            "cloud without x, y, z fields",
            score(
                cloud=PointCloud2(
                    header=Header(frame_id="camera_color_optical_frame"),
                    height=1,
                    width=10,
                    point_step=4,
                    row_step=40,
                    data=bytes(40),
                ),
                grasps=[pose()],
                openings=[0.05],
            ),
        ),
        (
            "/fruitpack/score_grasps",
            "openings of another length than grasps",
            score(cloud=cloud(GOOD_POINTS), grasps=[pose(), pose()], openings=[0.05]),
        ),
        (
            "/fruitpack/score_grasps",
            "target mask of another length than the cloud",
            score(cloud=cloud(GOOD_POINTS), target=[1, 0], grasps=[pose()], openings=[0.05]),
        ),
        (
            "/fruitpack/score_grasps",
            "NaN grasp pose",
            score(cloud=cloud(GOOD_POINTS), grasps=[pose(x=NAN)], openings=[0.05]),
        ),
        (
            "/fruitpack/score_grasps",
            "zero quaternion",
            score(cloud=cloud(GOOD_POINTS), grasps=[pose(qw=0.0)], openings=[0.05]),
        ),
        ("/fruitpack/plan_trajectory", "unknown type", plan(type=9, targets=[pose()])),
        ("/fruitpack/plan_trajectory", "no target", plan(type=plan.GRASP)),
        ("/fruitpack/plan_trajectory", "NaN target", plan(type=plan.GRASP, targets=[pose(z=NAN)])),
        ("/fruitpack/plan_trajectory", "zero quaternion", plan(type=plan.VIEWPOINT, targets=[pose(qw=0.0)])),
        ("/fruitpack/plan_trajectory", "dispose with one target", plan(type=plan.DISPOSE, targets=[pose()])),
        (
            "/fruitpack/plan_trajectory",
            "3 current joints",
            plan(type=plan.GRASP, targets=[pose()], current_joints=[0.0, 0.1, 0.2]),
        ),
        (
            "/fruitpack/plan_trajectory",
            "NaN current joints",
            plan(type=plan.GRASP, targets=[pose()], current_joints=[NAN] * 7),
        ),
        ("/fruitpack/plan_trajectory", "target 1e6 m away", plan(type=plan.GRASP, targets=[pose(x=1e6)])),
        ("/fruitpack/next_best_view", "empty request", nbv()),
        (
            "/fruitpack/next_best_view",
            "NaN cloud",
            nbv(
                cloud=cloud([(NAN, NAN, NAN)] * 50), camera_info=camera_info(), segmentation=segmentation(), target_id=1
            ),
        ),
        (
            "/fruitpack/next_best_view",
            "cloud in an unknown frame",
            nbv(
                cloud=cloud(GOOD_POINTS, frame="moon"),
                camera_info=camera_info(),
                segmentation=segmentation(),
                target_id=1,
            ),
        ),
        ("/fruitpack/fuse_views", "empty request", fuse()),
        (
            "/fruitpack/fuse_views",
            "NaN cloud",
            fuse(cloud=cloud([(NAN, NAN, NAN)] * 50), camera_info=camera_info(), segmentation=segmentation()),
        ),
        (
            "/fruitpack/fuse_views",
            "cloud in another frame than the camera's",
            fuse(cloud=cloud(GOOD_POINTS, frame="moon"), camera_info=camera_info(), segmentation=segmentation()),
        ),
        (
            "/fruitpack/fuse_views",
            "camera in an unknown frame",
            fuse(cloud=cloud(GOOD_POINTS, frame="moon"), camera_info=moon_info, segmentation=segmentation()),
        ),
        (
            "/fruitpack/fuse_views",
            "segmentation of another size than the camera",
            fuse(cloud=cloud(GOOD_POINTS), camera_info=camera_info(), segmentation=segmentation(width=32)),
        ),
        (
            "/fruitpack/fuse_views",
            "target id not in the segmentation",
            fuse(cloud=cloud(GOOD_POINTS), camera_info=camera_info(), segmentation=segmentation(), target_id=7),
        ),
        ("/sim/fault", "unknown fault", ("set_fire", True)),
        ("/sim/fault", "empty name", ("", True)),
        ("/sim/reset", "unknown fruit", ("durian", 3, 1)),
        ("/sim/reset", "negative count", ("apple", -2, 1)),
        ("/sim/reset", "more fruit than the crate holds", ("apple", 100000, 1)),
        ("/sim/set_joint_positions", "3 positions", ([0.0, 0.1, 0.2],)),
        ("/sim/set_joint_positions", "NaN positions", ([NAN] * 7,)),
        ("/sim/set_joint_positions", "beyond the joint limits", ([10.0] * 7,)),
    ]


ACTION_TIMEOUT_S = 60.0  # s of wall time for an action server to answer a malformed goal


def plan_msg(knots=4, dt=0.05, states=None, controls=None, gains=None, q0=None):
    q0 = np.zeros(7) if q0 is None else np.asarray(q0)
    states = np.tile(q0, knots + 1) if states is None else states
    controls = np.zeros(7 * knots) if controls is None else controls
    return JointPlan(dt=dt, knots=knots, states=list(states), controls=list(controls), gains=list(gains or []))


def action_cases(q0):
    ok = plan_msg(q0=q0)
    bad_states = plan_msg(q0=q0)
    bad_states.states = bad_states.states[:-3]
    nan_controls = plan_msg(q0=q0, controls=[NAN] * 28)
    huge = plan_msg(q0=q0, controls=[1e6] * 28)
    far_start = plan_msg(q0=np.asarray(q0) + 1.0)
    beyond = plan_msg(q0=q0)
    beyond.states = list(np.tile(np.full(7, 10.0), 5))
    execute = "/fruitpack/execute_plan"
    return [
        (execute, "empty plan", ExecutePlanGoal()),
        (execute, "states of the wrong size", ExecutePlanGoal(plan=bad_states)),
        (execute, "NaN controls", ExecutePlanGoal(plan=nan_controls)),
        (execute, "controls of 1e6 rad/s", ExecutePlanGoal(plan=huge)),
        (execute, "dt of zero", ExecutePlanGoal(plan=plan_msg(q0=q0, dt=0.0))),
        (execute, "negative velocity scaling", ExecutePlanGoal(plan=ok, velocity_scaling=-1.0)),
        (execute, "velocity scaling of 5", ExecutePlanGoal(plan=ok, velocity_scaling=5.0)),
        (execute, "a start 1 rad from the arm", ExecutePlanGoal(plan=far_start)),
        (execute, "states beyond the joint limits", ExecutePlanGoal(plan=beyond)),
        (execute, "NaN stop force", ExecutePlanGoal(plan=ok, stop_force=NAN)),
        (execute, "negative stop force", ExecutePlanGoal(plan=ok, stop_force=-5.0)),
        ("/franka_gripper/move", "NaN width", MoveGoal(width=NAN, speed=0.1)),
        ("/franka_gripper/move", "negative width", MoveGoal(width=-0.02, speed=0.1)),
        ("/franka_gripper/move", "width beyond the stroke", MoveGoal(width=0.5, speed=0.1)),
        ("/franka_gripper/move", "zero speed", MoveGoal(width=0.04, speed=0.0)),
        (
            "/franka_gripper/grasp",
            "NaN force",
            GraspGoal(width=0.03, epsilon=GraspEpsilon(0.005, 0.005), speed=0.1, force=NAN),
        ),
        (
            "/franka_gripper/grasp",
            "negative speed",
            GraspGoal(width=0.03, epsilon=GraspEpsilon(0.005, 0.005), speed=-0.1, force=20.0),
        ),
    ]


class Checker:
    def __init__(self):
        self.master = rosgraph.Master("/malformed_requests")
        self.q = None
        self.fingers = None
        rospy.Subscriber("/joint_states", JointState, self.on_joints, queue_size=1)
        self.proxies = {}
        for name, cls in SERVICES.items():
            rospy.wait_for_service(name, timeout=300)
            self.proxies[name] = rospy.ServiceProxy(name, cls)
        self.clients = {
            "/fruitpack/execute_plan": actionlib.SimpleActionClient("/fruitpack/execute_plan", ExecutePlanAction),
            "/franka_gripper/move": actionlib.SimpleActionClient("/franka_gripper/move", MoveAction),
            "/franka_gripper/grasp": actionlib.SimpleActionClient("/franka_gripper/grasp", GraspAction),
        }
        for c in self.clients.values():
            c.wait_for_server(rospy.Duration(300))

    def on_joints(self, msg):
        named = dict(zip(msg.name, msg.position))
        arm = [named.get(f"panda_joint{i}") for i in range(1, 8)]
        if None not in arm:
            self.q = np.array(arm)
        if "panda_finger_joint1" in named:
            self.fingers = named["panda_finger_joint1"] + named.get("panda_finger_joint2", 0.0)

    def node_up(self, node):
        try:
            return node_answers(self.master.lookupNode(node))
        except rosgraph.MasterError:
            return False

    def call(self, name, case, req):
        try:
            res = self.proxies[name](*req) if isinstance(req, tuple) else self.proxies[name](req)
            success, reason = bool(res.success), str(getattr(res, "message", "") or getattr(res, "reason", ""))
            if name == "/fruitpack/plan_trajectory" and res.success and not res.feasible:
                success, reason = False, "infeasible: " + res.reason  # an answer, not a plan to run
        except rospy.ServiceException as err:
            success, reason = None, f"service exception: {err}"
        try:
            rospy.wait_for_service(name, timeout=5.0)
            up = True
        except rospy.ROSException:
            up = False
        return {"target": name, "case": case, "success": success, "reason": reason, "node_up": up}

    def act(self, name, case, goal):
        client = self.clients[name]
        t0 = time.monotonic()
        client.send_goal(goal)
        # A wall-clock bound: a rospy.Duration runs on the sim's clock, whose pace follows the load.
        # The server has answered once its result is in: the status and result topics race
        # (ros/actionlib#116), so simple_state may stay ACTIVE after the result came.
        while (
            client.simple_state != SimpleGoalState.DONE
            and client.get_result() is None
            and time.monotonic() - t0 < ACTION_TIMEOUT_S
        ):
            time.sleep(0.01)
        res = client.get_result()
        finished = res is not None
        success = bool(res.success) if finished else None
        reason = (getattr(res, "reason", "") or getattr(res, "error", "")) if res is not None else "no result"
        return {
            "target": name,
            "case": case,
            "success": success,
            "reason": reason,
            "node_up": finished,
            "answer_s": round(time.monotonic() - t0, 3),
        }


def main():
    report_path = sys.argv[1]
    wait_for_launch("/fruitpack/plan_trajectory", 600.0)
    rospy.init_node("malformed_requests", disable_signals=True)
    c = Checker()
    t_end = time.time() + 120
    while (c.q is None or c.fingers is None) and time.time() < t_end:
        time.sleep(0.1)
    q0, f0 = c.q.copy(), c.fingers
    results = [c.call(*case) for case in service_cases()]
    results += [c.act(*case) for case in action_cases(q0)]
    time.sleep(0.5)
    motion = float(np.max(np.abs(c.q - q0)))
    finger_motion = abs(c.fingers - f0)
    report = {
        "results": results,
        "arm_motion_rad": motion,
        "finger_motion_m": finger_motion,
        "nodes_down": [n for n in NODES if not c.node_up(n)],
    }
    with open(report_path, "w") as f:
        json.dump(report, f, indent=1, default=lambda v: None if isinstance(v, float) and math.isnan(v) else v)


if __name__ == "__main__":
    main()
