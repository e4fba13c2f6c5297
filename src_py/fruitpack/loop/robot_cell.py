"""The picking loop's cell on a robot (real or simulated) through a `CellIO`: the policy between
the loop's steps and the robot's calls, ROS-free. It decides how a motion is guarded and checked
(reflexes, contact stops, the approach's error, the back-off from a contact, a dispose planned
again from where an outage stopped it), which views the arm must move for, how the grid maps to
cells, which release yaws and nudges are tried, and when the fingers hold a fruit."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fruitpack.loop import io
from fruitpack.loop.arm import TCP_FRAME, recover_from_reflex, settled_pose
from fruitpack.loop.carry import after_slip, carry_watch
from fruitpack.loop.cell import Grasp, PickingCell
from fruitpack.loop.cell_grading import CellGrading
from fruitpack.loop.cell_plan import CellPlan
from fruitpack.loop.cell_sensing import CellSensing
from fruitpack.loop.errors import DependencyDown, ReflexStop, SlipInCarry, StepFailed
from fruitpack.loop.nudge import first_feasible_nudge, nudges_in_view
from fruitpack.loop.settings import (
    RELEASE_YAW_ALTERNATIVES_DEG,
    LoopSettings,
    best_side_tilt,
    is_held,
    pose_offset,
    release_poses,
    tilted_about_fingers,
)
from fruitpack.motion import back_off_plan

log = logging.getLogger("fruitpack.loop")


@dataclass
class CellGeometry:
    """What the cell's policy needs of the workcell and the gripper (built from the YAMLs at the edge)."""

    view_poses: dict[str, np.ndarray]  # camera pose in world of every named view
    tray: object  # fruitpack.workcell.Tray
    crate: object  # fruitpack.workcell.Crate
    max_opening: float  # m, the planner's bound on a request's gripper_opening
    fingertip_below_tcp: float  # m
    camera_frame: str = "camera_color_optical_frame"
    # Grading (loop.grading; workcell.yaml inspection and reject_bin): where the held fruit's
    # centre is shown to the inspection cameras, and the reject bin's inside (lo, hi corners).
    hold_point: np.ndarray | None = None
    reject_bin: tuple[np.ndarray, np.ndarray] | None = None


