"""The picking loop's settings (fruitpack.yaml `loop`) and the poses it derives from a grasp
and a tray cell; ROS-free, shared by the loop node and the tests."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from fruitpack.config import grip_for, load_config
from fruitpack.loop.cycle import LoopRules
from fruitpack.loop.slip import SlipRule
from fruitpack.loop.steps import DEFAULT_LIMITS, State, StepLimits
from fruitpack.robot.params import load_gripper_params
from fruitpack.robot.transforms import rotation_angle_between
from fruitpack.workcell import load_workcell, tray


@dataclass
class LoopSettings:
    fruit: str
    views: list[str]
    grid_view: str
    final_view: str
    rules: LoopRules  # what the loop core decides by
    held_min_width: float
    max_approach_error: float
    release_gap: float  # m: the held fruit's lowest point above the cell's plate when let go
    release_fingertip_clearance: float  # m: the fingertips above the tray's rims when let go
    release_opening: float
    open_speed: float
    sensor_timeout: float
    call_timeout: float
    grip_force: float
    grip_speed: float
    view_position_tolerance: float  # m
    view_angle_tolerance: float  # deg
    recovery_view: str = ""  # where the arm goes when no view is reachable from where it is ("": none)
    next_best_view: bool = True  # the next_best_view service is asked (rules.max_nbv_views is 0 without)
    fuse_views: bool = False  # from a cycle's second view on, grasps come from its views merged (cloud_fusion)
    stop_force: float = 0.0  # N: the grasp approach and the descent into a cell stop on contact (0: unguarded)
    carried_acceleration: float = 0.0  # m/s^2: a retimed dispose's TCP bound (held_acceleration_limit; 0: none)
    step_mode: bool = False  # every motion waits for the operator's go, at the step velocity scaling
    contact_back_off: float = 0.0  # m: an approach stopped on contact backs off this far before closing
    limits: dict[State, StepLimits] = field(default_factory=dict)
    velocity_scaling: float = 1.0  # (0, 1]: the operator's stretch of every trajectory in time
    wait_poll_s: float = 2.0  # s (robot clock) between the looks of a wait for a new tray or a refill
    slip: SlipRule | None = None  # a dispose watched for the held fruit slipping (None: not watched)
    best_side_max_tilt_deg: float = 0.0  # grading: the hand turned at most this about the fingers' axis at release
    # of the workcell and the gripper, for the release height
    rim_height: float = 0.0  # m, the tray's rims over its plate
    fingertip_below_tcp: float = 0.0  # m
    max_opening: float = 0.08  # m

    def release_height(self, held_width: float) -> float:
        """TCP height above the cell's plate where the fingers let go: the fruit placed, as a
        packer would, with its lowest point release_gap above the plate (a top-down grip holds
        a fruit about its middle, so that point is half the grip's width below the TCP), but
        never so low that the fingertips meet the rims (they open sideways over them)."""
        width = held_width if np.isfinite(held_width) and held_width > 0 else self.max_opening
        return max(
            width / 2 + self.release_gap, self.rim_height + self.fingertip_below_tcp + self.release_fingertip_clearance
        )

    def at_view(self, T_camera: np.ndarray, T_view: np.ndarray) -> bool:
        """The camera is close enough to a view to take it from where it is."""
        metres, degrees = pose_offset(T_camera, T_view)
        return metres < self.view_position_tolerance and degrees < self.view_angle_tolerance

    @staticmethod
    def from_config(overrides: Mapping | None = None) -> LoopSettings:
        """from_mapping of fruitpack.yaml and workcell.yaml as the files say (the CLI's edge)."""
        return LoopSettings.from_mapping(load_config(), load_workcell(), overrides)

    @staticmethod
    def from_mapping(config: Mapping, workcell: Mapping, overrides: Mapping | None = None) -> LoopSettings:
        """fruitpack.yaml's `loop` section (`config`: the whole file's mapping, a node's from the
        parameter server), with `overrides` (e.g. a node's private parameters: loop keys,
        `initial_view`, `velocity_scaling`) on top. The views
        are perception.initial_view (or an `initial_view` override), then loop.views; the grip
        comes from grasping.grip for the fruit kind."""
        cfg = dict(config["loop"])
        cfg.update({k: v for k, v in (overrides or {}).items() if v is not None})
        initial = cfg.get("initial_view") or config["perception"]["initial_view"]
        views = [initial] + [v for v in cfg["views"] if v != initial]
        known = workcell["views"]
        extra = [cfg.get(k) for k in ("final_view", "recovery_view") if cfg.get(k)]
        for v in views + [cfg["grid_view"]] + extra:
            if v not in known:
                raise ValueError(f"loop view '{v}' is not in workcell.yaml's views ({', '.join(known)})")
        limits = dict(DEFAULT_LIMITS)
        for name, lim in (cfg.get("limits") or {}).items():
            try:
                state = State(name)
            except ValueError:
                raise ValueError(f"loop.limits: unknown state '{name}'") from None
            limits[state] = StepLimits(
                float(lim.get("timeout_s", limits[state].timeout_s)), int(lim.get("retries", limits[state].retries))
            )
        force, speed = grip_for(cfg["fruit"], config)
        # motion.velocity_scaling, or a `velocity_scaling` override (the node's private parameter)
        velocity_scaling = float(cfg.get("velocity_scaling", config["motion"]["velocity_scaling"]))
        if not 0.0 < velocity_scaling <= 1.0:
            raise ValueError(f"velocity_scaling must be in (0, 1], not {velocity_scaling:g}")
        step_mode = bool(cfg.get("step_mode", False))
        if step_mode:  # a first pick: slow as well as confirmed
            step_scaling = float(cfg.get("step_velocity_scaling", velocity_scaling))
            if not 0.0 < step_scaling <= 1.0:
                raise ValueError(f"step_velocity_scaling must be in (0, 1], not {step_scaling:g}")
            velocity_scaling = min(velocity_scaling, step_scaling)
        g = load_gripper_params()
        return LoopSettings(
            fruit=cfg["fruit"],
            views=views,
            grid_view=cfg["grid_view"],
            final_view=cfg.get("final_view") or "",
            recovery_view=cfg.get("recovery_view") or "",
            rules=LoopRules(
                max_placed=int(cfg["max_placed"]),
                max_candidates=int(cfg["max_candidates"]),
                min_grasp_score=float(cfg["min_grasp_score"]),
                max_nbv_views=int(cfg["max_nbv_views"]) if bool(cfg["next_best_view"]) else 0,
                max_consecutive_failures=int(cfg["max_consecutive_failures"]),
                max_nudges=int(cfg["max_nudges"]),
                approach_retries=int(cfg["approach_retries"]),
                continuous=bool(cfg["continuous"]),
                check_full_tray=bool(cfg["check_full_tray"]),
                grading=bool(cfg["grading"]),
            ),
            wait_poll_s=float(cfg["wait_poll_s"]),
            slip=SlipRule(
                float(cfg["slip_width_drop"]),
                float(cfg["slip_load_share"]),
                float(cfg["slip_min_load"]),
                float(cfg["slip_hold_s"]),
            )
            if bool(cfg["slip_watch"])
            else None,
            held_min_width=float(cfg["held_min_width"]),
            max_approach_error=float(cfg["max_approach_error"]),
            release_gap=float(cfg["release_gap"]),
            release_fingertip_clearance=float(cfg["release_fingertip_clearance"]),
            best_side_max_tilt_deg=float(cfg["best_side_max_tilt_deg"]),
            release_opening=float(cfg["release_opening"]),
            open_speed=float(cfg["open_speed"]),
            sensor_timeout=float(cfg["sensor_timeout"]),
            call_timeout=float(cfg["call_timeout"]),
            grip_force=force,
            grip_speed=speed,
            next_best_view=bool(cfg["next_best_view"]),
            fuse_views=bool(cfg["fuse_views"]),
            stop_force=float(cfg["stop_force"]),
            carried_acceleration=held_acceleration_limit(cfg["fruit"], force),
            step_mode=step_mode,
            contact_back_off=float(cfg["contact_back_off"]),
            view_position_tolerance=float(cfg["view_position_tolerance"]),
            view_angle_tolerance=float(cfg["view_angle_tolerance"]),
            limits=limits,
            velocity_scaling=velocity_scaling,
            rim_height=tray(workcell).rim_height,
            fingertip_below_tcp=g.fingertip_below_tcp,
            max_opening=g.max_opening,
        )


G = 9.81  # m/s^2


def held_acceleration_limit(kind: str, grip_force: float, catalogue: Mapping | None = None) -> float:
    """The TCP acceleration (m/s^2) under which a fruit held by two pads at grip_force cannot
    slip, from the kind's nominal pad friction (the middle of fruit.yaml's range, what the
    nominal world uses) and its heaviest fruit: the pads hold up to 2 mu F, the fruit needs
    m |a - g| <= m (|a| + g) of it, so |a| <= 2 mu F / m - g. A grip that cannot hold the
    fruit at rest is a configuration error (ValueError)."""
    from fruitpack.workcell import load_fruit_catalogue

    cat = (catalogue or load_fruit_catalogue())[kind]
    mu = float(np.mean(cat["pad_friction"]))
    mass = float(max(cat["mass"]))
    limit = 2.0 * mu * grip_force / mass - G
    if limit <= 0.0:
        raise ValueError(
            f"grasping.grip.{kind}.force {grip_force:g} N cannot hold a {mass * 1000:.0f} g {kind} at pad friction "
            f"{mu:.2f} (it needs more than {mass * G / (2 * mu):.1f} N)"
        )
    return limit


def pose_offset(T_a: np.ndarray, T_b: np.ndarray):
    """(m, deg): the distance between two poses' origins and the angle between their rotations."""
    T_a, T_b = np.asarray(T_a, float), np.asarray(T_b, float)
    return (
        float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])),
        float(np.degrees(rotation_angle_between(T_a[:3, :3], T_b[:3, :3]))),
    )


