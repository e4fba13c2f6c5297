"""The check after a calibration: the arm goes to the grid view, and the tray cells the grid
detector places in world (through the published hand-eye transform) are compared with
workcell.yaml's tray. In the simulation that is the truth; on a real cell it holds as well as
the tray's position was measured."""

from __future__ import annotations

import numpy as np

from fruitpack.config import load_config
from fruitpack.robot.transforms import rotation_angle_between
from fruitpack.workcell import tray, view_pose


def cell_errors(cells_world, t=None) -> dict:
    """Each cell pose (4x4, world) against the nearest fruit cell of the tray: mm and degrees."""
    t = t or tray()
    truth = np.array([t.cell_center_world(r, c) for r, c in t.fruit_cells()])
    R = t.pose()[:3, :3]
    mm, deg = [], []
    for T in cells_world:
        mm.append(float(np.min(np.linalg.norm(truth - T[:3, 3], axis=1)) * 1e3))
        deg.append(float(np.degrees(rotation_angle_between(T[:3, :3], R))))
    if not mm:
        raise ValueError("no cells to compare")
    return {"cells": len(mm), "mean_mm": float(np.mean(mm)), "max_mm": float(np.max(mm)), "max_deg": float(np.max(deg))}


def wait_for_master(timeout: float) -> None:
    """Until the ROS master answers (a launch just started), or RuntimeError after `timeout` s."""
    import time

    import rosgraph

    deadline = time.monotonic() + timeout
    while not rosgraph.is_master_online():
        if time.monotonic() > deadline:
            raise RuntimeError(f"no ROS master at {rosgraph.get_master_uri()} within {timeout:g} s: start the "
                               "launch first (or use --sim)")
        time.sleep(0.5)


def _why(seen: dict) -> str:
    return (f"grid detector status '{seen['status']}', {seen['stale']} grids from before the motion's end, "
            f"{seen['empty']} with no free cell")


def verify_grid_through_ros(timeout: float = 60.0) -> dict:
    """On a running pipeline (planner, controller, grid detector): view the tray from the loop's
    grid view and compare /grid_generator/free_cells_world, from a frame taken after the motion,
    with the tray (an empty tray: every fruit cell is free)."""
    import actionlib
    import rospy
    from fruitpack_msgs.msg import ExecutePlanAction, ExecutePlanGoal
    from fruitpack_msgs.srv import PlanTrajectory, PlanTrajectoryRequest
    from geometry_msgs.msg import Pose, PoseArray
    from std_msgs.msg import String

    from fruitpack.robot.pose_fields import fill_pose, pose_matrix

    wait_for_master(timeout)
    rospy.init_node("verify_calibration", anonymous=True, disable_signals=True)
    try:
        rospy.wait_for_service("/fruitpack/plan_trajectory", timeout=timeout)
    except rospy.ROSException as err:
        raise TimeoutError("no /fruitpack/plan_trajectory within the timeout") from err
    execute = actionlib.SimpleActionClient("/fruitpack/execute_plan", ExecutePlanAction)
    if not execute.wait_for_server(rospy.Duration(timeout)):
        raise TimeoutError("no /fruitpack/execute_plan action server within the timeout")
    view = load_config()["loop"]["grid_view"]
    res = rospy.ServiceProxy("/fruitpack/plan_trajectory", PlanTrajectory)(
        PlanTrajectoryRequest(type=PlanTrajectoryRequest.VIEWPOINT, targets=[fill_pose(Pose(), view_pose(view))]))
    if not (res.success and res.feasible):
        raise RuntimeError(f"the {view} view is not reachable: {res.reason}")
    execute.send_goal(ExecutePlanGoal(plan=res.plan, velocity_scaling=1.0))
    if not execute.wait_for_result(rospy.Duration(timeout)) or not execute.get_result().success:
        raise RuntimeError(f"the motion to the {view} view did not finish")
    motion_end = rospy.Time.now() + rospy.Duration(0.02)
    # Counts of what came instead of a grid, so that a timeout says why (detector status, stale or empty).
    seen = {"stale": 0, "empty": 0, "status": "none"}
    status_sub = rospy.Subscriber("/grid_generator/status", String, lambda m: seen.update(status=m.data))
    deadline = rospy.get_time() + timeout
    try:
        while True:
            try:
                msg = rospy.wait_for_message("/grid_generator/free_cells_world", PoseArray,
                                             timeout=max(1.0, deadline - rospy.get_time()))
            except rospy.ROSException as err:
                raise TimeoutError(f"no grid seen after the motion to the tray view ({_why(seen)})") from err
            if msg.header.stamp > motion_end and msg.poses:
                break
            seen["stale" if msg.header.stamp <= motion_end else "empty"] += 1
            if rospy.get_time() > deadline:
                raise TimeoutError(f"no grid seen after the motion to the tray view ({_why(seen)})")
    finally:
        status_sub.unregister()
    out = cell_errors([pose_matrix(p) for p in msg.poses])
    out["view"] = view
    return out