class RobotCell(CellSensing, CellGrading, PickingCell):
    def __init__(self, io_: io.CellIO, settings: LoopSettings, geometry: CellGeometry, kinematics):
        self.io, self.s, self.g, self.kinematics = io_, settings, geometry, kinematics
        self.views = settings.views
        self.recovery_view = settings.recovery_view or None
        self.timeout = settings.call_timeout
        self.motion_end = 0.0  # robot clock: frames stamped later show the arm at rest after the last motion
        self.grid = None  # [(cell id, T_world_cell)] of the free cells, from the grid view
        self.all_cells: dict[int, np.ndarray] = {}  # cell id -> T_world_cell, every fruit cell of the grid
        self.filled = set()  # cells occupied when the grid was seen, or filled since
        self.grasp_world = None
        self.carry_start = None  # where the next carry starts when not at the grasp (the station)
        self.grasp_view = None  # (observation, segmentation, target) the last grasps came from
        self.release_world = None
        self.opening = settings.release_opening
        self.approach_error_mm = 0.0
        self.release_tilt_deg = 0.0  # the last dispose's turn about the fingers' axis (best side up)
        self.contact_stops: list[str] = []  # guarded motions ended by contact since take_contact_stops
        self.planner_calls = self.planner_feasible = 0
        self.nbv_poses: dict[str, np.ndarray] = {}  # views next_best_view chose -> camera pose in world
        self.dispose_cut_short = False
        self.crate_yaw_deg = 0.0  # the crate's yaw in force (workcell.yaml's 0 until it is measured)
        self._fuse_first = True  # the next view starts the look's fused cloud

    # ------------------------------------------------------------ poses
    def settled_pose(self, frame: str) -> np.ndarray:
        return settled_pose(self.io, frame)

    # ------------------------------------------------------------ reflexes
    def _fail_on_reflex(self, count: int, what: str):
        """A reflex since the watch stood at `count` fails the step, after recovery."""
        if self.io.reflex.since(count):
            reason = self.io.reflex.reason(what)
            recover_from_reflex(self.io, self.timeout)
            raise ReflexStop(reason + "; recovered")

    # ------------------------------------------------------------ motion
    def plan(self, kind: str, targets: Sequence[np.ndarray], opening: float = 0.0) -> io.Planned:
        # a carried fruit bounds a dispose's acceleration (LoopSettings.carried_acceleration)
        carried = self.s.carried_acceleration if kind == io.DISPOSE else 0.0
        res = self.io.plan(kind, targets, opening, carried)
        if res.feasible:
            self.io.show_plan(res)
        return res

    def _deadline(self, duration: float) -> float:
        """A motion's wait on the robot's clock: the call timeout plus 4 x its scaled duration
        (a loaded machine slows the simulation, and a dispose must not be cut short for it)."""
        return self.timeout + 4.0 * duration / self.io.velocity_scaling

    def go_to_view(self, view: str):
        target = self.nbv_poses.get(view)
        target = self.g.view_poses[view] if target is None else target
        try:  # already there (the return trajectory ends at the first view): no motion
            now = self.settled_pose(self.g.camera_frame)
            if self.s.at_view(now, target):
                return
            metres, degrees = pose_offset(now, target)
            log.info("camera %.1f mm and %.2f deg from view %s: moving there", 1000.0 * metres, degrees, view)
        except LookupError:
            pass
        res = self.plan(io.VIEWPOINT, [target])
        if not res.feasible:
            raise StepFailed(f"view {view} not reachable: {res.reason}")
        self.execute(CellPlan("view", res))

    def execute(self, plan: CellPlan):
        if plan.kind == "dispose" and self.dispose_cut_short:
            # the same dispose again after an outage that stopped it: from where the arm is now
            return self._dispose_from_here("a dispose stopped by an outage")
        try:
            self._execute(plan)
        except (DependencyDown, ReflexStop, SlipInCarry):
            # DependencyDown: nothing was commanded, the same plan runs once the dependency is back;
            # ReflexStop: the attempt has failed (SPEC: reason reflex), the loop opens and returns;
            # SlipInCarry: the fruit was let go of (or carried back) already, nothing to plan again
            raise
        except StepFailed as err:
            # A dispose cut short (e.g. stale joint states) with the fruit still in the hand:
            # plan again from where the arm stopped (lift along the hand's current approach,
            # then over the cell) rather than opening the fingers over the table.
            if plan.kind != "dispose" or not self.still_held():
                raise
            self._dispose_from_here(err)

    def _dispose_from_here(self, why):
        """Waits for whatever stopped the dispose first: while it is down, DependencyDown
        leaves dispose_cut_short set, and the step's next try plans from here again."""
        self.dispose_cut_short = True
        self.io.require()
        self.dispose_cut_short = False
        log.warning("%s; dispose planned again from here", why)
        tcp = self.settled_pose(TCP_FRAME)
        res = self.plan(io.DISPOSE, [tcp, self.release_world], opening=self.carry_opening())
        if not res.feasible:
            raise StepFailed(f"{why}; the dispose from there is infeasible: {res.reason}")
        self._execute(CellPlan("dispose", res))

    def _execute(self, plan: CellPlan):
        reflex = self.io.reflex
        self._fail_on_reflex(reflex.count, f"step before the {plan.kind} trajectory")
        reflexes = reflex.count
        if plan.opening is not None:  # open to the grasp's width before the approach (closed for a nudge)
            ok, error = self.io.move_fingers(plan.opening, self.s.open_speed)
            width = self.io.finger_width()
            closed_enough = plan.kind == "nudge" and width is not None and width < 0.005
            if not ok and not closed_enough:
                raise StepFailed(f"gripper did not move to {plan.opening:.3f} m: {error}")
        guarded = plan.kind in ("grasp", "dispose") and self.s.stop_force > 0
        watch = carry_watch(self.io, self.s, self.grasp_world, self.release_world) if plan.kind == "dispose" else None
        started = self.io.now()
        res = self.io.run(
            plan.planned,
            self._deadline(plan.planned.duration),
            stop_force=self.s.stop_force if guarded else 0.0,
            stop_from_knot=plan.planned.descent_knot if guarded else 0,
            watch=watch,
        )
        log.info(
            "%s trajectory of %.2f s took %.2f s (joint error at the end %s rad)",
            plan.kind,
            plan.planned.duration / self.io.velocity_scaling,
            self.io.now() - started,
            f"{res.final_error:.4f}" if res is not None else "unknown",
        )
        self.motion_end = self.io.now()
        contact = res is not None and res.contact
        if contact:  # counted before a reflex that may follow the stop ends the step
            self.contact_stops.append(plan.kind)
        self._fail_on_reflex(reflexes, f"{plan.kind} trajectory")
        if res is not None and res.watched:
            after_slip(self, res.watched)
        if res is not None and not res.success and "e-stop is set" in res.reason:
            raise DependencyDown(f"/fruitpack/estop is down (e-stop is set): {plan.kind} trajectory refused")
        if contact:
            log.info("%s trajectory stopped on contact (%.1f N)", plan.kind, res.contact_force)
        elif res is None or not res.success:
            raise StepFailed(f"{plan.kind} trajectory not executed: {res.reason if res else 'no result'}")
        if plan.kind == "dispose" and contact:
            # The held fruit met the cell (or a fruit in it) on the way down: it is let go here, and
            # the return retreats from here (not from the release it did not reach).
            try:
                self.release_world = self.settled_pose(TCP_FRAME)
            except LookupError:
                pass
        if plan.kind == "grasp":
            self._at_grasp(plan, res, contact)

    def _at_grasp(self, plan: CellPlan, res: io.Motion, contact: bool):
        """An approach that ended further from the grasp than max_approach_error was blocked:
        the fingers stay open. One stopped on contact backs off before they close."""
        T = None
        try:
            T = self.settled_pose(TCP_FRAME)
            self.approach_error_mm = 1000.0 * float(np.linalg.norm(T[:3, 3] - self.grasp_world[:3, 3]))
        except LookupError:
            self.approach_error_mm = float("nan")
        log.info(
            "at the grasp, TCP %.1f mm from the grasp pose (joint error %.4f rad)",
            self.approach_error_mm,
            res.final_error,
        )
        if self.approach_error_mm > 1000.0 * self.s.max_approach_error:  # NaN (no TF) passes
            how = f"by contact ({res.contact_force:.1f} N) " if contact else ""
            raise StepFailed(
                f"approach blocked {how}{self.approach_error_mm:.0f} mm from the grasp "
                f"(joint error {res.final_error:.3f} rad): the gripper stays open"
            )
        if contact and self.s.contact_back_off > 0:
            self._back_off(plan, res)
            try:
                T = self.settled_pose(TCP_FRAME)
            except LookupError:
                pass
        if T is not None:
            self.grasp_world = T  # the dispose lifts from where the hand closed

    def _back_off(self, plan: CellPlan, stopped: io.Motion):
        """Back along the approach's own path by contact_back_off from where contact stopped it."""
        back = back_off_plan(plan.planned.states, stopped.stopped_knot, self.s.contact_back_off, self.kinematics)
        if len(back) < 2:
            return
        dt = plan.planned.dt
        reflexes = self.io.reflex.count
        try:
            res = self.io.run_states(back, dt, self._deadline(dt * (len(back) - 1)))
        except DependencyDown as e:
            # The grasp step is not run again after an outage: the approach ends here, short.
            raise StepFailed(f"approach blocked: the back-off from the contact was not run ({e})") from None
        self._fail_on_reflex(reflexes, "back-off from the contact")
        if res is None or not res.success:
            raise StepFailed(f"back-off from the contact not executed: {res.reason if res else 'no result'}")

    def plan_grasp(self, grasp: Grasp):
        T, width = grasp.payload
        res = self.plan(io.GRASP, [T], opening=width)  # the approach runs at this opening
        self.planner_calls += 1
        self.last_grasp_reached = res.reached  # the planner's own threshold (dynamic_reconfigure may change it)
        if not res.feasible:
            log.info("grasp infeasible (%s)", res.reason)
            return None
        self.planner_feasible += 1
        self.grasp_world, self.opening, self.carry_start = T, width, None
        self.io.show_grasp(T)
        return CellPlan("grasp", res, opening=width)

    def plan_nudge(self, obs: io.Observation, seg: io.Segmentation, earlier):
        g = self.g
        candidates = nudges_in_view(
            obs.points,
            seg.instances,
            obs.K,
            obs.T_world_camera,
            g.crate,
            g.fingertip_below_tcp,
            earlier=[p.nudge for p in earlier],
        )
        found = first_feasible_nudge(candidates, lambda pose: self.plan(io.PUSH, [pose.start, pose.end]))
        return None if found is None else CellPlan("nudge", found[1], opening=0.0, nudge=found[0])

    # ------------------------------------------------------------ fingers
    def close_gripper(self) -> float:
        self.io.grasp_fingers(self.s.grip_force, self.s.grip_speed, self.s.release_opening)
        self.io.sleep(0.1)  # success or not, the width tells whether a fruit is held
        width = self.io.finger_width()
        if width is None:
            raise StepFailed("no finger width on /franka_gripper/joint_states")
        return width

    def is_held(self, width: float) -> bool:
        return is_held(width, self.s.held_min_width, self.opening)

    def still_held(self) -> bool:
        self.io.sleep(0.1)
        width = self.io.finger_width()
        return width is not None and width >= self.s.held_min_width

    def carry_opening(self) -> float:
        """The fingers' opening while they carry the fruit (the grip's width), for the dispose's
        collision check; 0 (fully open) where no finger width has come."""
        width = self.io.finger_width()
        return 0.0 if width is None else float(np.clip(width, 0.0, self.g.max_opening))

    def plan_dispose(self, cell: int, up=None):
        first_reason = None
        width = self.io.finger_width()
        height = self.s.release_height(width if width is not None else float("nan"))
        T_cell = self.all_cells[cell]
        start = self.carry_from
        releases = release_poses(T_cell[:3, 3], start, height, T_cell[:3, 0])
        phi = 0.0 if up is None else best_side_tilt(up, np.radians(self.s.best_side_max_tilt_deg))
        if phi:  # the best side turned up first; the straight releases if no tilted one plans
            releases = [tilted_about_fingers(T, phi) for T in releases] + releases
        self.release_tilt_deg = 0.0
        for k, release in enumerate(releases):
            res = self.plan(io.DISPOSE, [start, release], opening=self.carry_opening())
            if res.feasible:
                turns = len(RELEASE_YAW_ALTERNATIVES_DEG) + 1
                tilt = phi if phi and k < turns else 0.0
                self.release_tilt_deg = float(np.degrees(tilt))
                if k % turns:
                    log.info(
                        "dispose into cell %d with the hand turned %+.0f deg (%s at the grasp's yaw)",
                        cell,
                        RELEASE_YAW_ALTERNATIVES_DEG[k % turns - 1],
                        first_reason,
                    )
                if phi and not tilt:
                    log.info(
                        "dispose into cell %d straight down: no release tilted %+.0f deg plans", cell, np.degrees(phi)
                    )
                self.release_world = release  # where the return starts (the grasp, while no dispose is planned)
                return CellPlan("dispose", res)
            first_reason = first_reason or res.reason
        raise StepFailed(
            f"dispose into cell {cell} infeasible: {first_reason} (and with the hand turned "
            + ", ".join(f"{d:+.0f}" for d in RELEASE_YAW_ALTERNATIVES_DEG)
            + " deg)"
        )

    def open_gripper(self):
        ok, error = self.io.move_fingers(self.s.release_opening, self.s.open_speed)
        if not ok:
            # Already (nearly) open, a finger resting on a neighbour: open enough to let go.
            width = self.io.finger_width()
            if width is not None and width >= self.s.release_opening - 0.003:
                return
            raise StepFailed(f"gripper did not open: {error}")

    def return_home(self):
        start = self.release_world if self.release_world is not None else self.grasp_world
        self.release_world = self.carry_start = None
        if start is None:
            return
        res = self.plan(io.RETURN, [start, self.g.view_poses[self.views[0]]])
        if not res.feasible:  # the next view's plan starts from wherever the arm is
            log.warning("return infeasible (%s); the next view plans from here", res.reason)
            return
        self.execute(CellPlan("return", res))

    def sim_time(self) -> float:
        return self.io.now()

    def retune(self, settings: LoopSettings) -> None:
        self.s = settings
        self.io.velocity_scaling = settings.velocity_scaling

    def take_contact_stops(self) -> list[str]:
        stops, self.contact_stops = self.contact_stops, []
        return stops
