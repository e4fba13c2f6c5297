#!/usr/bin/env python
"""Checks what the operator sees in rviz on a running sim.launch (loop off):

    ROS_MASTER_URI=... python tests/rviz_check.py REPORT.json SHOT_DIR

1. A loop state line on fruitpack/loop/state comes back as workcell_markers' caption
   (fruitpack/loop/state_text) with the state on its first line.
2. rviz with fruitpack.rviz on a virtual display (Xvfb): a screenshot once the workcell
   markers and the filtered cloud are in, then the workcell markers deleted and a second one.
   The report gives, per shot, the share of the 3D view's pixels in the table's colour and in
   the crate's, so that the test can tell the workcell display has data (and goes blank
   without it)."""

import colorsys
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rospkg
import rospy
from PIL import Image, ImageGrab
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from fruitpack_ros.master import wait_for_launch

STATE = "GO_TO_VIEW: view top: best grasp scores 0.41 (< 0.5): the next view first"
SETTLE_S = 25.0  # rviz's first frames under a software renderer
SIZE = (1280, 800)


def colour_shares(path: Path) -> dict:
    """Shares of the render area's pixels near the table's and the crate's hues (workcell.yaml's
    colours as rviz lights them: hue kept, saturation and value vary)."""
    img = np.asarray(Image.open(path).convert("RGB"), float) / 255.0
    h, w, _ = img.shape
    view = img[int(0.05 * h) : int(0.95 * h), int(0.25 * w) : int(0.75 * w)]  # the 3D view's middle
    hsv = np.array([colorsys.rgb_to_hsv(*p) for p in view.reshape(-1, 3)[::7]])
    hue, sat, val = hsv[:, 0] * 360.0, hsv[:, 1], hsv[:, 2]
    lit = (sat > 0.15) & (val > 0.15)
    return {
        "table": float(np.mean(lit & (hue > 15) & (hue < 45))),
        "crate": float(np.mean(lit & (hue > 200) & (hue < 235))),
        "grey": float(np.mean(sat < 0.08)),
    }


def shot(display: str, path: Path, xvfb, rviz) -> dict:
    if xvfb.poll() is not None or rviz.poll() is not None:
        raise RuntimeError(f"before the screenshot: Xvfb exit {xvfb.poll()}, rviz exit {rviz.poll()}")
    ImageGrab.grab(xdisplay=display).save(path)
    return colour_shares(path)


def main():
    report_path, shots = Path(sys.argv[1]), Path(sys.argv[2])
    print(f"display {os.environ.get('DISPLAY')}", flush=True)
    shots.mkdir(parents=True, exist_ok=True)
    wait_for_launch("/fruitpack/plan_trajectory", 300.0)
    rospy.init_node("rviz_check", anonymous=True)
    report = {}
    # 1. the caption
    texts = []
    rospy.Subscriber("fruitpack/loop/state_text", Marker, lambda m: texts.append(m.text))
    state_pub = rospy.Publisher("fruitpack/loop/state", String, queue_size=1, latch=True)
    state_pub.publish(String(STATE))
    deadline = time.time() + 30.0
    while time.time() < deadline and not any(t.startswith("GO_TO_VIEW\n") for t in texts):
        time.sleep(0.2)
    report["caption"] = texts[-1] if texts else None
    # 2. rviz on Xvfb
    rospy.wait_for_message("fruitpack/workcell_markers", MarkerArray, timeout=60.0)
    rospy.wait_for_message("fruitpack/cloud_world", PointCloud2, timeout=120.0)
    number = next(n for n in range(90, 200) if not Path(f"/tmp/.X{n}-lock").exists())
    display = f":{number}"
    xvfb = subprocess.Popen(
        ["Xvfb", display, "-screen", "0", f"{SIZE[0]}x{SIZE[1]}x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=open(shots / "xvfb.log", "w"),
    )
    deadline = time.time() + 20.0
    while not Path(f"/tmp/.X11-unix/X{number}").exists() and time.time() < deadline and xvfb.poll() is None:
        time.sleep(0.1)
    print(f"Xvfb on {display}", flush=True)
    config = Path(rospkg.RosPack().get_path("fruitpack_bringup")) / "rviz" / "fruitpack.rviz"
    env = dict(os.environ, DISPLAY=display, LIBGL_ALWAYS_SOFTWARE="1")
    rviz = subprocess.Popen(
        ["rviz", "-d", str(config), "__name:=rviz_check"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        time.sleep(SETTLE_S)
        report["rviz_alive"] = rviz.poll() is None
        report["with_workcell"] = shot(display, shots / "rviz_workcell.png", xvfb, rviz)
        clear = MarkerArray(markers=[Marker(action=Marker.DELETEALL, ns="workcell")])
        rospy.Publisher("fruitpack/workcell_markers", MarkerArray, queue_size=1, latch=True).publish(clear)
        time.sleep(5.0)
        report["without_workcell"] = shot(display, shots / "rviz_no_workcell.png", xvfb, rviz)
    finally:
        rviz.terminate()
        xvfb.terminate()
        rviz.wait(timeout=20)
        xvfb.wait(timeout=20)
    report_path.write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
