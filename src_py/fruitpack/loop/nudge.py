"""Nudges: a fruit against a crate wall or in a corner, on which no view gives a grasp (the hand
is too wide to reach round it below the rim, thesis 5.1, figure 5.1), is rolled away from the
wall by the closed fingers: they come down just over its top on the wall side and move towards
the crate's middle, sinking a little as they go, and the fruit rolls out under them. ROS-free: the loop's cell
turns one observation's cloud and segmentation into candidates, best first, and plans them.

Through sim.launch, two apples in two corners of the crate (tests/test_nudge_through_ros.py)
came out of their corners after one or two nudges each and were placed; with the free hand alone, fruit
against one wall rolled 28-30 mm out of a 60 mm push. A diagonal push does not always free a corner
fruit: with two apples in the x-min corners (seed 3), four diagonal pushes each stopped short on one
of them (0.05 rad of joint error at the end) and it was left; pushed straight away from the x-min
wall after the first failed, both were placed. Hence a fruit still where a nudge left it is pushed
another way.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from fruitpack.robot.ik import top_down_grasp_pose
from fruitpack.workcell import Crate

log = logging.getLogger("fruitpack.loop")


@dataclass(frozen=True)
class NudgeSettings:
    wall_gap: float = 0.015  # m: a fruit whose points come this close to an inner wall lies against it
    offset: float = 0.010  # m from the fruit's centre towards the wall(s), where the fingers come down
    # The fingertips come down to `clearance` above the fruit's top under them and sink `press`
    # below it along the push: the contact builds while the fruit can roll away. Pressed
    # straight down first, a fruit on the crate floor cannot give, and the force trips the
    # Panda's collision reflex (20 N at the hand, franka_control's default). With 1 mm at the
    # push's end (on the noisy cloud's top) three nudges passed over a corner apple untouched;
    # 3 mm moves it, and may still trip the reflex late in the push (the loop then looks again).
    clearance: float = 0.001  # m
    press: float = 0.003  # m, at the push's end
    distance: float = 0.06  # m along the push
    keep_from_walls: float = 0.03  # m: the push ends with the fingers at least this far from every wall
    footprint_radius: float = 0.015  # m: the fruit's top under the fingers is its highest point this close
    top_percentile: float = 90.0  # of those points' heights: the top
    min_points: int = 30  # a segment with fewer cloud points in the crate is not nudged
    same_fruit: float = 0.02  # m: a fruit centred this close to an earlier nudge's is the one it left there


@dataclass
class Nudge:
    target: int  # instance id in the segmentation
    start: np.ndarray  # 4x4 panda_hand_tcp pose where the fingers press on the fruit
    end: np.ndarray  # 4x4, the end of the push
    walls: int  # walls the fruit lies against (2: a corner)
    gap_mm: float  # its points' least distance to those walls
    centre: np.ndarray  # (2,) the fruit's centre seen from above, world x, y
    tries: int  # earlier nudges of the cycle that left this fruit where it lies

    def turned(self) -> Nudge:
        """The same push with the hand turned half a turn about its approach (the closed fingers
        are symmetric; the wrist may reach one of the two)."""
        flip = np.diag([-1.0, -1.0, 1.0, 1.0])
        return replace(self, start=self.start @ flip, end=self.end @ flip)


def push_pose(position, direction_xy) -> np.ndarray:
    """panda_hand_tcp pointing straight down, the closing axis (y) along the push."""
    return top_down_grasp_pose(position, closing_axis=(direction_xy[0], direction_xy[1], 0.0))


def nudges(
    points_world: np.ndarray,
    labels: np.ndarray,
    crate: Crate,
    fingertip_below_tcp: float,
    settings: NudgeSettings = NudgeSettings(),
    earlier: Sequence[Nudge] = (),
) -> list[Nudge]:
    """The nudges of the segmented fruit that lie against a wall: fruit no earlier nudge of the
    cycle left in place first, then corners, then the closest to a wall. points_world (N, 3) and
    labels (N,) instance ids (0: background), one observation's cloud and segmentation;
    fingertip_below_tcp: how far the closed fingertips reach below panda_hand_tcp; earlier: the
    nudges this cycle made. A fruit still where a nudge left it is pushed another way: out of a
    corner diagonally first, then away from one wall (the one with more room ahead first), then
    the other; off a single wall twice (a push rolled such fruit about half its length)."""
    points_world = np.asarray(points_world, float).reshape(-1, 3)
    labels = np.asarray(labels).reshape(-1)
    if len(points_world) != len(labels):
        raise ValueError(f"{len(points_world)} points but {len(labels)} labels")
    lo, hi = crate.inner_bounds()
    inside = np.all((points_world[:, :2] >= lo[:2]) & (points_world[:, :2] <= hi[:2]), axis=1)
    out = []
    for target in np.unique(labels[inside & (labels > 0)]):
        pts = points_world[inside & (labels == target)]
        if len(pts) < settings.min_points:
            continue
        gaps = np.array(
            [pts[:, 0].min() - lo[0], hi[0] - pts[:, 0].max(), pts[:, 1].min() - lo[1], hi[1] - pts[:, 1].max()]
        )
        against = gaps < settings.wall_gap
        centre = 0.5 * (pts[:, :2].min(axis=0) + pts[:, :2].max(axis=0))
        ways = _push_directions(against, centre, lo, hi)
        tries = sum(1 for n in earlier if np.linalg.norm(n.centre - centre) < settings.same_fruit)
        if tries >= len(ways):
            continue  # against no wall, wedged between opposite ones, or every way tried
        u = ways[tries]
        touch = centre - settings.offset * u
        near = np.linalg.norm(pts[:, :2] - touch, axis=1) < settings.footprint_radius
        # The top under the fingers: a high percentile, not the maximum, which sits on the depth
        # noise's upper tail (2.5 mm at 0.5 m: the fingers passed over the fruit).
        top = float(np.percentile(pts[near, 2] if near.sum() >= 5 else pts[:, 2], settings.top_percentile))
        z_start = top + settings.clearance + fingertip_below_tcp
        z_end = top - settings.press + fingertip_below_tcp
        end = touch + _reach(touch, u, settings.distance, lo, hi, settings.keep_from_walls) * u
        out.append(
            Nudge(
                int(target),
                push_pose([*touch, z_start], u),
                push_pose([*end, z_end], u),
                int(against.sum()),
                float(gaps[against].min() * 1000.0),
                centre,
                tries,
            )
        )
    out.sort(key=lambda n: (n.tries, -n.walls, n.gap_mm))
    return out


def nudges_in_view(
    points_camera: np.ndarray,
    instances: np.ndarray,
    K: np.ndarray,
    T_world_camera: np.ndarray,
    crate: Crate,
    fingertip_below_tcp: float,
    settings: NudgeSettings = NudgeSettings(),
    earlier: Sequence[Nudge] = (),
) -> list[Nudge]:
    """nudges() of a camera-frame cloud and the instance image of the same camera (K)."""
    from fruitpack.grasping.detection import pixel_values

    points_camera = np.asarray(points_camera, float).reshape(-1, 3)
    labels = pixel_values(points_camera, np.asarray(instances), np.asarray(K, float))
    T = np.asarray(T_world_camera, float)
    return nudges(points_camera @ T[:3, :3].T + T[:3, 3], labels, crate, fingertip_below_tcp, settings, earlier)


_INWARD = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])  # from the walls xmin, xmax, ymin, ymax


NUDGES_PLANNED = 3  # fruit against a wall a nudge is planned for, best first, each at two wrist turns


def first_feasible_nudge(candidates: Sequence[Nudge], plan):
    """(nudge, plan) of the first of the best NUDGES_PLANNED candidates that plan(nudge) (a
    fruitpack.loop.io.Planned) finds feasible, each tried as it is and turned; None if none."""
    reasons = []
    for nudge in candidates[:NUDGES_PLANNED]:
        for pose in (nudge, nudge.turned()):
            res = plan(pose)
            if res.feasible:
                push = pose.end[:3, 3] - pose.start[:3, 3]
                length = float(np.linalg.norm(push))
                log.info(
                    "nudging fruit %d at (%.3f, %.3f) (%d wall%s, %.0f mm from it, try %d) %.0f mm towards "
                    "(%.2f, %.2f)",
                    nudge.target,
                    *nudge.centre,
                    nudge.walls,
                    "s" if nudge.walls > 1 else "",
                    nudge.gap_mm,
                    nudge.tries + 1,
                    1000.0 * length,
                    *(push[:2] / max(length, 1e-9)),
                )
                return pose, res
            reasons.append(res.reason)
    if candidates:
        log.info("%d fruit against a wall, no nudge feasible (%s)", len(candidates), "; ".join(reasons[:2]))
    return None


def _push_directions(against, centre, lo, hi) -> list[np.ndarray]:
    """The ways to push a fruit against the walls `against` (xmin, xmax, ymin, ymax), in the
    order they are tried."""
    if not against.any():
        return []
    u = _INWARD[against].sum(axis=0)
    if np.linalg.norm(u) < 1e-9:  # against opposite walls: wedged, nowhere to roll
        return []
    u = u / np.linalg.norm(u)
    if against.sum() == 1:
        return [u, u]
    if against.sum() > 2:  # in a narrow gap against three walls: only out of its open side
        return [u]

    def room(w):  # to the far wall along this wall's inward normal
        k = 0 if w[0] != 0.0 else 1
        return hi[k] - centre[k] if w[k] > 0 else centre[k] - lo[k]

    return [u] + sorted(_INWARD[against], key=room, reverse=True)


def _reach(start, u, distance, lo, hi, keep) -> float:
    """How far from start along u (at most distance) the push stays `keep` inside the walls."""
    s = distance
    for k in range(2):
        if u[k] > 1e-9:
            s = min(s, (hi[k] - keep - start[k]) / u[k])
        elif u[k] < -1e-9:
            s = min(s, (lo[k] + keep - start[k]) / u[k])
    return max(s, 0.0)
