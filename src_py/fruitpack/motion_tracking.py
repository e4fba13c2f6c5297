"""How closely the 1 kHz joint-velocity controller follows the planner's trajectories, and how
long they take: random tilted grasps in the crate, each planned as grasp, dispose into a
random cell and return, then run through the real controller (fruitpack._core, with Franka's
velocity, acceleration and jerk limits) on an arm that moves exactly as commanded. Compares
planner settings (the thesis's cost, the smoothness cost, retiming) on the same grasps.
`fruitpack eval-tracking` writes the figures and a plot."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from fruitpack import _core, paths
from fruitpack.motion import make_motion_planner, motion_options
from fruitpack.results import write_results
from fruitpack.robot.ik import top_down_grasp_pose
from fruitpack.robot.params import load_robot_params
from fruitpack.workcell import crate, tray, view_pose

CONTROL_PERIOD = 0.001  # s, the controller's rate
SAMPLE_EVERY = 5  # control periods between recorded arm states
MAX_TILT = np.radians(25.0)
TRAJECTORIES = ("grasp", "dispose", "return")


def controller_limits(kin) -> _core.ControllerLimits:
    robot = load_robot_params()
    limits = _core.ControllerLimits()
    limits.position_min, limits.position_max = np.array(kin.lower_limits), np.array(kin.upper_limits)
    limits.velocity_max = np.array(kin.velocity_limits)
    limits.acceleration_max = np.asarray(robot.acceleration_max, float)
    limits.jerk_max = np.asarray(robot.jerk_max, float)
    return limits


def track(plan: dict, limits, max_seconds: float = 60.0) -> tuple[np.ndarray, np.ndarray]:
    """Runs a planner's plan (dict of fruitpack._core.MotionPlanner) through the controller on
    an ideal arm: the arm's joints every SAMPLE_EVERY periods, and the times of those samples."""
    controller = _core.JointVelocityController(limits)
    why = controller.start(plan["states"], plan["controls"], plan["gains"], plan["dt"], 0.0)
    if why:
        raise ValueError(f"the controller refused the plan: {why}")
    q, t, samples, times = np.array(plan["states"][0], float), 0.0, [], []
    step = 0
    while not controller.finished:
        q = q + CONTROL_PERIOD * np.asarray(controller.update(t, q, CONTROL_PERIOD))
        step += 1
        t = step * CONTROL_PERIOD
        if step % SAMPLE_EVERY == 0:
            samples.append(q.copy())
            times.append(t)
        if t > max_seconds:
            raise RuntimeError(
                f"the controller did not finish a {len(plan['controls']) * plan['dt']:.2f} s plan "
                f"in {max_seconds:.0f} s"
            )
    samples.append(q.copy())
    times.append(t)
    return np.array(samples), np.array(times)


