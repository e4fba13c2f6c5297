"""What a robot cell offers the loop's policy (fruitpack.loop.robot_cell): plan, run, fingers,
hand pose, frames after a stamp, and the perception services, in arrays and plain values. The
ROS side (fruitpack_ros.cell_io) converts messages to these and back; a test fakes them.

Every method returns its result or raises a fruitpack.loop.errors exception: StepFailed for a
call that failed, DependencyDown for something that is not there (the loop waits for it)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from fruitpack.loop.cell import ViewPick

# Plan kinds, as fruitpack_msgs/PlanTrajectory names them.
VIEWPOINT, GRASP, DISPOSE, RETURN, PUSH = "viewpoint", "grasp", "dispose", "return", "push"


@dataclass
class Planned:
    """The planner's answer to a request it accepted."""

    feasible: bool
    reason: str
    reached: bool  # the final error under the planner's threshold (also when refused for a collision)
    states: np.ndarray  # (knots + 1, 7) joint positions
    dt: float  # s between knots
    descent_knot: int = 0  # first knot of a grasp's final approach or a dispose's descent (guarded from)
    msg: object = None  # the cell's own form of the plan, passed back to run()

    @property
    def duration(self) -> float:
        return (len(self.states) - 1) * self.dt


@dataclass
class Motion:
    """How a run ended."""

    success: bool
    reason: str = ""
    final_error: float = 0.0  # rad, joint error at the end
    contact: bool = False  # the guard stopped it (an external force over the stop force)
    contact_force: float = 0.0  # N
    stopped_knot: float = 0.0  # where along the plan it stopped (knots, fractional)
    watched: str = ""  # the run's watch stopped it, for this reason


@dataclass
class Observation:
    """One aligned frame taken after a motion ended."""

    stamp: float  # s, robot clock
    points: np.ndarray  # (N, 3) the filtered cloud, camera frame
    K: np.ndarray  # (3, 3)
    T_world_camera: np.ndarray  # 4x4 at the frame's stamp
    msg: object = None  # the cell's own form (passed back to its services)


@dataclass
class Segmentation:
    instances: np.ndarray  # (H, W) uint8: 0 background, k the k-th instance
    scores: list[float]
    msg: object = None


@dataclass
class GraspAnswer:
    """The grasp detector's answer: candidates for one target, best first, in the camera frame."""

    success: bool
    message: str
    target: int = 0
    poses: list[np.ndarray] = field(default_factory=list)  # 4x4, camera frame
    scores: list[float] = field(default_factory=list)
    widths: list[float] = field(default_factory=list)  # m, the opening each is approached at
    best: tuple[np.ndarray, float] | None = None  # (pose, width) when no candidate list came


@dataclass
class FusedView:
    """cloud_fusion's answer: the cycle's views merged (in this view's camera frame, the
    target's points labelled), the target's id in this view (0: not seen), views merged."""

    cloud: object
    target: int
    views: int
    target_points: int


@dataclass
class GridView:
    """The tray grid seen in one frame after a motion ended."""

    free: np.ndarray  # (rows, cols) bool
    cell_poses: list[np.ndarray]  # 4x4 in the camera frame, one per fruit cell, row-major
    T_world_camera: np.ndarray


