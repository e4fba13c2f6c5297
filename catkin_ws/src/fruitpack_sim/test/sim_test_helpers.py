"""Shared pieces of the sim node's rostests: latest-message caches and a wall-clock command
publisher (commands must keep coming faster than the driver's command timeout)."""

import collections
import threading
import time

import numpy as np
import rospy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from fruitpack.robot.ik import resolved_rate
from fruitpack_msgs.msg import SimFruitArray, SimStatus


class Latest:
    def __init__(self, topic, msg_type, history=0):
        self.msg = None
        self.count = 0
        self.history = collections.deque(maxlen=history)
        self._cond = threading.Condition()
        rospy.Subscriber(topic, msg_type, self._cb, queue_size=1)

    def _cb(self, msg):
        with self._cond:
            self.msg = msg
            self.count += 1
            self.history.append(msg)
            self._cond.notify_all()

    def wait(self, timeout=30.0, newer_than=0):
        deadline = time.time() + timeout
        with self._cond:
            while self.count <= newer_than:
                left = deadline - time.time()
                if left <= 0:
                    raise AssertionError(f"no message within {timeout:.0f} s")
                self._cond.wait(left)
            return self.msg


class SimClient:
    def __init__(self):
        self.joints = Latest("/joint_states", JointState, history=5000)
        self.status = Latest("/sim/status", SimStatus, history=100)
        self.fruit = Latest("/sim/fruit", SimFruitArray)
        self.command_pub = rospy.Publisher("/joint_velocity_controller/command", Float64MultiArray, queue_size=1)
        self._command = None
        self._lock = threading.Lock()
        threading.Thread(target=self._publish_loop, daemon=True).start()

    def _publish_loop(self):
        while not rospy.is_shutdown():
            with self._lock:
                cmd = self._command
            if cmd is not None:
                self.command_pub.publish(Float64MultiArray(data=list(cmd)))
            time.sleep(0.004)

    def send(self, velocities):
        """Keep publishing these velocities (None: stop publishing)."""
        with self._lock:
            self._command = None if velocities is None else list(velocities)

    def q(self):
        return list(self.joints.wait().position[:7])

    def wait_sim(self, seconds):
        start = self.joints.wait().header.stamp.to_sec()
        while self.joints.wait().header.stamp.to_sec() - start < seconds:
            time.sleep(0.002)


class LockstepController:
    """Acts as the 1 kHz controller does in simulation: answers every joint state with a
    stamped command carrying that state's stamp, so the sim's lockstep sees a fresh command
    each step."""

    def __init__(self):
        self.velocities = None
        self.answered = 0
        self.first_stamp = self.last_stamp = None  # of the states answered with a command (s)
        self.pub = rospy.Publisher(
            "/joint_velocity_controller/command_stamped", JointState, queue_size=1, tcp_nodelay=True
        )
        rospy.Subscriber("/joint_states", JointState, self._on_state, queue_size=1, tcp_nodelay=True)

    def _on_state(self, state):
        v = self.velocities
        if v is None:
            return
        cmd = JointState()
        cmd.header.stamp = state.header.stamp
        cmd.name = list(state.name[:7])
        cmd.velocity = list(v)
        self.pub.publish(cmd)
        self.answered += 1
        t = state.header.stamp.to_sec()
        if self.first_stamp is None:
            self.first_stamp = t
        self.last_stamp = t


def move_tcp(sim, kin, target, limits, tol=0.002, timeout=15.0, until=None):
    """Resolved-rate motion of the TCP to a position, orientation kept, a command every 5 ms of
    wall time, until within tol, timeout s, or until() is true; returns the distance left (m)."""
    start = time.time()
    while time.time() - start < timeout and not (until and until()):
        q = np.array(sim.q())
        err = target - kin.forward(q)[:3, 3]
        if np.linalg.norm(err) < tol:
            break
        v = err / max(np.linalg.norm(err), 1e-9) * min(0.1, 4 * np.linalg.norm(err))
        sim.send(resolved_rate(kin, q, np.concatenate([v, np.zeros(3)]), limits=limits).tolist())
        time.sleep(0.005)
    sim.send(None)
    sim.wait_sim(0.1)
    return float(np.linalg.norm(target - kin.forward(np.array(sim.q()))[:3, 3]))
