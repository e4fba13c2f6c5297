"""Motion benchmarks: the dispose trajectory's iLQR in C++ against the NumPy reference."""

import sys
import time

import numpy as np

from fruitpack.bench import benchmark, figures
from fruitpack.motion import make_motion_planner
from fruitpack.robot import load_gripper_params, load_robot_params
from fruitpack.robot.ik import top_down_grasp_pose
from fruitpack.workcell import tray

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from ilqr_numpy import NumpyIlqr, NumpyKinematics  # noqa: E402


def dispose_problems():
    """Dispose trajectories from grasps in the crate to cells of the tray (200 knots, three
    keypoints), each started from the grasp configuration the planner found."""
    planner = make_motion_planner()
    robot = load_robot_params()
    problems = []
    for (x, y), (row, col) in zip(
        [(0.45, -0.26), (0.42, -0.24), (0.48, -0.28), (0.44, -0.29)], [(1, 2), (0, 3), (2, 1), (3, 3)]
    ):
        grasp = top_down_grasp_pose([x, y, 0.05])
        q_grasp = np.array(planner.grasp(robot.ready_pose, grasp)["states"][-1])
        cell = top_down_grasp_pose(tray().cell_center_world(row, col) + [0, 0, 0.075])
        problems.append((q_grasp, grasp, cell))
    return planner, problems


REFERENCE_PROBLEMS = 2  # of the configured cost's problems run in NumPy (5-7 s each)


def plan_keypoints(plan: dict, options) -> list:
    """The C++ plan's cost terms as the NumPy reference takes them, (step, target, position
    weight, orientation weight): its via points and goal (the ends of its lines there) and, with
    straight segments, a keypoint at every knot inside each line on the same smoothstep time
    law as MotionPlanner::addLineKeypoints."""
    from scipy.spatial.transform import Rotation, Slerp

    ends = {}
    for first, last, start, end in plan["lines"]:
        ends[first], ends[last] = np.asarray(start), np.asarray(end)
    steps = plan["keypoint_steps"]
    # the goal's weights for the last keypoint, the via points' for the others (the C++ defaults)
    kps = [(k, ends[k], 1000.0 if k == max(steps) else 300.0, 300.0 if k == max(steps) else 100.0) for k in steps]
    for first, last, start, end in plan["lines"]:
        start, end = np.asarray(start), np.asarray(end)
        slerp = Slerp([0.0, 1.0], Rotation.from_matrix([start[:3, :3], end[:3, :3]]))
        for k in range(1, last - first):
            tau = k / (last - first)
            s = tau * tau * (3.0 - 2.0 * tau)
            T = np.eye(4)
            T[:3, 3] = (1 - s) * start[:3, 3] + s * end[:3, 3]
            T[:3, :3] = slerp(s).as_matrix()
            kps.append((first + k, T, options.line_position_weight, options.line_orientation_weight))
    return kps


@benchmark("ilqr_dispose")
def ilqr_dispose():
    """The dispose trajectory (200 knots) as fruitpack.yaml configures it, in C++ (the iLQR
    alone, `ours_ms`, 4 problems x 5 runs) against the NumPy iLQR of the same recursion on the
    same cost (the first REFERENCE_PROBLEMS problems): its via points, its straight lines'
    keypoints at every knot, the smoothness term. Beside it the thesis's problem (three
    keypoints, no lines, no smoothness) on both."""
    from fruitpack.motion import motion_options

    options = motion_options()
    planner, problems = dispose_problems()
    robot = load_robot_params()
    kin = NumpyKinematics(robot, load_gripper_params())

    def reference(smoothness):
        return NumpyIlqr(kin, robot.position_min, robot.position_max, robot.velocity_max, smoothness=smoothness)

    thesis_options = motion_options()
    thesis_options.straight_segments, thesis_options.smoothness_weight = False, 0.0
    thesis_planner = make_motion_planner(thesis_options)
    # the cost terms of each problem, from the configured plan (its lines' ends are the via
    # points and the goal; the thesis's problem has those alone)
    terms = [plan_keypoints(planner.dispose(q, grasp, cell), options) for q, grasp, cell in problems]
    rows = {}
    for name, p, smooth in (("configured", planner, options.smoothness_weight), ("thesis", thesis_planner, 0.0)):
        cpp_ms, total_ms, errors, np_ms, np_errors = [], [], [], [], []
        for (q, grasp, cell), kps in zip(problems, terms):
            for _ in range(5):
                t0 = time.perf_counter()
                plan = p.dispose(q, grasp, cell)
                total_ms.append((time.perf_counter() - t0) * 1000)
                cpp_ms.append(plan["solve_time_ms"])  # the iLQR alone, as the reference does
            errors.append(plan["position_error"])
            kps = kps if name == "configured" else kps[: len(plan["keypoint_steps"])]
            if name == "configured" and len(np_ms) == REFERENCE_PROBLEMS:
                continue  # NumPy takes seconds a plan on the configured cost: two problems
            t0 = time.perf_counter()
            x, _, _, iterations = reference(smooth).plan(q, len(plan["controls"]), kps)
            np_ms.append((time.perf_counter() - t0) * 1000)
            T, _ = kin.forward_jacobian(x[-1])
            np_errors.append(float(np.linalg.norm(T[:3, 3] - cell[:3, 3])))
            print(
                f"  ilqr_dispose {name}: C++ {cpp_ms[-1]:.1f} ms ({plan['iterations']} iterations), NumPy "
                f"{np_ms[-1]:.0f} ms ({iterations}), {len(kps)} keypoints, errors {errors[-1] * 1000:.3f} / "
                f"{np_errors[-1] * 1000:.3f} mm",
                file=sys.stderr,
            )
        rows[name] = (cpp_ms, total_ms, errors, np_ms, np_errors)
    cpp_ms, total_ms, errors, np_ms, np_errors = rows["configured"]
    thesis_cpp, _, _, thesis_np, _ = rows["thesis"]
    return figures(
        ours_ms=float(np.median(cpp_ms)),
        reference="NumPy iLQR of the same recursion and cost (benchmarks/ilqr_numpy.py)",
        reference_ms=float(np.median(np_ms)),
        target_ratio=20.0,
        target_ms=10.0,
        ours_max_ms=float(np.max(cpp_ms)),
        with_collision_check_ms=float(np.median(total_ms)),
        final_error_mm=float(np.max(errors) * 1000),
        reference_final_error_mm=float(np.max(np_errors) * 1000),
        thesis_problem_ms=float(np.median(thesis_cpp)),
        thesis_problem_reference_ms=float(np.median(thesis_np)),
    )


@benchmark("controller_loop")
def controller_loop():
    """p99 compute time of one control update (ours_ms), and the standalone wall-clock 1 kHz
    loop's periods over 10 s (no RT kernel here: a plain process on a shared 2-core machine)."""
    import json
    import subprocess

    from fruitpack import paths

    exe = paths.REPO_ROOT / "build" / "core" / "controller_loop_bench"
    out = subprocess.run([str(exe), "10"], capture_output=True, text=True, timeout=60, check=True)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    print(f"  controller_loop: {r}", file=sys.stderr)
    return figures(ours_ms=r["compute_p99_ms"], target_ms=0.1, **r)
