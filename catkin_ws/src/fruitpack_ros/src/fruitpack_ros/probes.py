"""Probes of ROS dependencies for `fruitpack.loop.health` (the picking_loop node's, and the
fault tests').

A service is up when the master knows it and its node accepts a connection (a node killed
with SIGKILL leaves its registration behind; the connection is what fails). A topic is up when
one of its publishers' nodes answers on its XML-RPC API (the same check as `rosnode ping`)."""

from __future__ import annotations

import http.client
import xmlrpc.client

import rosgraph
import rospy

from fruitpack.loop.health import Dependency

PROBE_TIMEOUT_S = 1.0


class _TimeoutTransport(xmlrpc.client.Transport):
    def __init__(self, timeout: float):
        super().__init__()
        self._timeout = timeout

    def make_connection(self, host):
        conn = super().make_connection(host)
        conn.timeout = self._timeout
        return conn


def node_answers(uri: str, timeout: float = PROBE_TIMEOUT_S) -> bool:
    try:
        code, _, _ = xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout)).getPid("/fruitpack_probe")
        return code == 1
    except (TimeoutError, OSError, http.client.HTTPException, xmlrpc.client.Error):
        return False


def service_dependency(name: str, timeout: float = PROBE_TIMEOUT_S) -> Dependency:
    name = rospy.resolve_name(name)  # named as the master lists it, in the node's namespace

    def probe() -> str | None:
        try:
            rospy.wait_for_service(name, timeout=timeout)
            return None
        except rospy.ROSException:
            return f"service not answering within {timeout:g} s"
        except rospy.ROSInterruptException:
            return "shutting down"

    return Dependency(name, probe)


def topic_dependency(topic: str, timeout: float = PROBE_TIMEOUT_S) -> Dependency:
    topic = rospy.resolve_name(topic)  # the master lists resolved names: the node's namespace, remaps
    master = rosgraph.Master(rospy.get_name() + "_probe")

    def probe() -> str | None:
        publishers, _, _ = master.getSystemState()
        nodes = next((n for t, n in publishers if t == topic), [])
        if not nodes:
            return "no publisher"
        for node in nodes:
            try:
                if node_answers(master.lookupNode(node), timeout):
                    return None
            except (rosgraph.MasterError, OSError):
                continue
        return f"its publisher{'s' if len(nodes) > 1 else ''} {', '.join(nodes)} not answering"

    return Dependency(topic, probe)
