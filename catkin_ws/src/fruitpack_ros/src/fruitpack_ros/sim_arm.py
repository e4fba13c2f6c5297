"""Setting up the simulated arm through ROS, for rostests and tools that drive the sim node.

A camera frame in flight when the arm is put somewhere was taken before the move, and a node's
clock (from /clock) can trail the sim's: "the time now" after the service call does not separate
frames taken before the move from frames taken after it. The first /joint_states sample that shows the arm at its new place does:
the sim reads the state and takes its camera snapshot in that order in every step, so every frame
stamped at or after that sample's stamp shows the arm at rest there."""

from __future__ import annotations

import threading
import time

import numpy as np
import rospy
from sensor_msgs.msg import JointState

from fruitpack_msgs.srv import SimSetJointPositions

SET_JOINTS_SERVICE = "sim/set_joint_positions"
JOINT_STATES_TOPIC = "joint_states"
AT_REST_TOLERANCE_RAD = 1e-3


def place_arm(q, timeout: float = 60.0) -> rospy.Time:
    """Put the sim's arm at rest at q; returns the sim stamp from which it is there.

    Raises RuntimeError when the sim refuses q or no joint state shows the arm at q in time."""
    q = np.asarray(q, dtype=float)
    arrived = threading.Event()
    stamp = []

    def on_state(msg):
        if (
            not arrived.is_set()
            and len(msg.position) >= len(q)
            and np.abs(np.asarray(msg.position[: len(q)]) - q).max() < AT_REST_TOLERANCE_RAD
        ):
            stamp.append(msg.header.stamp)
            arrived.set()

    rospy.wait_for_service(SET_JOINTS_SERVICE, timeout)
    sub = rospy.Subscriber(JOINT_STATES_TOPIC, JointState, on_state, queue_size=10)
    try:
        start = time.monotonic()
        while sub.get_num_connections() == 0 and time.monotonic() - start < timeout:
            time.sleep(0.01)  # subscribed before the call, so the first sample at q is not missed
        res = rospy.ServiceProxy(SET_JOINTS_SERVICE, SimSetJointPositions)(list(q))
        if not res.success:
            raise RuntimeError(f"the sim refused the joint positions: {res.message}")
        if not arrived.wait(max(0.0, timeout - (time.monotonic() - start))):
            raise RuntimeError(f"no {JOINT_STATES_TOPIC} showed the arm at the new positions within {timeout:.0f} s")
    finally:
        sub.unregister()
    return stamp[0]
