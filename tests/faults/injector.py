#!/usr/bin/env python
"""The fault injector of the fault scenarios: a ROS node beside a running sim.launch that
watches the picking loop's state, injects faults when the loop enters given states, and
writes what it saw to a JSON report (rewritten after every event, so a killed run still
leaves one).

    ROS_MASTER_URI=... python tests/faults/injector.py PLAN REPORT.json

PLAN is one of PLANS: node_death (SIGKILL of segmentation, grasp detection, grid detection
and the planner at set points of the loop, each respawned by roslaunch), sensors (the
camera faults in turn while the loop waits to capture, then a slip of the held fruit during a
dispose, an e-stop during an approach and joint states that stop during a dispose), soak (a node drawn at random killed every minute of sim time), partition (the link between the rt and the gpu namespace cut, and the gpu side
frozen, at set points; FP_LINK and FP_GPU_PGID name the link and the gpu launch's process
group) or watch (no fault, the record only). The report holds every loop state line and every action goal the robot was sent
(arm trajectories, finger moves and grasps, with the wall time they were seen), and for each
fault the window in which it was in force."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
import xmlrpc.client

import numpy as np
import rosgraph
import rospy
import tf2_ros
from std_msgs.msg import Bool, String

from fruitpack_msgs.msg import ControllerStatus, ExecutePlanActionGoal, GraspActionGoal, MoveActionGoal, SimFruitArray
from fruitpack_msgs.srv import SimFault
from fruitpack_ros.master import wait_for_launch
from fruitpack_ros.probes import service_dependency, topic_dependency

GOAL_TOPICS = {
    "/fruitpack/execute_plan/goal": ExecutePlanActionGoal,
    "/franka_gripper/move/goal": MoveActionGoal,
    "/franka_gripper/grasp/goal": GraspActionGoal,
}

# (the state's n-th plain entry, node to kill, the dependency to watch until it is back)
NODE_DEATH = [
    ("segment", 1, "/segmentation", ("service", "/fruitpack/segment")),
    ("execute_dispose", 1, "/grid_detector", ("topic", "/grid_generator/Posearray_pub")),
    ("generate_grasps", 2, "/grasp_detector", ("service", "/fruitpack/detect_grasps")),
    ("plan_grasp", 3, "/planner", ("service", "/fruitpack/plan_trajectory")),
]
# Camera faults switched in turn (the next on before the last off) while the loop waits to
# capture; each stays on until the loop says it is waiting for the camera.
# freeze_camera last: it repeats the first frame rendered after it goes on, a good frame of the
# crate while the loop waits there (a frozen camera shows itself from its second frame on).
CAMERA_FAULTS = [
    "stop_camera",
    "stale_camera_stamps",
    "future_camera_stamps",
    "drop_camera_info",
    "zero_depth",
    "nan_depth",
    "wrong_camera_encodings",
    "freeze_camera",
]
# Partitions between the rt and the gpu machine (network namespaces, tests/faults/netns.py):
# (state, n-th entry, delay after it s, kind, how long s). "cut": the rt side's end of the veth
# link down; "freeze": SIGSTOP to every process of the gpu side, then SIGCONT.
PARTITIONS = [
    ("execute_dispose", 1, 0.5, "cut", 10.0),
    ("execute_grasp", 2, 0.3, "cut", 10.0),
    ("execute_dispose", 2, 0.5, "freeze", 12.0),
]
# The soak: every SOAK_PERIOD_S of sim time one of these, drawn with SOAK_SEED, is killed.
SOAK_NODES = [
    ("/segmentation", ("service", "/fruitpack/segment")),
    ("/grasp_detector", ("service", "/fruitpack/detect_grasps")),
    ("/grid_detector", ("topic", "/grid_generator/Posearray_pub")),
    ("/planner", ("service", "/fruitpack/plan_trajectory")),
    ("/next_best_view", ("service", "/fruitpack/next_best_view")),
    ("/cloud_registration", ("topic", "/fruitpack/cloud")),
    ("/cloud_fusion", ("service", "/fruitpack/fuse_views")),
]
SOAK_PERIOD_S = 60.0
SOAK_SEED = 11
PLANS = ("node_death", "sensors", "partition", "soak", "watch", "knock")


def descendants(pid):
    """Every process below pid (from /proc's parent links)."""
    children = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


class Injector:
    def __init__(self, plan, report_path):
        self.plan, self.report_path = plan, report_path
        self.lock = threading.Lock()
        self.t0 = time.time()
        self.report = {"plan": plan, "states": [], "goals": [], "faults": [], "summary": None, "errors": []}
        self.entries = {}  # state -> plain entries so far
        self.events = []  # (state, n) -> threading.Event, set on that entry
        self.waiting = threading.Event()
        self.last_waiting = ""
        self.done = threading.Event()
        self.master = rosgraph.Master("/fault_injector")
        self.probes = {}  # dependency -> its probe
        rospy.Subscriber("/fruitpack/loop/state", String, self.on_state, queue_size=50)
        rospy.Subscriber("/fruitpack/loop/summary", String, self.on_summary, queue_size=1)
        rospy.Subscriber("/sim/fruit", SimFruitArray, self.on_fruit, queue_size=1)
        self.controller_status = None
        rospy.Subscriber("/fruitpack/controller_status", ControllerStatus, self.on_controller_status, queue_size=1)
        self.estop_pub = rospy.Publisher("/fruitpack/estop", Bool, queue_size=1, latch=True)
        self.tf = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf)
        for topic, cls in GOAL_TOPICS.items():
            rospy.Subscriber(topic, cls, lambda msg, t=topic: self.on_goal(t), queue_size=20)

    # ------------------------------------------------------------------ records
    def now(self):
        return time.time() - self.t0

    def save(self):
        with self.lock:
            text = json.dumps(self.report, indent=1)
        tmp = self.report_path + ".tmp"
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, self.report_path)

    def on_state(self, msg):
        line = msg.data
        state, _, note = line.partition(": ")
        with self.lock:
            self.report["states"].append([self.now(), line])
            if not note:
                self.entries[state] = self.entries.get(state, 0) + 1
                for (s, n), ev in self.events:
                    if s == state and n == self.entries[state]:
                        ev.set()
            if note.startswith("waiting: "):
                self.last_waiting = note
                self.waiting.set()

    def on_controller_status(self, msg):
        self.controller_status = msg

    def on_fruit(self, msg):
        with self.lock:
            self.report["fruit"] = [{"id": f.id, "location": f.location} for f in msg.fruit]

    def on_summary(self, msg):
        with self.lock:
            self.report["summary"] = json.loads(msg.data)
        self.done.set()

    def on_goal(self, topic):
        with self.lock:
            self.report["goals"].append([self.now(), topic])

    def when(self, state, n):
        ev = threading.Event()
        with self.lock:
            if self.entries.get(state, 0) >= n:
                ev.set()
            self.events.append(((state, n), ev))
        return ev

    def wait_for(self, ev, timeout):
        t_end = time.time() + timeout
        while not rospy.is_shutdown() and not self.done.is_set() and time.time() < t_end:
            if ev.wait(0.1):
                return True
        return False

    # ------------------------------------------------------------------ faults
    def node_pid(self, node):
        uri = self.master.lookupNode(node)
        code, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/fault_injector")
        if code != 1:
            raise RuntimeError(f"{node} gave no pid")
        return int(pid)

    def up(self, kind, name):
        """The picking loop's own probe of the dependency (fruitpack_ros.probes), on a short timeout."""
        if name not in self.probes:
            make = service_dependency if kind == "service" else topic_dependency
            self.probes[name] = make(name, timeout=0.1).probe
        try:
            return self.probes[name]() is None
        except (rosgraph.MasterError, OSError):
            return False

    def kill(self, state, n, node, dependency):
        if not self.wait_for(self.when(state, n), 900):
            self.report["errors"].append(f"the loop never entered {state} {n} time(s)")
            return
        self.kill_now(node, dependency, state)

    def kill_now(self, node, dependency, at):
        pid = self.node_pid(node)
        os.kill(pid, signal.SIGKILL)
        fault = {"fault": f"kill {node}", "at_state": at, "start": self.now(), "end": None, "dependency": dependency[1]}
        with self.lock:
            self.report["faults"].append(fault)
        self.save()
        time.sleep(0.5)  # the old process gone for sure before looking for the new one
        while not rospy.is_shutdown() and not self.up(*dependency):
            time.sleep(0.02)
        fault["end"] = self.now()
        self.save()

    def set_fault(self, name, enable):
        res = rospy.ServiceProxy("/sim/fault", SimFault)(name, enable)
        if not res.success:
            raise RuntimeError(f"/sim/fault {name}: {res.message}")

    def run_node_death(self):
        for state, n, node, dependency in NODE_DEATH:
            self.kill(state, n, node, dependency)

    def run_partition(self):
        link, gpu_pgid = os.environ["FP_LINK"], int(os.environ["FP_GPU_PGID"])
        for state, n, delay, kind, hold in PARTITIONS:
            if not self.wait_for(self.when(state, n), 900):
                self.report["errors"].append(f"the loop never entered {state} {n} time(s)")
                return
            time.sleep(delay)
            fault = {"fault": f"{kind} during {state} {n}", "start": self.now(), "end": None}
            with self.lock:
                self.report["faults"].append(fault)
            frozen = []
            if kind == "cut":
                subprocess.run(["ip", "link", "set", "dev", link, "down"], check=True)
            else:  # roslaunch starts each node in its own session: every descendant, one by one
                frozen = [gpu_pgid] + descendants(gpu_pgid)
                for pid in frozen:
                    os.kill(pid, signal.SIGSTOP)
                fault["processes"] = len(frozen)
            self.save()
            time.sleep(hold)
            if kind == "cut":
                subprocess.run(["ip", "link", "set", "dev", link, "up"], check=True)
            for pid in frozen:
                try:
                    os.kill(pid, signal.SIGCONT)
                except ProcessLookupError:
                    pass
            fault["end"] = self.now()
            self.save()

    def run_soak(self):
        import random

        rng = random.Random(SOAK_SEED + int(os.environ.get("FP_SOAK_SCENE", "0")))
        next_kill = None
        while not rospy.is_shutdown() and not self.done.is_set():
            now = rospy.Time.now().to_sec()
            if now > 0 and next_kill is None:
                next_kill = now + SOAK_PERIOD_S
            if next_kill is not None and now >= next_kill:
                node, dependency = rng.choice(SOAK_NODES)
                self.kill_now(node, dependency, f"sim {now:.0f} s")
                next_kill = rospy.Time.now().to_sec() + SOAK_PERIOD_S
            time.sleep(0.2)

    def run_watch(self):
        """No fault: only the record of states and goals (the task-fault scenarios)."""

    def run_knock(self):
        """Once the loop has put its first fruit on the tray and returns, that fruit is knocked
        off the tray (knock_placed_fruit_off): the tray check must find its cell empty."""
        deadline = time.time() + 900
        tray_at_start = None  # the fruit the scene put on the tray
        while time.time() < deadline and not self.done.is_set():
            with self.lock:
                returns = self.entries.get("return", 0)
                fruit = self.report.get("fruit")
            if fruit is not None:
                on_tray = sum(f["location"] == "tray" for f in fruit)
                tray_at_start = on_tray if tray_at_start is None else tray_at_start
                if returns and on_tray > tray_at_start:
                    break
            time.sleep(0.1)
        else:
            self.report["errors"].append("no fruit was put on the tray")
            return
        self.set_fault("knock_placed_fruit_off", True)
        self.set_fault("knock_placed_fruit_off", False)
        self.report["faults"].append({"fault": "knock_placed_fruit_off", "start": self.now(), "end": self.now()})
        self.save()

    def run_sensors(self):
        # The tray's marker covered before the loop first looks at the grid.
        if not self.wait_for(self.when("detect_grid", 1), 900):
            self.report["errors"].append("the loop never looked at the grid")
            return
        self.waiting.clear()
        self.set_fault("hide_tray_marker", True)
        fault = {"fault": "hide_tray_marker", "start": self.now(), "end": None, "waiting": None}
        with self.lock:
            self.report["faults"].append(fault)
        if self.wait_for(self.waiting, 120):
            fault["waiting"], fault["waiting_at"] = self.last_waiting, self.now()
        self.set_fault("hide_tray_marker", False)
        fault["end"] = self.now()
        self.save()
        # Switched on during the first dispose: no frame the next capture could take is good.
        # Each next fault goes on as soon as the loop says it waits (it then sleeps its backoff
        # delay before the next try, which sees only the new fault).
        if not self.wait_for(self.when("execute_dispose", 1), 900):
            self.report["errors"].append("the loop never disposed")
            return
        previous = None
        for name in CAMERA_FAULTS:
            self.waiting.clear()
            self.set_fault(name, True)
            if previous:
                self.set_fault(previous["fault"], False)
                previous["end"] = self.now()
            fault = {"fault": name, "start": self.now(), "end": None, "waiting": None}
            with self.lock:
                self.report["faults"].append(fault)
            self.save()
            if self.wait_for(self.waiting, 120):
                fault["waiting"], fault["waiting_at"] = self.last_waiting, self.now()
            previous = fault
        self.set_fault(previous["fault"], False)
        previous["end"] = self.now()
        self.save()
        # Then a slip during the next dispose: the fruit must be counted as dropped.
        if not self.wait_for(self.when("execute_dispose", 2), 900):
            self.report["errors"].append("the loop never disposed a second time")
            return
        time.sleep(1.0)  # lifted clear of the crate's fruit
        opened = self.when("open", self.entries.get("open", 0) + 1)
        self.set_fault("slip_held_fruit", True)
        fault = {"fault": "slip_held_fruit", "start": self.now(), "end": None}
        self.report["faults"].append(fault)
        self.wait_for(opened, 300)
        self.set_fault("slip_held_fruit", False)
        fault["end"] = self.now()
        self.save()
        # An e-stop during the next approach, then joint states that stop during a dispose:
        # the controller ramps the arm to rest (stop time and distance recorded), the loop waits.
        self.stop_fault("estop", ("execute_grasp", self.entries.get("execute_grasp", 0) + 1), 1.0, 3.0)
        self.stop_fault("stop_joint_states", ("execute_dispose", self.entries.get("execute_dispose", 0) + 1), 1.5, 3.0)

    def stop_fault(self, name, when, delay, hold):
        if not self.wait_for(self.when(*when), 900):
            self.report["errors"].append(f"the loop never entered {when[0]} {when[1]} time(s)")
            return
        time.sleep(delay)
        before = self.tcp()
        self.waiting.clear()
        fault = {"fault": name, "start": self.now(), "end": None, "waiting": None}
        with self.lock:
            self.report["faults"].append(fault)
        if name == "estop":
            self.estop_pub.publish(Bool(data=True))
        else:
            self.set_fault(name, True)
        time.sleep(hold)
        if self.waiting.is_set():
            fault["waiting"] = self.last_waiting
        if name == "estop":
            self.estop_pub.publish(Bool(data=False))
        else:
            self.set_fault(name, False)
        fault["end"] = self.now()
        time.sleep(0.3)  # the arm's state after the fault, before the loop moves it again
        after = self.tcp()
        status = self.controller_status
        if before is not None and after is not None:
            fault["stop_distance_mm"] = 1000.0 * float(np.linalg.norm(after - before))
        if status is not None:
            fault.update(
                stop_ms=status.last_stop_duration_ms,
                stop_bound_ms=status.last_stop_bound_ms,
                stop_reason=status.last_stop_reason,
            )
        self.save()

    def tcp(self):
        try:
            t = self.tf.lookup_transform("world", "panda_hand_tcp", rospy.Time(0), rospy.Duration(0.5)).transform
            return np.array([t.translation.x, t.translation.y, t.translation.z])
        except (tf2_ros.LookupException, tf2_ros.ExtrapolationException, tf2_ros.ConnectivityException):
            return None


def main():
    plan, report = sys.argv[1], sys.argv[2]
    if plan not in PLANS:
        sys.exit(f"unknown plan {plan!r}; known: {', '.join(PLANS)}")
    wait_for_launch("/sim/fault", 600.0)
    rospy.init_node("fault_injector", disable_signals=True)
    inj = Injector(plan, report)
    inj.save()
    try:
        getattr(inj, "run_" + plan)()
    except Exception as err:  # recorded: the test says what went wrong
        inj.report["errors"].append(f"{type(err).__name__}: {err}")
    inj.save()
    inj.done.wait(1200)
    inj.save()


if __name__ == "__main__":
    main()