class CellIO:
    def now(self) -> float:
        """s on the robot's clock."""
        raise NotImplementedError

    def sleep(self, seconds: float) -> None:
        """On the robot's clock."""
        raise NotImplementedError

    def require(self, names: Sequence[str] | None = None) -> None:
        """DependencyDown naming every dependency (of `names`) that is down."""
        raise NotImplementedError

    # motion
    def plan(
        self, kind: str, targets: Sequence[np.ndarray], opening: float = 0.0, carried_acceleration: float = 0.0
    ) -> Planned:
        """StepFailed when the planner refuses the request. carried_acceleration (m/s^2): a
        dispose's bound on the TCP's acceleration when it is retimed (0: none)."""
        raise NotImplementedError

    def run(
        self,
        plan: Planned,
        timeout_s: float,
        stop_force: float = 0.0,
        stop_from_knot: int = 0,
        watch: Callable[[], str | None] | None = None,
    ) -> Motion | None:
        """Run a plan (the operator's velocity scaling applied) and wait for it, on the robot's
        clock; None when no result came. watch: asked every few ms while the plan runs; a reason
        from it stops the arm (the goal cancelled, the controller brakes) and ends the run with
        Motion.watched set."""
        raise NotImplementedError

    def run_states(self, states: np.ndarray, dt: float, timeout_s: float) -> Motion | None:
        """Run a joint path the loop made (knots dt apart, velocities from their differences)."""
        raise NotImplementedError

    velocity_scaling: float = 1.0

    # the robot's collision reflex (a fruitpack.loop.reflex.ReflexWatch fed by the cell) and recovery
    reflex = None

    def error_recovery(self, timeout_s: float) -> bool:
        """franka_control's error_recovery; False when it did not finish in time."""
        raise NotImplementedError

    # fingers
    def move_fingers(self, width: float, speed: float) -> tuple[bool, str]:
        raise NotImplementedError

    def grasp_fingers(self, force: float, speed: float, outer_epsilon: float) -> None:
        raise NotImplementedError

    def finger_width(self) -> float | None:
        raise NotImplementedError

    def crate_moved(self, center_xy: np.ndarray, yaw_deg: float) -> None:
        """The crate was measured here (world x y of its inner floor's centre, yaw about z): the
        other nodes that keep the robot clear of it or pick inside it take it from now on."""

    def hand_force_world(self) -> np.ndarray | None:
        """The estimated external force on the hand (N, world axes; franka_state_controller's
        F_ext), None where the cell has none: a held fruit's weight pulls it down."""
        return None

    # poses
    def hand_pose(self, frame: str) -> tuple[np.ndarray, float]:
        """The frame's latest pose in world and its stamp; LookupError when TF has none."""
        raise NotImplementedError

    # sensing
    def frames_after(self, t: float) -> Observation:
        """The first frame stamped after t; DependencyDown with what was seen when none comes."""
        raise NotImplementedError

    def grid_after(self, t: float) -> GridView:
        """The tray grid from the first frame after t; DependencyDown when none comes."""
        raise NotImplementedError

    def segment(self, obs: Observation) -> Segmentation:
        raise NotImplementedError

    def fuse_views(self, obs: Observation, seg: Segmentation, target: int, reset: bool) -> FusedView:
        """This view added to the cycle's fused cloud (`reset`: the cycle's first view; `target`:
        its id in this view, 0 = the one the fused target points fall on)."""
        raise NotImplementedError

    def detect_grasps(self, obs: Observation, seg: Segmentation, fused: FusedView | None = None) -> GraspAnswer:
        """Grasps from this view's cloud, or from the fused cloud on its target."""
        raise NotImplementedError

    def next_best_view(
        self, obs: Observation, seg: Segmentation, target: int, visited: Sequence[str], first: bool
    ) -> tuple[ViewPick | None, np.ndarray | None]:
        """(the choice, the camera pose in world at its view); (None, None) when none is chosen."""
        raise NotImplementedError

    # the inspection (loop.grading)
    def trigger_station(self) -> object:
        """One trigger of the inspection cameras: their frames of this moment, in the cell's own
        form (passed back to grade_fruit)."""
        raise NotImplementedError

    def grade_fruit(
        self,
        crate: Observation | None,
        crate_centre: np.ndarray | None,
        T_grasp: np.ndarray,
        station: object,
        T_hold: np.ndarray,
        radius: float,
    ):
        """The grading service's Inspection (fruitpack.loop.cell) of the held fruit from the
        frame its grasp was decided on (None: none to send), its centre seen there, and the
        station's frames with the TCP's pose then."""
        raise NotImplementedError

    # what an operator sees
    def show_plan(self, plan: Planned) -> None:
        pass

    def show_grasp(self, T_world: np.ndarray) -> None:
        pass

    def show_cells(self, cells: dict, filled: set) -> None:
        pass
