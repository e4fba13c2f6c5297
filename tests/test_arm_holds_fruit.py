"""The arm keeps a grasped apple through the planner's dispose trajectory (ROS-free: SimRunner
with the arm, the plans followed by velocity feed-forward and feedback, no controller node).

This isolates what the picking loop lost in the simulation. The fruit hangs about its radius
below the TCP, and with the lift only to the fingers' clearance it struck the far crate wall
on the way to the tray (3 of 8 kept, in the 15 cm deep crate of the time). The planner now carries the fruit as a sphere about the
TCP (motion.carried_radius): the lift rises by it and the plan is checked with it (8 of 8;
straight segments alone still kept 3 of 8, the carried sphere without them 8 of 8)."""

import numpy as np

from fruitpack import _core
from fruitpack.config import grip_for
from fruitpack.evaluation import grasps as evaluation
from fruitpack.grasping.detection import detector_from_config
from fruitpack.loop.settings import release_pose
from fruitpack.motion import make_motion_planner
from fruitpack.sim.runner import SimRunner
from fruitpack.vision.segmentation import make_segmenter
from fruitpack.workcell import tray, view_pose

SEEDS = range(11, 19)


def _q(runner):
    return runner.world.data.qpos[runner.world.arm_qpos_adr].copy()


def _follow(runner, states, dt=0.05, gain=20.0):
    states = np.asarray(states)
    n = int(round(dt / runner.dt))
    for k in range(len(states) - 1):
        for i in range(n):
            ref = states[k] + (i + 1) / n * (states[k + 1] - states[k])
            runner.command(list((states[k + 1] - states[k]) / dt + gain * (ref - _q(runner))))
            runner.step()
    for _ in range(200):
        runner.command(list(gain * (states[-1] - _q(runner))))
        runner.step()


def _pick(seed, planner, detector, segmenter, cell, force, speed):
    runner = SimRunner("apple", 3, seed)
    _follow(runner, planner.viewpoint(_q(runner), view_pose("top"))["states"])
    frame = runner.world.render("wrist")
    points, _ = _core.CloudRegistration().process(frame.depth, frame.intrinsics.K)
    det = detector.detect(points, frame.intrinsics.K, evaluation.instance_image(frame, segmenter), 0, frame.camera_pose)
    if not det.success:
        return "no grasp"
    grasp = frame.camera_pose @ det.selection.grasps.poses[0]
    plan = planner.grasp(_q(runner), grasp)
    if not plan["feasible"]:
        return "grasp infeasible"
    runner.gripper.move(float(det.selection.grasps.widths[0]), 0.1)
    for _ in range(800):
        runner.command([0.0] * 7)
        runner.step()
    _follow(runner, plan["states"])
    runner.gripper.grasp(0.0, 0.0, 0.08, speed, force)
    while runner.gripper.done is None:
        runner.command([0.0] * 7)
        runner.step()
    dispose = planner.dispose(_q(runner), grasp, release_pose(cell, grasp, 0.075))
    if not dispose["feasible"]:
        return "dispose infeasible"
    _follow(runner, dispose["states"])
    return "held" if any(t.location == "gripper" for t in runner.ground_truth()) else "dropped"


def test_the_arm_keeps_a_grasped_apple_through_the_dispose_trajectory():
    planner = make_motion_planner()
    detector = detector_from_config("network")
    segmenter = make_segmenter("onnx")
    force, speed = grip_for("apple")
    cell = tray().cell_center_world(0, 1)
    outcomes = [_pick(s, planner, detector, segmenter, cell, force, speed) for s in SEEDS]
    print(dict(zip(SEEDS, outcomes)))
    tried = [o for o in outcomes if o in ("held", "dropped")]
    assert len(tried) >= 6 and tried.count("held") >= len(tried) - 1, outcomes
