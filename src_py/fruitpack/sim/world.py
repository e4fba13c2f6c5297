"""SimWorld: one MuJoCo workcell built from (fruit, count, seed), settled, rendered, measured."""

from __future__ import annotations

import time

import mujoco
import numpy as np

from fruitpack.grading.standard import DEFECT_KINDS
from fruitpack.robot.params import load_gripper_params, load_robot_params
from fruitpack.sim.camera import CameraIntrinsics, CameraRenderer, DepthModel, FieldSensor, Frame
from fruitpack.sim.mjcf import build_mjcf
from fruitpack.sim.realism import CellDraw, cell_for
from fruitpack.sim.scene import SceneSpec, sample_scene
from fruitpack.workcell import crate, load_workcell

SETTLE_SPEED = 1e-3  # m/s: a fruit is at rest when its centre is slower than this


class SimWorld:
    def __init__(
        self,
        scene: SceneSpec,
        true_mount_offset: np.ndarray | None = None,
        ideal_depth: bool = False,
        robot: str = "arm",
        calibration_board: bool = False,
        cell: CellDraw | None | str = "draw",
    ):
        """robot: `arm` (the Panda) or `free_hand` (its hand alone as a mocap body);
        calibration_board: the hand-eye calibration board lies on the table. A scene of the
        field profile (scene.realism) gets its true cell drawn (sim.realism.CellDraw) unless
        `cell` gives it (a continued scene keeps its cell, sim.continuation)."""
        self.scene = scene
        self.robot_kind = robot
        self.cell: CellDraw | None = (
            cell_for(scene.realism, scene.fruit, scene.count, scene.seed) if isinstance(cell, str) else cell
        )
        # World transform from the nominal crate to the true one (identity when nominal).
        self.crate_transform = np.eye(4) if self.cell is None else self.cell.crate_transform()
        xml, assets = build_mjcf(
            scene, true_mount_offset, robot=robot, calibration_board=calibration_board, cell=self.cell
        )
        self.model = mujoco.MjModel.from_xml_string(xml, assets)
        self.data = mujoco.MjData(self.model)
        robot_params = load_robot_params()
        names = robot_params.joint_names if robot == "arm" else []
        self.arm_joint_ids = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
        self.arm_qpos_adr = np.array([self.model.jnt_qposadr[j] for j in self.arm_joint_ids], dtype=int)
        self.arm_dof_adr = np.array([self.model.jnt_dofadr[j] for j in self.arm_joint_ids], dtype=int)
        self.fruit_body_ids = [
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, f"fruit{f.id}") for f in scene.fruits
        ]
        self._body_to_fruit = {b: i for i, b in enumerate(self.fruit_body_ids)}
        self._geom_to_fruit = np.full(self.model.ngeom, -1, dtype=np.int32)
        for g in range(self.model.ngeom):
            fid = self._body_to_fruit.get(int(self.model.geom_bodyid[g]))
            if fid is not None:
                self._geom_to_fruit[g] = fid
        # The skin defect each geom draws (an index into grading's DEFECT_KINDS), -1 for the rest.
        self.geom_defect_kind = np.full(self.model.ngeom, -1, dtype=np.int32)
        for g in range(self.model.ngeom):
            fid = self._geom_to_fruit[g]
            name = self.model.geom(g).name
            if fid >= 0 and "_defect" in name:
                k = int(name.rsplit("_defect", 1)[1])
                self.geom_defect_kind[g] = DEFECT_KINDS.index(scene.fruits[fid].defects[k]["kind"])
        cam = load_workcell()["camera"]
        self.intrinsics = CameraIntrinsics.from_fovy(cam["width"], cam["height"], cam["fovy_deg"])
        self.depth_model = DepthModel.from_config(ideal_depth)
        self.sensor_effects = None if self.cell is None or ideal_depth else FieldSensor(self.cell)
        self._renderer: CameraRenderer | None = None
        self.reset_robot(robot_params.ready_pose if robot == "arm" else np.zeros(0))

    @classmethod
    def build(
        cls, fruit: str, count: int, seed: int, layout: str = "random", realism: str = "nominal", **kwargs
    ) -> SimWorld:
        return cls(sample_scene(fruit, count, seed, layout, realism), **kwargs)

    # ----------------------------------------------------------------- robot

    def reset_robot(self, q: np.ndarray, opening: float | None = None):
        if opening is None:
            opening = load_gripper_params().max_opening
        if len(self.arm_qpos_adr):
            self.data.qpos[self.arm_qpos_adr] = q
            self.data.qvel[self.arm_dof_adr] = 0.0
        self.data.ctrl[:] = 0.0
        for j in ("panda_finger_joint1", "panda_finger_joint2"):
            jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j)
            self.data.qpos[self.model.jnt_qposadr[jid]] = opening / 2
        self.data.ctrl[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, "gripper")] = opening / 2
        for j in ("panda_finger_joint1", "panda_finger_joint2"):
            jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j)
            self.data.qvel[self.model.jnt_dofadr[jid]] = 0.0
        mujoco.mj_forward(self.model, self.data)

    # ----------------------------------------------------------------- fruit state

    def fruit_positions(self) -> np.ndarray:
        return self.data.xpos[self.fruit_body_ids].copy()

    def fruit_quats(self) -> np.ndarray:
        return self.data.xquat[self.fruit_body_ids].copy()

    def fruit_speeds(self) -> np.ndarray:
        """Speed of each fruit's centre (m/s)."""
        out = np.empty(len(self.fruit_body_ids))
        vel = np.zeros(6)  # angular, linear
        for i, b in enumerate(self.fruit_body_ids):
            mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
            out[i] = np.linalg.norm(vel[3:])
        return out

    def in_crate_frame(self, points: np.ndarray) -> np.ndarray:
        """World points where they would be relative to the nominal crate (the true crate's
        offset undone), for tests against crate().inner_bounds()."""
        T = np.linalg.inv(self.crate_transform)
        return np.asarray(points) @ T[:3, :3].T + T[:3, 3]

    def inside_crate(self) -> np.ndarray:
        lo, hi = crate().inner_bounds()
        p = self.in_crate_frame(self.fruit_positions())
        return (
            np.all((p[:, :2] >= lo[:2]) & (p[:, :2] <= hi[:2]), axis=1) & (p[:, 2] >= lo[2]) & (p[:, 2] <= hi[2] + 0.05)
        )

    def max_penetration(self) -> float:
        """Deepest contact involving a fruit (m, positive = interpenetrating)."""
        worst = 0.0
        for k in range(self.data.ncon):
            c = self.data.contact[k]
            if self._geom_to_fruit[c.geom1] >= 0 or self._geom_to_fruit[c.geom2] >= 0:
                worst = max(worst, -float(c.dist))
        return worst

    def _fruit_dofs(self) -> np.ndarray:
        adr = [self.model.jnt_dofadr[self.model.body_jntadr[b]] for b in self.fruit_body_ids]
        return np.array([a + k for a in adr for k in range(6)], dtype=int)

    def settle(self, max_time: float = 8.0, window: int = 100, hold_windows: int = 3) -> dict:
        """Let the dropped fruit come to rest with the arm holding still.

        A fruit's speed is its centre's displacement over a window of `window` steps (0.1 s),
        divided by the window: contact vibration in place does not count as motion, creeping
        does. Rounds of two phases: first with viscous damping on the fruit (a settling aid that
        drains the energy of the drop), then with the damping removed, where every fruit must
        stay slower than SETTLE_SPEED for hold_windows consecutive windows. Only the second
        phase, plain physics, decides that the scene is settled."""
        t0 = time.perf_counter()
        start = self.data.time
        self.data.ctrl[: len(self.arm_joint_ids)] = 0.0
        dofs = self._fruit_dofs()
        plain = self.model.dof_damping[dofs].copy()
        aid = np.tile([1.0, 1.0, 1.0, 2e-3, 2e-3, 2e-3], len(self.fruit_body_ids))
        dt = self.model.opt.timestep * window
        settled = False
        speed = np.full(len(self.fruit_body_ids), np.inf)
        try:
            while not settled and self.data.time - start < max_time:
                self.model.dof_damping[dofs] = aid
                for _ in range(400):
                    mujoco.mj_step(self.model, self.data)
                self.model.dof_damping[dofs] = plain
                still = 0
                for _ in range(hold_windows * 3):
                    before = self.fruit_positions()
                    for _ in range(window):
                        mujoco.mj_step(self.model, self.data)
                    speed = np.linalg.norm(self.fruit_positions() - before, axis=1) / dt
                    still = still + 1 if np.all(speed < SETTLE_SPEED) else 0
                    if still >= hold_windows:
                        settled = True
                        break
        finally:
            self.model.dof_damping[dofs] = plain
        return {
            "settled": settled,
            "sim_s": self.data.time - start,
            "wall_s": time.perf_counter() - t0,
            "max_speed_mm_s": float(speed.max(initial=0.0) * 1000.0),
        }

    # ----------------------------------------------------------------- camera

    def sleep_at_rest(self, on: bool = True):
        """Let fruit at rest sleep (MuJoCo's islands under its sleep_tolerance, 1 mm/s) until an
        awake body touches it: a settled crate then costs little while the arm moves (a step of a
        15-apple scene takes 390 us awake, 45 us asleep). The actuated arm never sleeps. A sleeping
        body's contacts are not computed; call after settle(), so that the scene of a seed stays
        the one every other user of SimWorld settles."""
        flag = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        self.model.opt.enableflags = (self.model.opt.enableflags | flag) if on else (self.model.opt.enableflags & ~flag)

    def camera_pose(self, camera: str = "wrist", data: mujoco.MjData | None = None) -> np.ndarray:
        """4x4 pose of the camera's optical frame (z forward, y down) in world."""
        data = self.data if data is None else data
        cid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cid < 0:
            raise ValueError(f"no camera '{camera}'")
        T = np.eye(4)
        T[:3, :3] = data.cam_xmat[cid].reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
        T[:3, 3] = data.cam_xpos[cid]
        return T

    def set_view_camera(self, eye, target, camera: str = "top_view"):
        """Move one of the world's fixed view cameras to look from `eye` at `target`
        (optical x kept along world -y), for renders from other poses than the named views."""
        from fruitpack.robot.transforms import look_at_matrix, mat_to_quat
        from fruitpack.sim.mjcf import R_OPTICAL_TO_MJCAM

        cid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cid < 0:
            raise ValueError(f"no camera '{camera}'")
        self.model.cam_pos[cid] = eye
        self.model.cam_quat[cid] = mat_to_quat(look_at_matrix(eye, target) @ R_OPTICAL_TO_MJCAM)
        mujoco.mj_forward(self.model, self.data)

    def make_renderer(self) -> CameraRenderer:
        """A renderer of this world's cameras. Its GL context belongs to the calling thread."""
        return CameraRenderer(self)

    def render(
        self, camera: str = "wrist", rng: np.random.Generator | None = None, with_instances: bool = True
    ) -> Frame:
        if self._renderer is None:
            self._renderer = self.make_renderer()
        return self._renderer.render(self.data, camera, rng=rng, with_instances=with_instances)

    def silhouette_areas(self, camera: str = "wrist") -> np.ndarray:
        """Pixels each fruit would cover in `camera` with nothing else in the scene (its
        unoccluded silhouette), for visibility = visible pixels / silhouette pixels."""
        if self._renderer is None:
            self._renderer = self.make_renderer()
        return self._renderer.silhouette_areas(self.data, camera)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def skin_labels(self, frame) -> np.ndarray:
        """(H, W) int8 of a frame rendered with its instances: 0 not fruit, 1 sound skin, 2 + the
        index in grading's DEFECT_KINDS where a defect is seen (the defect detector's labels)."""
        labels = np.where(frame.instances > 0, 1, 0).astype(np.int8)
        seen = frame.geoms >= 0
        kind = np.full(frame.geoms.shape, -1, np.int32)
        kind[seen] = self.geom_defect_kind[frame.geoms[seen]]
        labels[kind >= 0] = 2 + kind[kind >= 0]
        return labels

    def ground_truth(self) -> list[dict]:
        pos, quat = self.fruit_positions(), self.fruit_quats()
        return [
            {
                "id": f.id,
                "kind": f.kind,
                "size": f.size,
                "mass": f.mass,
                "position": pos[i].tolist(),
                "quat_wxyz": quat[i].tolist(),
            }
            for i, f in enumerate(self.scene.fruits)
        ]
