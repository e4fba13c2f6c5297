"""`fruitpack calibrate-handeye` through ROS: drive a running hand_eye_calibrator node (its
move_to_next / take_sample / compute / save services), and `--verify`: move to the grid view
and compare the tray cells the grid detector places in world with the tray
(fruitpack.calibration.verify.cell_errors)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import actionlib
import numpy as np
import rospy
from geometry_msgs.msg import Pose, PoseArray
from std_msgs.msg import String
from std_srvs.srv import Trigger

from fruitpack.calibration.verify import cell_errors
from fruitpack.robot.pose_fields import fill_pose, pose_matrix
from fruitpack_msgs.msg import ExecutePlanAction, ExecutePlanGoal
from fruitpack_msgs.srv import PlanTrajectory, PlanTrajectoryRequest, SaveCalibration
from fruitpack_ros.master import wait_for_launch

NODE = "hand_eye_calibrator"


def calibrate_through_ros(
    samples: int, method: str, out: Path, timeout: float, manual: bool, log: Callable[[str], None]
) -> dict:
    """At each of `samples` poses (the node's own, or the operator's with `manual`) take a
    sample, then compute with `method` and save to `out`."""
    wait_for_launch(f"{NODE}/take_sample", timeout)
    rospy.init_node("calibrate_handeye_cli", anonymous=True, disable_signals=True)

    def call(name, srv_type, *request):
        try:
            rospy.wait_for_service(f"{NODE}/{name}", timeout=timeout)
        except rospy.ROSException as err:
            raise TimeoutError(
                f"{NODE}/{name} not available within {timeout:.0f} s: is calibration.launch running?"
            ) from err
        reply = rospy.ServiceProxy(f"{NODE}/{name}", srv_type)(*request)
        if not reply.success:
            raise RuntimeError(f"{name}: {reply.message}")
        return reply

    for k in range(samples):
        if manual:
            input(f"move the arm to pose {k + 1}/{samples} (board in view), then press Enter ")
        else:
            call("move_to_next", Trigger)
        log(call("take_sample", Trigger).message)
    rospy.set_param(f"{NODE}/method", method)
    log(call("compute", Trigger).message)
    saved = call("save", SaveCalibration, str(Path(out).resolve()))
    return {
        "method": method,
        "samples": samples,
        "residual_mm": saved.residual_mm,
        "residual_deg": saved.residual_deg,
        "yaml": saved.path,
    }


def _why(seen: dict) -> str:
    return (
        f"grid detector status '{seen['status']}', {seen['stale']} grids from before the motion's end, "
        f"{seen['empty']} with no free cell"
    )


def grid_cells_through_ros(view: str, T_view: np.ndarray, timeout: float = 60.0) -> list[np.ndarray]:
    """On a running pipeline (planner, controller, grid detector): move the camera to `T_view`
    (world, the loop's grid view `view`), then the free cells of /grid_generator/free_cells_world
    (4x4 poses, world) from a frame taken after the motion."""
    wait_for_launch("fruitpack/plan_trajectory", timeout)
    rospy.init_node("workcell_check", anonymous=True, disable_signals=True)
    execute = actionlib.SimpleActionClient("fruitpack/execute_plan", ExecutePlanAction)
    if not execute.wait_for_server(rospy.Duration(timeout)):
        raise TimeoutError("no /fruitpack/execute_plan action server within the timeout")
    res = rospy.ServiceProxy("fruitpack/plan_trajectory", PlanTrajectory)(
        PlanTrajectoryRequest(type=PlanTrajectoryRequest.VIEWPOINT, targets=[fill_pose(Pose(), T_view)])
    )
    if not (res.success and res.feasible):
        raise RuntimeError(f"the {view} view is not reachable: {res.reason}")
    execute.send_goal(ExecutePlanGoal(plan=res.plan, velocity_scaling=1.0))
    if not execute.wait_for_result(rospy.Duration(timeout)) or not execute.get_result().success:
        raise RuntimeError(f"the motion to the {view} view did not finish")
    motion_end = rospy.Time.now() + rospy.Duration(0.02)
    # What came instead of a grid, so that a timeout says why (detector status, stale or empty).
    seen = {"stale": 0, "empty": 0, "status": "none"}
    status_sub = rospy.Subscriber("grid_generator/status", String, lambda m: seen.update(status=m.data))
    deadline = rospy.get_time() + timeout
    try:
        while True:
            try:
                msg = rospy.wait_for_message(
                    "grid_generator/free_cells_world", PoseArray, timeout=max(1.0, deadline - rospy.get_time())
                )
            except rospy.ROSException as err:
                raise TimeoutError(f"no grid seen after the motion to the tray view ({_why(seen)})") from err
            if msg.header.stamp > motion_end and msg.poses:
                break
            seen["stale" if msg.header.stamp <= motion_end else "empty"] += 1
            if rospy.get_time() > deadline:
                raise TimeoutError(f"no grid seen after the motion to the tray view ({_why(seen)})")
    finally:
        status_sub.unregister()
    return [pose_matrix(p) for p in msg.poses]


def verify_grid_through_ros(view: str, T_view: np.ndarray, timeout: float = 60.0) -> dict:
    """The grid seen from the loop's grid view (an empty tray: every fruit cell is free) against
    the tray of workcell.yaml: mm and degrees per cell."""
    out = cell_errors(grid_cells_through_ros(view, T_view, timeout))
    out["view"] = view
    return out


def tcp_positions_on_enter(
    count: int, prompt, world_frame: str = "world", tcp_frame: str = "panda_hand_tcp", read=input, timeout: float = 10.0
) -> list[np.ndarray]:
    """The TCP's position in world (TF) each time the operator presses Enter, `count` times:
    for touching the crate's corners with the arm in guiding mode."""
    import tf2_ros

    rospy.init_node("workcell_touch", anonymous=True, disable_signals=True)
    buffer = tf2_ros.Buffer()
    tf2_ros.TransformListener(buffer)
    points = []
    for k in range(count):
        prompt(k)
        read()
        t = buffer.lookup_transform(world_frame, tcp_frame, rospy.Time(0), rospy.Duration(timeout)).transform
        points.append(np.array([t.translation.x, t.translation.y, t.translation.z]))
    return points
