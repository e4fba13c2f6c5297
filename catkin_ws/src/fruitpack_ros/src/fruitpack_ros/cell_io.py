"""The picking loop's CellIO over ROS (fruitpack.loop.io): messages to arrays and back, every
call under a timeout, and the loop's dependencies probed (fruitpack.loop.health).

Views and trajectories through /fruitpack/plan_trajectory and the controller's
/fruitpack/execute_plan action, the fingers through /franka_gripper/{move,grasp}, images and
the filtered cloud from /camera/color/* and /fruitpack/cloud, /fruitpack/segment,
/fruitpack/detect_grasps and /fruitpack/next_best_view on the gpu machine, the tray grid from
/grid_generator/*, the collision reflex from /franka_state_controller/franka_states and
/franka_control/error_recovery. A service call that loses its node or hangs, and a camera
that sends no usable frames (none fresh, stale or future stamps, no camera_info, an empty or
frozen cloud, a wrong encoding), raise DependencyDown: the loop waits for them."""

from __future__ import annotations

import threading
import time
from collections import OrderedDict

import actionlib
import numpy as np
import rospy
import tf2_ros
from actionlib import SimpleGoalState
from geometry_msgs.msg import Point, Pose, PoseArray, PoseStamped
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud2
from std_msgs.msg import Bool, ColorRGBA, Empty, String
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

from fruitpack.loop import io
from fruitpack.loop.cell import Inspection, ViewPick
from fruitpack.loop.errors import DependencyDown, StepFailed
from fruitpack.loop.health import Dependency, DependencyMonitor
from fruitpack.loop.reflex import ReflexWatch
from fruitpack.robot.pose_fields import fill_pose, pose_matrix, transform_matrix
from fruitpack.vision.cloud_codec import xyz_from_cloud
from fruitpack.vision.image_codec import decode_image
from fruitpack_msgs.msg import (
    ControllerStatus,
    ErrorRecoveryAction,
    ErrorRecoveryGoal,
    ExecutePlanAction,
    ExecutePlanGoal,
    FrankaState,
    GraspAction,
    GraspEpsilon,
    GraspGoal,
    JointPlan,
    MoveAction,
    MoveGoal,
)
from fruitpack_msgs.srv import (
    DetectGrasps,
    FuseViews,
    GradeFruit,
    GradeFruitRequest,
    NextBestView,
    PlanTrajectory,
    PlanTrajectoryRequest,
    Segment,
)
from fruitpack_ros.probes import service_dependency, topic_dependency

# Added to the time a motion's result arrives at: this node's clock may lag the sim's by a
# /clock period (20 ms at sim.yaml's clock_rate of 50 Hz) and more under load, and no frame taken
# before the motion ended may pass as newer.
CLOCK_MARGIN = 0.05
FUTURE_STAMP_TOLERANCE = rospy.Duration(0.5)  # a frame stamped further ahead of this node's clock is refused
COLOUR_ENCODINGS = ("rgb8", "bgr8")  # what segmentation and grasp detection take
WATCH_PERIOD_S = 0.005  # s (robot clock) between a watched run's looks (fruitpack.loop.carry)
BRAKE_WAIT_S = 2.0  # s for a cancelled run's result, once the controller has braked
MAX_ARM_STATE_AGE_S = 0.5  # s of wall time without a newer hand pose on TF: the arm's state is unknown
MAX_FRAME_AGE = rospy.Duration(1.0)  # a frame older than this (by this node's clock) when it arrives: stale
INFO_STAMP_TOLERANCE = rospy.Duration(1.0)  # camera_info further from its frame's stamp: missing
TF_ERRORS = (tf2_ros.LookupException, tf2_ros.ExtrapolationException, tf2_ros.ConnectivityException)
PLAN_KINDS = {
    io.VIEWPOINT: PlanTrajectoryRequest.VIEWPOINT,
    io.GRASP: PlanTrajectoryRequest.GRASP,
    io.DISPOSE: PlanTrajectoryRequest.DISPOSE,
    io.RETURN: PlanTrajectoryRequest.RETURN,
    io.PUSH: PlanTrajectoryRequest.PUSH,
}


