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


@benchmark("ilqr_dispose")
def ilqr_dispose():
    planner, problems = dispose_problems()
    robot = load_robot_params()
    cpp_ms, total_ms, errors = [], [], []
    for q, grasp, cell in problems:
        for _ in range(5):
            t0 = time.perf_counter()
            plan = planner.dispose(q, grasp, cell)
            total_ms.append((time.perf_counter() - t0) * 1000)
            cpp_ms.append(plan["solve_time_ms"])  # the iLQR alone, as the reference does
        errors.append(plan["position_error"])
    ref = NumpyIlqr(
        NumpyKinematics(robot, load_gripper_params()), robot.position_min, robot.position_max, robot.velocity_max
    )
    np_ms, np_errors = [], []
    for q, grasp, cell in problems:
        kps = [
            (45, planner.back_off(grasp), 300.0, 100.0),
            (100, planner.back_off(cell), 300.0, 100.0),
            (200, cell, 1000.0, 300.0),
        ]
        t0 = time.perf_counter()
        x, _, _, _ = ref.plan(q, 200, kps)
        np_ms.append((time.perf_counter() - t0) * 1000)
        T, _ = ref.kin.forward_jacobian(x[200])
        np_errors.append(float(np.linalg.norm(T[:3, 3] - cell[:3, 3])))
        print(f"  ilqr_dispose numpy {np_ms[-1]:.0f} ms, error {np_errors[-1] * 1000:.3f} mm", file=sys.stderr)
    ours, reference = float(np.median(cpp_ms)), float(np.median(np_ms))
    return figures(
        ours_ms=ours,
        reference="NumPy iLQR (benchmarks/ilqr_numpy.py)",
        reference_ms=reference,
        target_ratio=20.0,
        target_ms=10.0,
        ours_max_ms=float(np.max(cpp_ms)),
        with_collision_check_ms=float(np.median(total_ms)),
        final_error_mm=float(np.max(errors) * 1000),
        reference_final_error_mm=float(np.max(np_errors) * 1000),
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
