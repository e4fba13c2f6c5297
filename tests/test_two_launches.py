"""rt.launch and gpu.launch started as two roslaunch processes against one master (the rt
machine's), as on the lab's two machines, both pushed into one namespace (`ns:=`): the loop
completes a pick, and while it runs every topic and service of the graph lies in the cell's
namespace but the global ones (TF, the sim's clock, rosout, diagnostics)."""

import json
import os
import signal
import socket
import subprocess
import time

import pytest

pytest.importorskip("rospkg")

import rosgraph  # noqa: E402

LIMIT_S = 480.0
NS = "cell_a"
# names no cell owns (the diagnostics topics are global by ROS's convention, as /rosout is)
GLOBAL = {"/tf", "/tf_static", "/clock", "/rosout", "/rosout_agg", "/diagnostics", "/diagnostics_agg"}
GLOBAL |= {"/diagnostics_toplevel_state"}
GLOBAL_PREFIX = "/rosout/"  # the master's rosout node's own services


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)


def test_rt_and_gpu_halves_as_two_launches_complete_a_pick(tmp_path):
    port = _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}")
    attempts = tmp_path / "attempts.jsonl"
    logs = [open(tmp_path / f"{name}.log", "w") for name in ("rt", "gpu")]
    rt = subprocess.Popen(
        [
            "roslaunch",
            "-p",
            str(port),
            "fruitpack_bringup",
            "rt.launch",
            f"ns:={NS}",
            "count:=2",
            "seed:=11",
            "max_placed:=1",
            f"attempts_path:={attempts}",
        ],
        env=env,
        stdout=logs[0],
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    gpu = subprocess.Popen(
        ["roslaunch", "--wait", "fruitpack_bringup", "gpu.launch", f"ns:={NS}"],
        env=env,
        stdout=logs[1],
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    lines, start, outside, names = [], time.time(), set(), set()
    try:
        while time.time() - start < LIMIT_S and rt.poll() is None and gpu.poll() is None:
            if attempts.exists():
                lines = [json.loads(x) for x in attempts.read_text().splitlines() if x.strip()]
                if lines and not names:
                    # an attempt made: every node of both halves is up and talking
                    pubs, subs, services = rosgraph.Master(
                        "/test_two_launches", master_uri=env["ROS_MASTER_URI"]
                    ).getSystemState()
                    names = {name for name, _ in pubs + subs + services}
                    outside = {n for n in names if not n.startswith((f"/{NS}/", GLOBAL_PREFIX)) and n not in GLOBAL}
                if any(a["placed"] for a in lines):
                    break
            time.sleep(1.0)
    finally:
        _stop(gpu)
        _stop(rt)
        for f in logs:
            f.close()
    tail = (tmp_path / "rt.log").read_text()[-3000:]
    assert any(a["placed"] for a in lines), f"no fruit placed in {time.time() - start:.0f} s: {lines}\n{tail}"
    for name in (f"/{NS}/fruitpack/plan_trajectory", f"/{NS}/fruitpack/detect_grasps", f"/{NS}/camera/color/image_raw"):
        assert name in names, f"{name} not in the graph"
    assert outside == set(), f"outside the cell's namespace: {sorted(outside)}"