def _keep(buffer, msg, lock, size=6):
    with lock:
        buffer[msg.header.stamp.to_nsec()] = msg
        while len(buffer) > size:
            buffer.popitem(last=False)


def _instances(seg_msg):
    inst = seg_msg.instances
    array, why = decode_image(inst.encoding, inst.width, inst.height, inst.step, inst.data, ("mono8",))
    if array is None:
        raise StepFailed(f"segmentation image: {why}")
    return array


class RosCellIO(io.CellIO):
    CLOUD_TOPIC = "fruitpack/cloud"
    GRID_TOPIC = "grid_generator/Posearray_pub"

    def __init__(
        self,
        call_timeout: float,
        sensor_timeout: float,
        velocity_scaling: float,
        next_best_view: bool,
        kinematics,
        fuse_views: bool = False,
        world_frame: str = "world",
        grading: bool = False,
        fruit: str = "",
        station_cameras: tuple = (),
    ):
        self.timeout, self.sensor_timeout = call_timeout, sensor_timeout
        self.velocity_scaling, self.kinematics, self.world_frame = velocity_scaling, kinematics, world_frame
        self.tf = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.tf)
        self.lock = threading.Lock()
        self.images = OrderedDict()  # stamp (ns) -> Image, the last few
        self.grid_images, self.grid_poses = OrderedDict(), OrderedDict()
        self.camera_info, self.info_received = None, rospy.Time(0)
        self.cloud, self.cloud_repeated, self.cloud_received = None, False, rospy.Time(0)
        self.width = None
        self.force_base = None  # N, the latest F_ext estimate's force (franka_states, base axes)
        self.grid_status = ""
        self.estop_topic = self.estop_status = False  # what the operator sent, what the controller says
        self.stale_stop_at = None  # when the controller last stopped on stale joint states
        self.arm_stamp, self.arm_advanced_wall = None, None  # TF's latest hand pose, when it last moved on
        self.reflex = ReflexWatch()
        sub = rospy.Subscriber
        sub("camera/color/image_raw", Image, lambda m: _keep(self.images, m, self.lock), queue_size=2, buff_size=2**24)
        sub("camera/color/camera_info", CameraInfo, self._on_info, queue_size=1)
        sub(self.CLOUD_TOPIC, PointCloud2, self._on_cloud, queue_size=2, buff_size=2**24)
        sub("franka_gripper/joint_states", JointState, self._on_fingers, queue_size=1)
        sub("fruitpack/estop", Bool, lambda m: setattr(self, "estop_topic", bool(m.data)), queue_size=1)
        sub(
            "fruitpack/controller_status",
            ControllerStatus,
            lambda m: setattr(self, "estop_status", bool(m.estop)),
            queue_size=1,
        )
        sub("grid_generator/disposability_grid", Image, lambda m: _keep(self.grid_images, m, self.lock), queue_size=2)
        sub(self.GRID_TOPIC, PoseArray, lambda m: _keep(self.grid_poses, m, self.lock), queue_size=2)
        sub("grid_generator/status", String, lambda m: setattr(self, "grid_status", m.data), queue_size=2)
        sub("franka_state_controller/franka_states", FrankaState, self._on_franka_state, queue_size=5)
        self.chosen_pub = rospy.Publisher("fruitpack/loop/chosen_grasp", PoseStamped, queue_size=1, latch=True)
        self.path_pub = rospy.Publisher("fruitpack/loop/planned_path", Marker, queue_size=1, latch=True)
        self.cells_pub = rospy.Publisher("fruitpack/loop/cells", MarkerArray, queue_size=1, latch=True)
        self.workcell_pub = rospy.Publisher("fruitpack/workcell_changed", Empty, queue_size=1, latch=True)
        threading.Thread(target=self._watch_arm_state, daemon=True).start()
        services = ["fruitpack/plan_trajectory", "fruitpack/segment", "fruitpack/detect_grasps"]
        services += ["fruitpack/next_best_view"] if next_best_view else []
        services += ["fruitpack/fuse_views"] if fuse_views else []
        services += ["fruitpack/grade_fruit", "inspection/trigger"] if grading else []
        # the inspection cameras' frames, kept by stamp (one trigger stamps them alike)
        self.fruit, self.station_cameras = fruit, tuple(station_cameras)
        self.station = {name: (OrderedDict(), OrderedDict()) for name in self.station_cameras}
        for name, (images, infos) in self.station.items():
            sub(
                f"inspection/{name}/color/image_raw",
                Image,
                lambda m, b=images: _keep(b, m, self.lock),
                queue_size=2,
                buff_size=2**24,
            )
            sub(
                f"inspection/{name}/color/camera_info",
                CameraInfo,
                lambda m, b=infos: _keep(b, m, self.lock),
                queue_size=2,
            )
        for name in services:
            rospy.loginfo("picking_loop: waiting for %s", name)
            rospy.wait_for_service(name, timeout=120.0)
        # resolved once: the names the master lists, in the node's namespace
        self.cloud_dependency, self.grid_dependency = (
            topic_dependency(self.CLOUD_TOPIC),
            topic_dependency(self.GRID_TOPIC),
        )
        self.health = DependencyMonitor(
            [service_dependency(name) for name in services]
            + [
                self.grid_dependency,
                self.cloud_dependency,
                Dependency(rospy.resolve_name("joint_states"), self.arm_state_problem),
                Dependency(rospy.resolve_name("fruitpack/estop"), self.estop_problem),
            ]
        )
        self.nbv_srv = rospy.ServiceProxy("fruitpack/next_best_view", NextBestView)
        self.fuse_srv = rospy.ServiceProxy("fruitpack/fuse_views", FuseViews)
        self.plan_srv = rospy.ServiceProxy("fruitpack/plan_trajectory", PlanTrajectory)
        self.segment_srv = rospy.ServiceProxy("fruitpack/segment", Segment)
        self.grasp_srv = rospy.ServiceProxy("fruitpack/detect_grasps", DetectGrasps)
        self.grade_srv = rospy.ServiceProxy("fruitpack/grade_fruit", GradeFruit)
        self.trigger_srv = rospy.ServiceProxy("inspection/trigger", Trigger)
        self.execute_ac = actionlib.SimpleActionClient("fruitpack/execute_plan", ExecutePlanAction)
        self.recovery_ac = actionlib.SimpleActionClient("franka_control/error_recovery", ErrorRecoveryAction)
        self.move_ac = actionlib.SimpleActionClient("franka_gripper/move", MoveAction)
        self.grasp_ac = actionlib.SimpleActionClient("franka_gripper/grasp", GraspAction)
        for ac in (self.execute_ac, self.move_ac, self.grasp_ac, self.recovery_ac):
            if not ac.wait_for_server(rospy.Duration(120.0)):
                raise RuntimeError(f"no action server {ac.action_client.ns}")

    # ------------------------------------------------------------ subscriptions and health
    def _on_info(self, msg):
        self.camera_info, self.info_received = msg, rospy.Time.now()

    def _on_cloud(self, msg):
        # A frozen camera repeats one frame with fresh stamps; a live depth camera's noise never
        # gives two bit-identical clouds in a row.
        previous = self.cloud
        self.cloud_repeated = previous is not None and msg.width > 0 and msg.data == previous.data
        self.cloud, self.cloud_received = msg, rospy.Time.now()

    def _on_fingers(self, msg):
        if len(msg.position) >= 2 and all(np.isfinite(msg.position[:2])):
            self.width = float(msg.position[0] + msg.position[1])

    def _on_franka_state(self, msg):
        self.force_base = np.asarray(msg.O_F_ext_hat_K[:3], float)
        if self.reflex.update(msg.robot_mode, msg.current_errors.joint_reflex, msg.current_errors.cartesian_reflex):
            rospy.logwarn("picking_loop: the robot stopped in a collision reflex (%s)", self.reflex.cause)

    def estop_problem(self):
        return "e-stop is set" if self.estop_topic or self.estop_status else None

    def _watch_arm_state(self):
        """Notes when TF's hand pose last moved on, on the wall clock, every 20 ms."""
        while not rospy.is_shutdown():
            try:
                stamp = self.tf.lookup_transform(self.world_frame, "panda_hand_tcp", rospy.Time(0)).header.stamp
            except TF_ERRORS:
                stamp = None
            if stamp is not None and stamp != self.arm_stamp:
                self.arm_stamp, self.arm_advanced_wall = stamp, time.monotonic()
            time.sleep(0.02)

    def arm_state_problem(self):
        """The arm's state, as the joint states reach TF (robot_state_publisher; subscribing to
        1 kHz joint states here would cost a core's share). Down when TF's hand pose has not moved
        on for MAX_ARM_STATE_AGE_S of wall time: not by its age on this node's clock, which under
        load trails TF by varying amounts and would report the state lost while it flows."""
        stamp, advanced = self.arm_stamp, self.arm_advanced_wall
        if stamp is None:
            return "no hand pose on TF"
        if self.stale_stop_at is not None:
            if stamp <= self.stale_stop_at + rospy.Duration(0.1):
                return "the controller stopped on stale joint states; none since"
            self.stale_stop_at = None
        age = time.monotonic() - advanced
        return f"none for {age:.1f} s" if age > MAX_ARM_STATE_AGE_S else None

    def require(self, names=None):
        self.health.require(names)

    def now(self):
        return rospy.Time.now().to_sec()

    def sleep(self, seconds):
        rospy.sleep(seconds)

    # ------------------------------------------------------------ calls with timeouts
    def call(self, srv, *args):
        result, error = [], []

        def run():
            try:
                result.append(srv(*args))
            # Whatever the call raises is the caller's to handle. A node killed while the request
            # is written raises rospy's TransportTerminated, which is no ROSException.
            except Exception as err:  # noqa: BLE001
                error.append(err)

        th = threading.Thread(target=run, daemon=True)
        th.start()
        th.join(self.timeout)
        if th.is_alive():  # a node that hangs (frozen, or cut off mid-call): wait for it, not a failure
            raise DependencyDown(f"{srv.resolved_name} gave no answer within {self.timeout:g} s")
        if error:
            self.health.require([srv.resolved_name])  # a node that died during the call: wait for it
            raise StepFailed(f"{srv.resolved_name}: {error[0]}")
        return result[0]

    def _act(self, client, goal, timeout, watch=None):
        """The arm's motion waits on the robot's clock; (result, the watch's reason) when the
        watch stopped it (the goal cancelled: the controller brakes to rest)."""
        self.health.require()  # nothing is commanded (arm or fingers) while a node of the pipeline is down
        client.send_goal(goal)
        if watch is None:
            if not client.wait_for_result(rospy.Duration(timeout)):
                client.cancel_goal()
                raise StepFailed(f"{client.action_client.ns} did not finish within {timeout:g} s")
            return client.get_result(), ""
        deadline = rospy.Time.now() + rospy.Duration(timeout)
        while not client.wait_for_result(rospy.Duration(WATCH_PERIOD_S)):
            reason = watch()
            if reason:
                client.cancel_goal()
                client.wait_for_result(rospy.Duration(BRAKE_WAIT_S))
                return client.get_result(), reason
            if rospy.Time.now() > deadline or rospy.is_shutdown():
                client.cancel_goal()
                raise StepFailed(f"{client.action_client.ns} did not finish within {timeout:g} s")
        return client.get_result(), ""

    def _act_fingers(self, client, goal):
        """A gripper goal waits on the wall clock, half the call timeout, and is sent once more
        when no result came (a goal the action client lost: "a transition callback on a goal
        handle that we're not tracking", then no result); a move takes under a second."""
        self.health.require()
        for _ in range(2):
            client.send_goal(goal)
            deadline = time.monotonic() + self.timeout / 2.0
            while time.monotonic() < deadline and not rospy.is_shutdown():
                if client.simple_state == SimpleGoalState.DONE:
                    return client.get_result()
                time.sleep(0.005)
            client.cancel_goal()
            rospy.logwarn(
                "picking_loop: no result from %s within %.0f s of wall time",
                client.action_client.ns,
                self.timeout / 2.0,
            )
        raise StepFailed(f"{client.action_client.ns} did not finish within {self.timeout:g} s (sent twice)")

    def _camera_pose(self, frame, stamp):
        try:
            return transform_matrix(self.tf.lookup_transform(self.world_frame, frame, stamp, rospy.Duration(1.0)))
        except TF_ERRORS as err:
            raise StepFailed(f"no pose of {frame} at the frame's stamp: {err}") from None

    # ------------------------------------------------------------ motion
    def plan(self, kind, targets, opening=0.0, carried_acceleration=0.0):
        res = self.call(
            self.plan_srv,
            PlanTrajectoryRequest(
                type=PLAN_KINDS[kind],
                gripper_opening=opening,
                carried_acceleration=carried_acceleration,
                targets=[fill_pose(Pose(), T) for T in targets],
            ),
        )
        if not res.success:
            raise StepFailed(f"planner refused the request: {res.reason}")
        states = np.asarray(res.plan.states, float).reshape(-1, 7)
        return io.Planned(
            bool(res.feasible),
            res.reason,
            bool(res.reached),
            states,
            float(res.plan.dt),
            int(res.descent_knot),
            res.plan,
        )

    def _motion(self, res, watched=""):
        if res is None:
            return io.Motion(False, f"stopped: {watched}", watched=watched) if watched else None
        if not res.success and "stale" in res.reason:
            self.stale_stop_at = rospy.Time.now()  # the arm's state is unknown until joint states flow again
        return io.Motion(
            bool(res.success),
            res.reason,
            float(res.final_error),
            bool(res.contact),
            float(res.contact_force),
            float(res.stopped_knot),
            watched,
        )

    def run(self, plan, timeout_s, stop_force=0.0, stop_from_knot=0, watch=None):
        goal = ExecutePlanGoal(
            plan=plan.msg,
            velocity_scaling=self.velocity_scaling,
            stop_force=stop_force,
            stop_force_from_knot=stop_from_knot,
        )
        return self._motion(*self._act(self.execute_ac, goal, timeout_s, watch))

    def run_states(self, states, dt, timeout_s):
        states = np.asarray(states, float)
        msg = JointPlan(
            dt=dt,
            knots=len(states) - 1,
            states=states.ravel().tolist(),
            controls=(np.diff(states, axis=0) / dt).ravel().tolist(),
            gains=[],
        )
        goal = ExecutePlanGoal(plan=msg, velocity_scaling=self.velocity_scaling)
        return self._motion(*self._act(self.execute_ac, goal, timeout_s))

    def error_recovery(self, timeout_s):
        self.recovery_ac.send_goal(ErrorRecoveryGoal())
        if not self.recovery_ac.wait_for_result(rospy.Duration(timeout_s)):
            self.recovery_ac.cancel_goal()
            return False
        return True

    # ------------------------------------------------------------ fingers and poses
    def move_fingers(self, width, speed):
        res = self._act_fingers(self.move_ac, MoveGoal(width=width, speed=speed))
        return (res is not None and res.success), (res.error if res is not None else "no result")

    def grasp_fingers(self, force, speed, outer_epsilon):
        self._act_fingers(
            self.grasp_ac,
            GraspGoal(width=0.0, epsilon=GraspEpsilon(inner=0.0, outer=outer_epsilon), speed=speed, force=force),
        )

    def finger_width(self):
        return self.width

    def crate_moved(self, center_xy, yaw_deg):
        # The parameter server's workcell is the one route: the planner and the grasp detector
        # read it again on fruitpack/workcell_changed (a node that restarts reads it anyway).
        rospy.set_param("fruitpack/workcell/crate/center", [float(v) for v in center_xy])
        rospy.set_param("fruitpack/workcell/crate/yaw_deg", float(yaw_deg))
        self.workcell_pub.publish(Empty())
        rospy.loginfo(
            "picking_loop: the crate measured at (%.4f, %.4f) m, %.2f deg: workcell changed", *center_xy, yaw_deg
        )

    def hand_force_world(self):
        # franka_states' base axes are the world's: panda_link0 stands at the world's origin,
        # unturned (the URDF's panda_joint_world)
        return None if self.force_base is None else self.force_base.copy()

    def hand_pose(self, frame):
        try:
            t = self.tf.lookup_transform(self.world_frame, frame, rospy.Time(0))
        except TF_ERRORS as err:
            raise LookupError(str(err)) from err
        return transform_matrix(t), t.header.stamp.to_sec()

    # ------------------------------------------------------------ sensing
    def frames_after(self, t):
        """The first cloud stamped after t, with the colour image of its stamp, camera_info no
        older than it, and the camera's pose then; none within sensor_timeout: DependencyDown."""
        after = rospy.Time.from_sec(t + CLOCK_MARGIN)
        deadline = time.time() + self.sensor_timeout
        problem = "no image and cloud newer than the last motion"
        while time.time() < deadline and not rospy.is_shutdown():
            cloud, info = self.cloud, self.camera_info
            if cloud is not None and cloud.header.stamp > after:
                problem = self._frame_problem(cloud, info)
                with self.lock:
                    image = self.images.get(cloud.header.stamp.to_nsec())
                if problem is None and image is not None:
                    points, why = xyz_from_cloud(cloud)
                    if points is None:
                        raise StepFailed(f"cloud: {why}")
                    return io.Observation(
                        cloud.header.stamp.to_sec(),
                        points,
                        np.asarray(info.K, float).reshape(3, 3),
                        self._camera_pose(cloud.header.frame_id, cloud.header.stamp),
                        (image, cloud, info),
                    )
            time.sleep(0.01)
        self.health.require([self.cloud_dependency.name])
        cloud, received = self.cloud, self.cloud_received
        with self.lock:
            newest = next(reversed(self.images.values()), None)
        # A camera that still publishes, but stamps each frame long before it arrives, never gets
        # past the motion's end when the clock runs slower than the wall: name the lag, not the wait.
        lagging = (
            cloud is not None
            and rospy.Time.now() - received < MAX_FRAME_AGE
            and received - cloud.header.stamp > MAX_FRAME_AGE
        )
        if newest is not None and newest.encoding not in COLOUR_ENCODINGS:
            problem = f"colour frames in encoding '{newest.encoding}' ({' or '.join(COLOUR_ENCODINGS)} expected)"
        elif problem and problem.startswith("no image and cloud newer") and lagging:
            problem = f"frames stamped {(received - cloud.header.stamp).to_sec():.1f} s in the past as they arrive"
        elif problem and problem.startswith("no image and cloud newer") and cloud is not None:
            problem += f" (the newest stamped {(after - cloud.header.stamp).to_sec():.1f} s before it ended)"
        raise DependencyDown(
            f"camera: {problem or 'no colour image of the cloud stamp'} within {self.sensor_timeout:g} s"
        )

    def _frame_problem(self, cloud, info):
        now = rospy.Time.now()
        if cloud.header.stamp > now + FUTURE_STAMP_TOLERANCE:
            return f"frames stamped {(cloud.header.stamp - now).to_sec():.1f} s in the future"
        if info is None or now - self.info_received > MAX_FRAME_AGE:
            return "no camera_info for the frames"
        if cloud.header.stamp < now - MAX_FRAME_AGE:
            return f"frames stamped {(now - cloud.header.stamp).to_sec():.1f} s in the past"
        if abs((info.header.stamp - cloud.header.stamp).to_sec()) > INFO_STAMP_TOLERANCE.to_sec():
            return "no camera_info of the frames' time"
        if cloud.width * cloud.height == 0:
            return "the cloud has no valid depth point"
        if self.cloud_repeated:
            return "frozen (each cloud identical to the one before)"
        return None

    def grid_after(self, t):
        after = rospy.Time.from_sec(t + CLOCK_MARGIN).to_nsec()
        deadline = time.time() + self.sensor_timeout
        while time.time() < deadline and not rospy.is_shutdown():
            with self.lock:
                stamps = [k for k in self.grid_poses if k in self.grid_images and k > after]
                grid, poses = (self.grid_images[stamps[0]], self.grid_poses[stamps[0]]) if stamps else (None, None)
            if grid is None:
                time.sleep(0.02)
                continue
            free = np.frombuffer(bytes(grid.data), np.uint8).reshape(grid.height, grid.step)[:, : grid.width] > 0
            return io.GridView(
                free,
                [pose_matrix(p) for p in poses.poses],
                self._camera_pose(poses.header.frame_id, poses.header.stamp),
            )
        self.health.require([self.grid_dependency.name])
        # No grid from the grid view (a marker covered, the tray moved): nothing can be placed
        # until it is seen again, so the loop waits with the detector's reason.
        raise DependencyDown(
            f"tray grid: {self.grid_status or 'no grid'} from the grid view within {self.sensor_timeout:g} s"
        )

    def segment(self, obs):
        res = self.call(self.segment_srv, obs.msg[0])
        if not res.success:
            raise StepFailed(f"segmentation failed: {res.message}")
        seg = res.segmentation
        return io.Segmentation(_instances(seg) if seg.scores else np.zeros((0, 0), np.uint8), list(seg.scores), seg)

    def fuse_views(self, obs, seg, target, reset):
        _, cloud, info = obs.msg
        res = self.call(self.fuse_srv, reset, cloud, info, seg.msg, target)
        if not res.success:
            raise StepFailed(f"fuse_views: {res.message}")
        return io.FusedView(res.fused, int(res.target_id), int(res.views), int(res.target_points))

    def detect_grasps(self, obs, seg, fused=None):
        image, cloud, info = obs.msg
        if fused is not None:
            cloud = fused.cloud
        res = self.call(self.grasp_srv, cloud, image, info, seg.msg, fused.target if fused is not None else 0)
        if not res.success:
            return io.GraspAnswer(False, res.message)
        return io.GraspAnswer(
            True,
            res.message,
            int(res.target_id),
            [pose_matrix(p) for p in res.candidates.poses],
            [float(s) for s in res.scores],
            [float(w) for w in res.widths],
            (pose_matrix(res.grasp.pose), float(res.width)),
        )

    def next_best_view(self, obs, seg, target, visited, first):
        _, cloud, info = obs.msg
        res = self.call(self.nbv_srv, cloud, info, seg.msg, target, list(visited), first)
        if not res.success:
            raise StepFailed(f"next_best_view: {res.message}")
        if not res.view:
            return None, None
        gains = dict(zip(res.names, (float(g) for g in res.gains)))
        pick = ViewPick(res.view, res.list_view or None, res.policy, res.reason, gains)
        return pick, pose_matrix(res.pose.pose)

    # ------------------------------------------------------------ the inspection
    def trigger_station(self):
        """[(camera, image, camera_info)] of one trigger, waited for by its stamp."""
        res = self.call(self.trigger_srv)
        if not res.success:
            raise StepFailed(f"inspection/trigger: {res.message}")
        try:  # the frames' stamp, "secs.nsecs" (fruitpack_sim's sim_node)
            secs, nsecs = (int(v) for v in res.message.split("."))
        except ValueError:
            raise StepFailed(f"inspection/trigger answered no stamp: {res.message!r}") from None
        stamp = rospy.Time(secs, nsecs).to_nsec()
        deadline = time.time() + self.sensor_timeout
        while time.time() < deadline and not rospy.is_shutdown():
            with self.lock:
                got = [(n, im.get(stamp), inf.get(stamp)) for n, (im, inf) in self.station.items()]
            if all(image is not None and info is not None for _, image, info in got):
                return got
            time.sleep(0.01)
        missing = [n for n, image, info in got if image is None or info is None]
        raise DependencyDown(f"inspection cameras {missing}: no frame of the trigger within {self.sensor_timeout:g} s")

    def grade_fruit(self, crate, crate_centre, T_grasp, station, T_hold, radius):
        req = GradeFruitRequest(fruit=self.fruit, radius=float(radius))
        if crate is not None:
            req.crate_image, _, req.crate_info = crate.msg
            fill_pose(req.crate_camera, crate.T_world_camera)
            req.crate_centre = Point(*(float(v) for v in crate_centre))
        fill_pose(req.grasp_pose, T_grasp)
        fill_pose(req.hold_pose, T_hold)
        req.station_cameras = [n for n, _, _ in station]
        req.station_images = [image for _, image, _ in station]
        req.station_infos = [info for _, _, info in station]
        res = self.call(self.grade_srv, req)
        if not res.success:
            raise StepFailed(f"grade_fruit: {res.message}")
        defects = tuple(
            {"kind": k, "diameter": round(float(d), 4)} for k, d in zip(res.defect_kinds, res.defect_diameters)
        )
        side = (float(res.best_side.x), float(res.best_side.y), float(res.best_side.z))
        return Inspection(res.grade, bool(res.reject), side, float(res.coverage), defects, 1e-3 * float(res.latency_ms))

    # ------------------------------------------------------------ what the operator sees
    def show_plan(self, plan):
        """The TCP through the plan's knots, for rviz."""
        m = Marker(type=Marker.LINE_STRIP, action=Marker.ADD, ns="planned_path", id=0)
        m.header.frame_id, m.header.stamp = self.world_frame, rospy.Time.now()
        m.pose.orientation.w = 1.0
        m.scale.x = 0.004
        m.color = ColorRGBA(1.0, 0.67, 0.0, 1.0)
        m.points = [Point(*(float(v) for v in self.kinematics.forward(q)[:3, 3])) for q in plan.states[::2]]
        self.path_pub.publish(m)

    def show_grasp(self, T_world):
        msg = PoseStamped()
        msg.header.frame_id, msg.header.stamp = self.world_frame, rospy.Time.now()
        msg.pose = fill_pose(Pose(), T_world)
        self.chosen_pub.publish(msg)

    def show_cells(self, cells, filled):
        """Every fruit cell as a disc: green free, red occupied (seen so, or filled by the loop)."""
        out = MarkerArray()
        for cell, T in sorted(cells.items()):
            m = Marker(type=Marker.CYLINDER, action=Marker.ADD, id=cell, ns="tray_cells")
            m.header.frame_id, m.header.stamp = self.world_frame, rospy.Time.now()
            m.pose = fill_pose(Pose(), T)
            m.scale.x, m.scale.y, m.scale.z = 0.06, 0.06, 0.004
            m.color = ColorRGBA(0.9, 0.15, 0.1, 0.8) if cell in filled else ColorRGBA(0.1, 0.8, 0.2, 0.8)
            out.markers.append(m)
        self.cells_pub.publish(out)
