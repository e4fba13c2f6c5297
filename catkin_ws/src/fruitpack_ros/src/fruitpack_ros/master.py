"""Waiting for a launch before a client node starts."""

from __future__ import annotations

import time

import rosgraph
import rosgraph.names


def wait_for_launch(service: str, timeout: float) -> None:
    """Until the ROS master answers and `service` is advertised, or RuntimeError after
    `timeout` s. A node may init only then: roslaunch sets its parameters (/use_sim_time
    among them) before it starts any node, and rospy reads /use_sim_time once, at init; a
    node started earlier keeps the wall clock and sees every sim stamp as old."""
    deadline = time.monotonic() + timeout
    while not rosgraph.is_master_online():
        if time.monotonic() > deadline:
            raise RuntimeError(
                f"no ROS master at {rosgraph.get_master_uri()} within {timeout:g} s: start the "
                "launch first (or use --sim)"
            )
        time.sleep(0.5)
    # a relative name is the cell's: in ROS_NAMESPACE, as the node will resolve it
    service = rosgraph.names.ns_join(rosgraph.names.get_ros_namespace(), service)
    master = rosgraph.Master("/fruitpack_cli")
    while True:
        try:
            master.lookupService(service)
            return
        except rosgraph.MasterError:
            if time.monotonic() > deadline:
                raise TimeoutError(f"{service} not available within {timeout:.0f} s: is the launch running?") from None
            time.sleep(0.5)
