"""fruitpack_sim_bridge (the sim node's 1 kHz ROS traffic in roscpp) against a real ROS master:
every state it publishes is answered by the command stamped with it, a command stamped with
another state does not count as the answer, and malformed input is refused."""

import os
import socket
import subprocess
import sys

import pytest

pytest.importorskip("rospkg")
bridge_module = pytest.importorskip("fruitpack_sim_bridge")

# The bridge is the process's roscpp node, and roscpp is initialised once per process: the test
# runs in a child of its own (so do a rostest's nodes).
CHILD = r"""
import sys, time
import rospy
from sensor_msgs.msg import JointState
from fruitpack_sim_bridge import LockstepBridge

rospy.init_node("bridge_test_sim")
bridge = LockstepBridge("bridge_test_sim_io", rospy.get_namespace(), ["j1", "j2"])
pub = rospy.Publisher("/joint_velocity_controller/command_stamped", JointState, queue_size=10, tcp_nodelay=True)
stale = {"on": False}

def controller(msg):  # a lockstep controller: answers each state with 2 x position, stamped with it
    out = JointState()
    out.header.stamp = msg.header.stamp - rospy.Duration(0, 1) if stale["on"] else msg.header.stamp
    out.velocity = [2.0 * msg.position[0], -1.0]
    pub.publish(out)

rospy.Subscriber("/joint_states", JointState, controller, queue_size=10, tcp_nodelay=True)
deadline = time.time() + 20.0
while bridge.command_publishers() == 0 and time.time() < deadline:
    time.sleep(0.01)
print("publishers", bridge.command_publishers())
time.sleep(0.5)  # the bridge's /joint_states has found its subscriber too
bridge.take_commands()
answered, right = 0, 0
for i in range(200):
    bridge.publish_state(5, 1000 * i, [float(i), 0.0], [0.0, 0.0], [0.0, 0.0])
    if bridge.wait_for_command(1.0):
        answered += 1
    commands = bridge.take_commands()
    right += bool(commands) and commands[-1] == [2.0 * i, -1.0]
print("answered", answered, "right", right)
stale["on"] = True
bridge.publish_state(6, 0, [1.0, 0.0], [0.0, 0.0], [0.0, 0.0])
start = time.time()
print("stale answered", bridge.wait_for_command(0.3), "waited", round(time.time() - start, 2),
      "received", len(bridge.take_commands()))
try:
    bridge.publish_state(6, 1, [1.0], [0.0], [0.0])
    print("short state accepted")
except ValueError as err:
    print("short state refused:", err)
bridge.shutdown()
print("done")
"""


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_bridge_waits_for_the_command_stamped_with_each_state(tmp_path):
    port = _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}")
    master = subprocess.Popen(
        ["rosmaster", "--core", "-p", str(port)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT
    )
    try:
        out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=120)
    finally:
        master.terminate()
        master.wait(timeout=10)
    lines = {line.split(" ", 1)[0]: line for line in out.stdout.splitlines()}
    assert "done" in lines, out.stdout + out.stderr
    assert lines["publishers"] == "publishers 1"
    assert lines["answered"] == "answered 200 right 200"
    stale = lines["stale"].split()
    assert stale[2] == "False" and float(stale[4]) >= 0.29 and int(stale[6]) == 1  # received, not the answer
    assert lines["short"].startswith("short state refused: LockstepBridge.publish_state: expected 2 values")
