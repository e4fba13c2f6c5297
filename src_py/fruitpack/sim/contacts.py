"""Which contacts of the simulated world involve the robot, for the collision reflex's report and
the arm-on-workcell count (fruitpack.sim.runner)."""

from __future__ import annotations

import mujoco
import numpy as np


def robot_geom_mask(world) -> np.ndarray:
    """Per geom: the robot's (every link but the base, the fingers and the camera)."""
    m = world.model
    names = [m.body(int(b)).name for b in m.geom_bodyid]
    return np.array([(b.startswith("panda_") and b != "panda_link0") or b == "camera_link" for b in names])


def contact_groups(world):
    """Geom masks: the robot beyond its base and fingers (link1..hand, camera), and the
    workcell (table, crate, tray). The base stands on the table; the fingers may touch."""
    m = world.model
    body_names = [m.body(int(b)).name for b in m.geom_bodyid]
    names = [m.geom(g).name for g in range(m.ngeom)]
    fingers = ("panda_link0", "panda_leftfinger", "panda_rightfinger")
    arm = np.array([(b.startswith("panda_") and b not in fingers) or b == "camera_link" for b in body_names])
    workcell = np.array([n == "table" or n.startswith("crate/") or n.startswith("tray/") for n in names])
    return arm, workcell


def strongest_robot_contacts(world, robot_geoms: np.ndarray, tcp_site: int, most: int = 3) -> str:
    """The `most` contacts with the largest normal force on the robot this step, strongest
    first, or "": 'robot body / other geom N N, up U N, at H mm' (U: the force's upward part
    on the robot; H: the contact's height over the TCP), which tells a finger landing on a
    fruit (up, below the TCP) from a squeeze above a fruit's widest section."""
    m, d = world.model, world.data
    found, local = [], np.zeros(6)
    tcp_z = float(d.site_xpos[tcp_site][2])
    for i in range(d.ncon):
        a, b = (int(v) for v in d.contact.geom[i])
        if robot_geoms[a] == robot_geoms[b]:
            continue  # robot on robot (the fingers on each other) or nothing of the robot
        mujoco.mj_contactForce(m, d, i, local)
        c = d.contact[i]
        # The force on the contact's second geom, in the world (the frame's normal points
        # from the first geom to the second; its rows are the frame's axes).
        force = c.frame.reshape(3, 3).T @ local[:3]
        on_robot = -force if robot_geoms[a] else force
        if not robot_geoms[a]:
            a, b = b, a
        other = m.geom(b).name or m.body(int(m.geom_bodyid[b])).name
        text = (
            f"{m.body(int(m.geom_bodyid[a])).name} / {other} {local[0]:.0f} N, "
            f"up {on_robot[2]:+.0f} N, at {1000 * (c.pos[2] - tcp_z):+.0f} mm"
        )
        found.append((float(local[0]), text))
    found.sort(key=lambda f: -f[0])
    return "; ".join(text for _, text in found[:most])


def arm_workcell_contact(world, arm_geoms: np.ndarray, workcell_geoms: np.ndarray) -> str:
    """'arm geom / workcell geom' of a contact between them this step, or ""."""
    d = world.data
    n = d.ncon
    if n == 0:
        return ""
    g = d.contact.geom[:n]
    hit = (arm_geoms[g[:, 0]] & workcell_geoms[g[:, 1]]) | (arm_geoms[g[:, 1]] & workcell_geoms[g[:, 0]])
    if not hit.any():
        return ""
    a, b = (int(v) for v in g[int(np.argmax(hit))])
    if not arm_geoms[a]:
        a, b = b, a
    m = world.model
    return f"{m.geom(a).name or m.body(int(m.geom_bodyid[a])).name} / {m.geom(b).name}"


def held_fruit(world) -> list[int]:
    """Fruit touching both finger pads."""
    w = world
    touching: dict[int, set] = {}
    left = mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, "panda_leftfinger")
    right = mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, "panda_rightfinger")
    for k in range(w.data.ncon):
        c = w.data.contact[k]
        for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
            fid = w._geom_to_fruit[a]
            body = w.model.geom_bodyid[b]
            if fid >= 0 and body in (left, right):
                touching.setdefault(int(fid), set()).add(int(body))
    return [fid for fid, bodies in touching.items() if len(bodies) == 2]