def distance_from_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    s = np.clip((points - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    return np.linalg.norm(points - (a + s[:, None] * ab), axis=1)


def line_deviation(kin, plan: dict, samples: np.ndarray, times: np.ndarray) -> float:
    """Largest TCP distance (m) from the plan's straight segments while the arm runs them (the
    samples between the segment's first and last knot, in the plan's time)."""
    worst = 0.0
    for first, last, start, end in plan["lines"]:
        on = (times >= first * plan["dt"]) & (times <= last * plan["dt"])
        if on.any():
            tcp = np.array([kin.forward(q)[:3, 3] for q in samples[on]])
            worst = max(
                worst, float(distance_from_segment(tcp, np.asarray(start)[:3, 3], np.asarray(end)[:3, 3]).max())
            )
    return worst


def knot_peaks(plan: dict, robot) -> tuple[float, float, float]:
    """The plan's velocity, acceleration and jerk at its knots (its controls and their
    differences, from rest and back to rest) as the largest share of the description's limits."""
    v = np.vstack([np.zeros((1, 7)), np.asarray(plan["controls"], float), np.zeros((1, 7))])
    a = np.diff(v, axis=0) / plan["dt"]
    j = np.diff(np.vstack([np.zeros((1, 7)), a]), axis=0) / plan["dt"]
    share = lambda x, lim: float(np.max(np.abs(x) / np.asarray(lim, float)))  # noqa: E731
    return share(v, robot.velocity_max), share(a, robot.acceleration_max), share(j, robot.jerk_max)


def random_grasp(rng: np.random.Generator) -> np.ndarray:
    """A grasp pose in the crate: 4 cm inside the walls, 3 to 9 cm above the floor, any
    closing direction, the approach tilted up to MAX_TILT from straight down."""
    lo, hi = crate().inner_bounds()
    position = [
        rng.uniform(lo[0] + 0.04, hi[0] - 0.04),
        rng.uniform(lo[1] + 0.04, hi[1] - 0.04),
        lo[2] + rng.uniform(0.03, 0.09),
    ]
    yaw = rng.uniform(0.0, np.pi)
    T = top_down_grasp_pose(position, closing_axis=(np.cos(yaw), np.sin(yaw), 0.0))
    tilt_axis = np.array([rng.normal(), rng.normal(), 0.0])
    tilt = Rotation.from_rotvec(rng.uniform(0.0, MAX_TILT) * tilt_axis / np.linalg.norm(tilt_axis))
    T[:3, :3] = tilt.as_matrix() @ T[:3, :3]
    return T


@dataclass
class TrackedPlan:
    setting: str
    grasp: int
    trajectory: str
    feasible: bool
    reason: str = ""
    planned_s: float = 0.0  # knots x dt of the plan as sent to the controller
    tracked_s: float = 0.0  # until the controller finished
    line_deviation_mm: float = 0.0  # largest TCP distance from the straight segments while on them
    final_joint_error_rad: float = 0.0
    # the plan's knots against the description's limits, the largest share of any joint's (1: at it)
    peak_velocity: float = 0.0
    peak_acceleration: float = 0.0
    peak_jerk: float = 0.0


@dataclass
class SettingSummary:
    setting: str
    smoothness_weight: float
    retime: bool
    feasible: dict[str, str] = field(default_factory=dict)  # "k of n" per trajectory
    mean_duration_s: dict[str, float] = field(default_factory=dict)
    line_deviation_mm: dict[str, dict[str, float]] = field(default_factory=dict)  # median, p95, max
    final_joint_error_rad_max: dict[str, float] = field(default_factory=dict)
    limit_violations: dict[str, int] = field(default_factory=dict)  # plans over a limit: velocity, ...


def default_settings() -> list[tuple[str, _core.MotionOptions]]:
    """The thesis's cost; fruitpack.yaml's planner; the same with retiming."""
    thesis = motion_options()
    thesis.smoothness_weight, thesis.retime = 0.0, False
    ours = motion_options()
    retimed = motion_options()
    retimed.retime = True
    return [
        ("thesis cost", thesis),
        (f"smoothness {ours.smoothness_weight:g}" + (", retimed" if ours.retime else ""), ours),
        (f"smoothness {retimed.smoothness_weight:g}, retimed", retimed),
    ]


def evaluate(
    grasps: int = 100,
    seed: int = 0,
    out: Path | None = None,
    settings: Sequence[tuple[str, _core.MotionOptions]] | None = None,
) -> dict:
    kin = _core.RobotKinematics.from_file(str(paths.URDF_PATH))
    limits = controller_limits(kin)
    robot = load_robot_params()
    settings = list(settings or default_settings())
    cells = tray().fruit_cells()
    # a retimed dispose keeps the TCP within what holds an apple (its grip, its friction)
    from fruitpack.config import grip_for
    from fruitpack.loop.settings import held_acceleration_limit

    carried = held_acceleration_limit("apple", grip_for("apple")[0])
    outcomes: list[TrackedPlan] = []
    summaries = []
    for name, options in settings:
        planner = make_motion_planner(options)
        view = planner.viewpoint(robot.ready_pose, view_pose("top"))
        if not view["feasible"]:
            raise RuntimeError(f"{name}: the top view is unreachable from the ready pose: {view['reason']}")
        rng = np.random.default_rng(seed)  # the same grasps and cells for every setting
        mine: list[TrackedPlan] = []
        for i in tqdm(range(grasps), desc=f"eval-tracking {name}", unit="grasp"):
            T = random_grasp(rng)
            cell_rc = cells[int(rng.integers(len(cells)))]
            cell = top_down_grasp_pose(tray().cell_center_world(*cell_rc) + [0.0, 0.0, 0.075])
            g = planner.grasp(view["states"][-1], T)
            plans = [("grasp", g)]
            if g["feasible"]:
                d = planner.dispose(g["states"][-1], T, cell, 0.07, carried)
                plans.append(("dispose", d))
                if d["feasible"]:
                    plans.append(("return", planner.return_to_view(d["states"][-1], cell, view_pose("top"))))
            for kind, plan in plans:
                row = TrackedPlan(name, i, kind, bool(plan["feasible"]), plan["reason"])
                if plan["feasible"]:
                    samples, times = track(plan, limits)
                    row.planned_s = len(plan["controls"]) * plan["dt"]
                    row.tracked_s = float(times[-1])
                    row.line_deviation_mm = 1000.0 * line_deviation(kin, plan, samples, times)
                    row.final_joint_error_rad = float(np.linalg.norm(samples[-1] - np.asarray(plan["states"][-1])))
                    row.peak_velocity, row.peak_acceleration, row.peak_jerk = knot_peaks(plan, robot)
                mine.append(row)
        outcomes += mine
        summaries.append(_summarise(name, options, mine))
    from fruitpack.sim.realism import provenance

    # An ideal arm on planned paths: no sim world, so no field draws ("nominal").
    summary = {
        "grasps": grasps,
        "seed": seed,
        "settings": [s.__dict__ for s in summaries],
        "limit_violations": {s.setting: s.limit_violations for s in summaries},
        **provenance("nominal"),
    }
    if out is not None:
        write_results(out, "tracking", outcomes, summary)
        _plot(out / "tracking.png", outcomes, [name for name, _ in settings])
    return summary


def _summarise(name: str, options, rows: list[TrackedPlan]) -> SettingSummary:
    s = SettingSummary(name, float(options.smoothness_weight), bool(options.retime))
    for kind in TRAJECTORIES:
        tried = [r for r in rows if r.trajectory == kind]
        ok = [r for r in tried if r.feasible]
        s.feasible[kind] = f"{len(ok)} of {len(tried)}"
        if ok:
            dev = np.array([r.line_deviation_mm for r in ok])
            s.mean_duration_s[kind] = float(np.mean([r.tracked_s for r in ok]))
            s.line_deviation_mm[kind] = {
                "median": float(np.median(dev)),
                "p95": float(np.percentile(dev, 95)),
                "max": float(dev.max()),
            }
            s.final_joint_error_rad_max[kind] = float(max(r.final_joint_error_rad for r in ok))
    ran = [r for r in rows if r.feasible]
    s.limit_violations = {
        "velocity": sum(r.peak_velocity > 1.0 for r in ran),
        "acceleration": sum(r.peak_acceleration > 1.0 for r in ran),
        "jerk": sum(r.peak_jerk > 1.0 for r in ran),
        "plans": len(ran),
    }
    return s


def _plot(path: Path, rows: list[TrackedPlan], names: list[str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for k, name in enumerate(names):
        dev = sorted(r.line_deviation_mm for r in rows if r.setting == name and r.trajectory == "grasp" and r.feasible)
        if dev:
            axes[0].plot(dev, np.linspace(0, 1, len(dev)), ["-", "--", ":"][k % 3], label=name)
    axes[0].set_xscale("symlog", linthresh=1.0)
    axes[0].set_xlabel("approach: largest TCP distance from its line while tracked (mm)")
    axes[0].set_ylabel("fraction of feasible grasps")
    axes[0].legend()
    width = 0.8 / max(len(names), 1)
    for k, name in enumerate(names):
        means = [
            np.mean([r.tracked_s for r in rows if r.setting == name and r.trajectory == kind and r.feasible] or [0])
            for kind in TRAJECTORIES
        ]
        axes[1].bar(np.arange(len(TRAJECTORIES)) + k * width, means, width, label=name)
    axes[1].set_xticks(np.arange(len(TRAJECTORIES)) + 0.4 - width / 2, TRAJECTORIES)
    axes[1].set_ylabel("mean seconds to run")
    axes[1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
