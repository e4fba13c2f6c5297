"""Simulation benchmarks: scene build + settle time, and the sim node's real-time factor."""

import os
import socket
import subprocess
import sys
import time

import numpy as np

from fruitpack.bench import benchmark, figures
from fruitpack.sim.world import SimWorld
from fruitpack.workcell import FRUIT_KINDS


@benchmark("scene_settle")
def scene_settle():
    per_kind = {}
    for fruit in FRUIT_KINDS:
        times = []
        for seed in range(5):
            t0 = time.perf_counter()
            world = SimWorld.build(fruit, 15, seed)
            world.settle()
            times.append(time.perf_counter() - t0)
        per_kind[fruit] = round(1000 * float(np.mean(times)), 1)
        print(f"  scene_settle {fruit}: {per_kind[fruit]:.0f} ms", file=sys.stderr)
    return figures(ours_ms=per_kind["apple"], target_ms=5000.0, per_kind_ms=per_kind, worst_ms=max(per_kind.values()))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _node_rtfs(camera_rates, seconds: float = 20.0) -> dict:
    """Start a master, then the sim node (15 apples, headless, free-running: no limit on its
    real-time factor) once per camera rate, and read its /sim/status for `seconds` each (the
    first report, start-up, skipped)."""
    import rospy

    from fruitpack_msgs.msg import SimStatus

    port = _free_port()
    uri = f"http://127.0.0.1:{port}"
    env = dict(os.environ, ROS_MASTER_URI=uri)
    master = subprocess.Popen(
        ["roscore", "-p", str(port)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    out = {}
    try:
        os.environ["ROS_MASTER_URI"] = uri
        deadline = time.time() + 30.0
        while time.time() < deadline:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.2)
        rtfs = []
        rospy.init_node("bench_sim_rtf", anonymous=True, disable_signals=True)
        rospy.Subscriber("/sim/status", SimStatus, lambda m: rtfs.append(m.real_time_factor))
        for rate in camera_rates:
            node = subprocess.Popen(
                [
                    "roslaunch",
                    "fruitpack_sim",
                    "sim_robot.launch",
                    "count:=15",
                    f"camera_rate:={rate}",
                    "max_real_time_factor:=0",
                ],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            try:
                rtfs.clear()
                deadline = time.time() + 60.0
                while not rtfs and time.time() < deadline:
                    time.sleep(0.2)
                time.sleep(seconds)
                values = rtfs[1:] or rtfs
            finally:
                node.terminate()
                node.wait(timeout=30)
            out[rate] = {
                "mean": float(np.mean(values)) if values else None,
                "max": float(np.max(values)) if values else None,
                "samples": len(values),
            }
            print(f"  sim_rtf camera {rate} Hz: {out[rate]}", file=sys.stderr)
            time.sleep(2.0)
    finally:
        master.terminate()
        master.wait(timeout=30)
    return out


@benchmark("sim_rtf")
def sim_rtf():
    rtf = _node_rtfs([5.0, 0.001])
    with_camera, without_camera = rtf[5.0], rtf[0.001]
    return figures(
        rtf=with_camera["mean"],
        rtf_max=with_camera["max"],
        rtf_camera_off=without_camera["mean"],
        rtf_camera_off_max=without_camera["max"],
        target_rtf=1.0,
        fruit=15,
        camera_rate_hz=5.0,
    )
