#!/usr/bin/env python
"""Checks the cell's diagnostics on a running sim.launch (loop off), as an operator would:

    ROS_MASTER_URI=... python tests/diagnostics_check.py REPORT.json NODE_TO_KILL

Waits for rosdiagnostic's report (the aggregated /diagnostics_agg) to show every expected node
OK, kills NODE_TO_KILL (SIGKILL, a crash), and measures the wall time until its status turns STALE or
ERROR. The report: the OK listing (rosdiagnostic's lines), the seconds to OK, the killed node's
level after the kill and the seconds it took."""

import json
import os
import signal
import subprocess
import sys
import time
from xmlrpc.client import ServerProxy

import rosgraph
import rosnode
import rospy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from fruitpack_ros.master import wait_for_launch

ROOT = "/fruitpack"
ROSDIAGNOSTIC = (
    "import rosdiagnostic.rosdiagnostic as r; r.rosdiagnosticmain(['rosdiagnostic', '-l', '0', '--nocolor'])"
)


def main():
    report_path, victim = sys.argv[1], sys.argv[2].strip("/")
    wait_for_launch("/fruitpack/plan_trajectory", 300.0)
    rospy.init_node("diagnostics_check", anonymous=True)
    latest = {}

    def on_agg(msg):
        latest.clear()
        latest.update({s.name: s for s in msg.status})

    rospy.Subscriber("/diagnostics_agg", DiagnosticArray, on_agg, queue_size=1)
    t0, ok_after = time.monotonic(), None
    while time.monotonic() - t0 < 240.0:
        top = latest.get(ROOT)
        if top is not None and top.level == DiagnosticStatus.OK:
            ok_after = time.monotonic() - t0
            break
        time.sleep(0.2)
    listing = subprocess.run(
        [sys.executable, "-c", ROSDIAGNOSTIC], capture_output=True, text=True, timeout=30
    ).stdout.splitlines()
    nodes = {n: s.level for n, s in latest.items() if n.count("/") == 2}
    # the workcell as rviz shows it (workcell_markers, latched)
    from visualization_msgs.msg import MarkerArray

    try:
        shown = rospy.wait_for_message("/fruitpack/workcell_markers", MarkerArray, timeout=20.0)
        workcell = sorted(m.text for m in shown.markers)
    except rospy.ROSException:
        workcell = None
    # The node dies at once (SIGKILL, as a crash): rosnode kill asks it to shut down, which a
    # node takes seconds over, and the death's moment would be unknown.
    uri = rosnode.get_api_uri(rosgraph.Master("/diagnostics_check"), "/" + victim)
    code, _, pid = ServerProxy(uri).getPid("/diagnostics_check")
    os.kill(int(pid), signal.SIGKILL)
    killed, down_after, level = time.monotonic(), None, None
    while time.monotonic() - killed < 10.0:
        s = latest.get(f"{ROOT}/{victim}")
        if s is not None and s.level in (DiagnosticStatus.ERROR, DiagnosticStatus.STALE):
            down_after, level = time.monotonic() - killed, int(s.level)
            break
        time.sleep(0.05)
    with open(report_path, "w") as f:
        json.dump(
            {
                "ok_after_s": ok_after,
                "top_message": latest.get(ROOT).message if ROOT in latest else None,
                "nodes": nodes,
                "workcell_markers": workcell,
                "listing": listing,
                "victim": victim,
                "down_after_s": down_after,
                "down_level": level,
            },
            f,
            indent=1,
        )


if __name__ == "__main__":
    main()
