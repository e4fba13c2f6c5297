"""A node's /diagnostics through diagnostic_updater, the same way in every Python node: the
node's name as hardware id, checks added as functions that return (level, message, values),
published every PERIOD_S of wall time from a thread of its own (a node busy in a service
callback still reports; one that died stops, which the aggregator turns STALE)."""

import threading
import time

import diagnostic_updater
import rospy
from diagnostic_msgs.msg import DiagnosticStatus

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
PERIOD_S = 0.5  # under the aggregator's 1.5 s stale timeout, with room for a late tick


class NodeDiagnostics:
    def __init__(self):
        self.updater = diagnostic_updater.Updater()  # published by our thread, not its period
        self.updater.setHardwareID(rospy.get_name().lstrip("/"))
        self._latency = {}  # name -> (last ms, count)
        self._lock = threading.Lock()
        threading.Thread(target=self._run, daemon=True).start()

    def add(self, name: str, check):
        """check() -> (level, message, {key: value}); an exception in it is the check's ERROR."""

        def run(stat):
            try:
                level, message, values = check()
            except Exception as err:  # a broken check must not stop the others
                level, message, values = ERROR, f"check failed: {err}", {}
            stat.summary(level, message)
            for k, v in values.items():
                stat.add(str(k), str(v))
            return stat

        self.updater.add(name, run)

    def latency(self, name: str, ms: float) -> None:
        """Record one call's wall time (ms) for the `name` latency value of the requests check."""
        with self._lock:
            _, n = self._latency.get(name, (0.0, 0))
            self._latency[name] = (float(ms), n + 1)

    def latencies(self) -> dict:
        with self._lock:
            return {f"{k} last ms": f"{v[0]:.1f}" for k, v in self._latency.items()} | {
                f"{k} calls": v[1] for k, v in self._latency.items()
            }

    def _run(self):
        while not rospy.is_shutdown():
            try:
                self.updater.force_update()
            except rospy.ROSException:
                if rospy.is_shutdown():  # the topic closed under a shutdown: nothing left to report
                    return
                raise
            time.sleep(PERIOD_S)