def release_pose(
    cell_centre_world, grasp_world: np.ndarray, height: float, cell_x_world: np.ndarray | None = None
) -> np.ndarray:
    """Pose of panda_hand_tcp where the fruit is let go over a cell: straight down, `height`
    above the cell's centre, the fingers closing along the grasp's closing axis turned
    horizontal (so the wrist turns as little as possible between grasp and release). With the
    cell's x axis (the tray's rows, as the grid detector measures them) the closing axis is
    snapped to the cell diagonal nearest it: lowered into a cell, fingers closing along a row
    or a column would reach over the neighbouring cells and press on the fruit placed there
    (the fingers' outer faces are 54 mm out for a 72 mm apple, a neighbour's side 49 mm)."""
    y = np.asarray(grasp_world, float)[:3, 1].copy()
    y[2] = 0.0
    if np.linalg.norm(y) < 1e-6:  # closing straight up or down: any horizontal axis
        y = np.array([1.0, 0.0, 0.0])
    y /= np.linalg.norm(y)
    if cell_x_world is not None:
        x = np.asarray(cell_x_world, float)[:3].copy()
        x[2] = 0.0
        x /= np.linalg.norm(x)
        diagonals = [
            np.array([np.cos(a) * x[0] - np.sin(a) * x[1], np.sin(a) * x[0] + np.cos(a) * x[1], 0.0])
            for a in np.radians([45.0, 135.0, -45.0, -135.0])
        ]
        y = max(diagonals, key=lambda d: float(d @ y))
    z = np.array([0.0, 0.0, -1.0])
    T = np.eye(4)
    T[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    T[:3, 3] = np.asarray(cell_centre_world, float)[:3] + [0.0, 0.0, height]
    return T


def best_side_tilt(up_hand, max_tilt: float) -> float:
    """The turn (rad, about the hand's y: the axis through both fingertips, so the fingers stay
    where they are over the cell) of a straight-down release that brings the held fruit's side
    `up_hand` (hand frame) nearest the sky, at most max_tilt either way. Straight down, the sky
    is the hand's -z; turned by phi about y it is Ry(phi)^T (0, 0, -1) = (sin phi, 0, -cos phi)
    in the hand's frame, nearest up_hand at phi = atan2(x, -z)."""
    b = np.asarray(up_hand, float)
    if not np.all(np.isfinite(b)) or np.hypot(b[0], b[2]) < 1e-9 or max_tilt <= 0.0:
        return 0.0
    return float(np.clip(np.arctan2(b[0], -b[2]), -max_tilt, max_tilt))


def tilted_about_fingers(T: np.ndarray, phi: float) -> np.ndarray:
    """A TCP pose turned by phi about its own y axis (its position kept)."""
    c, s = np.cos(phi), np.sin(phi)
    out = np.asarray(T, float).copy()
    out[:3, :3] = out[:3, :3] @ np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return out


RELEASE_YAW_ALTERNATIVES_DEG = (180.0, 90.0, -90.0)


def release_poses(
    cell_centre_world, grasp_world: np.ndarray, height: float, cell_x_world: np.ndarray | None = None
) -> list:
    """`release_pose` first, then the same pose with the hand turned about the vertical by
    RELEASE_YAW_ALTERNATIVES_DEG (from one cell diagonal to the others, with the cell's axis):
    a round fruit over a round cell can be let go at any yaw, and a cell whose descent the wrist
    cannot keep straight at the first yaw (near a joint limit) may be reached at another."""
    first = release_pose(cell_centre_world, grasp_world, height, cell_x_world)
    out = [first]
    for deg in RELEASE_YAW_ALTERNATIVES_DEG:
        c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
        T = first.copy()
        T[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ first[:3, :3]
        out.append(T)
    return out


def is_held(width: float, held_min_width: float, opening: float) -> bool:
    """The fingers stopped on something: at least `held_min_width` apart (closed on nothing
    they meet) and short of the opening they closed from."""
    return bool(np.isfinite(width) and held_min_width <= width < opening - 0.002)
