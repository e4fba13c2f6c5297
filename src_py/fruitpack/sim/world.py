"""SimWorld: one MuJoCo workcell built from (fruit, count, seed), settled, rendered, measured."""

from __future__ import annotations

import time
from dataclasses import dataclass

import cv2
import mujoco
import numpy as np

from fruitpack.robot.params import load_gripper_params, load_robot_params
from fruitpack.sim.mjcf import build_mjcf
from fruitpack.sim.realism import CellDraw, cell_for
from fruitpack.sim.scene import SceneSpec, sample_scene
from fruitpack.workcell import crate, load_workcell

SETTLE_SPEED = 1e-3  # m/s: a fruit is at rest when its centre is slower than this


@dataclass(frozen=True)
class CameraIntrinsics:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @staticmethod
    def from_fovy(width: int, height: int, fovy_deg: float) -> CameraIntrinsics:
        f = (height / 2.0) / np.tan(np.radians(fovy_deg) / 2.0)
        # OpenGL pixel centres: the image plane's edges are at -0.5 and W - 0.5.
        return CameraIntrinsics(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


@dataclass
class DepthModel:
    """A depth sensor like the L515's: noise growing with range, dropout at depth edges and at
    random, nothing nearer than min_depth or farther than max_depth. ideal=True keeps the
    rendered depth (still clipped to the range)."""

    min_depth: float
    max_depth: float
    noise_base: float
    noise_per_m: float
    edge_jump: float
    edge_dropout: float
    random_dropout: float
    ideal: bool = False

    @staticmethod
    def from_config(ideal: bool = False) -> DepthModel:
        c = load_workcell()["camera"]
        return DepthModel(
            c["min_depth"],
            c["max_depth"],
            c["noise_base"],
            c["noise_per_m"],
            c["edge_jump"],
            c["edge_dropout"],
            c["random_dropout"],
            ideal,
        )

    def sigma(self, z: np.ndarray) -> np.ndarray:
        return self.noise_base + self.noise_per_m * z

    def edge_mask(self, depth: np.ndarray) -> np.ndarray:
        jump = np.zeros(depth.shape, bool)
        dx = np.abs(np.diff(depth, axis=1)) > self.edge_jump
        dy = np.abs(np.diff(depth, axis=0)) > self.edge_jump
        jump[:, 1:] |= dx
        jump[:, :-1] |= dx
        jump[1:, :] |= dy
        jump[:-1, :] |= dy
        return jump

    def apply(self, depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        out = depth.astype(np.float32).copy()
        if not self.ideal:
            out += (rng.normal(size=out.shape) * self.sigma(out)).astype(np.float32)
            drop = self.edge_mask(depth) & (rng.random(out.shape) < self.edge_dropout)
            drop |= rng.random(out.shape) < self.random_dropout
            out[drop] = 0.0
        out[(depth < self.min_depth) | (depth > self.max_depth) | ~np.isfinite(depth)] = 0.0
        return out


class FieldSensor:
    """The field profile's sensor on top of the nominal DepthModel (realism.yaml depth, colour):
    range-growing noise with a spatially correlated part, flying pixels at depth edges, holes
    on dark and on grazing surfaces; colour noise, exposure and white balance."""

    def __init__(self, cell: CellDraw):
        self.cell = cell
        self.d = cell.depth

    def depth(
        self, depth: np.ndarray, depth_true: np.ndarray, rgb: np.ndarray, k: CameraIntrinsics, rng: np.random.Generator
    ) -> np.ndarray:
        d = self.d
        f32 = np.float32
        out = depth.copy()
        valid = out > 0
        h, w = out.shape
        truth = depth_true.astype(f32)
        share = float(d["correlated_share"])
        cell = int(d["correlated_cell"])
        coarse = rng.standard_normal((h // cell + 2, w // cell + 2), dtype=f32)
        smooth = cv2.resize(coarse, ((w // cell + 2) * cell, (h // cell + 2) * cell), interpolation=cv2.INTER_LINEAR)[
            :h, :w
        ]
        smooth /= smooth.std() + 1e-9
        noise = np.sqrt(share) * smooth + np.sqrt(1 - share) * rng.standard_normal((h, w), dtype=f32)
        out[valid] += (f32(d["sigma_at_1m"]) * truth * noise)[valid]
        # Flying pixels: next to a depth jump, somewhere between the two surfaces.
        cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
        near, far = cv2.erode(truth, cross), cv2.dilate(truth, cross)
        u = rng.random((h, w), dtype=f32)
        edge = far - near > f32(load_workcell()["camera"]["edge_jump"])
        fly = valid & edge & (u < d["flying_pixel_probability"])
        out[fly] = (near + rng.random((h, w), dtype=f32) * (far - near))[fly]
        # Holes on dark surfaces: dropout rising as the luminance falls below dark_luminance.
        lum = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(f32) / f32(255.0)
        p_dark = f32(d["dark_dropout_max"]) * np.clip(1.0 - lum / f32(d["dark_luminance"]), 0.0, 1.0)
        # Holes on grazing surfaces, from the angle between the ray (u, v, 1) and the normal of
        # z(x, y), (-dz/dX, -dz/dY, 1), with a pixel's metric footprint z / f.
        z = np.where(truth > 0, truth, np.nan).astype(f32)
        gy, gx = np.gradient(z)
        dzdx, dzdy = gx * f32(k.fx) / z, gy * f32(k.fy) / z
        ru = ((np.arange(w, dtype=f32) - f32(k.cx)) / f32(k.fx))[None, :]
        rv = ((np.arange(h, dtype=f32) - f32(k.cy)) / f32(k.fy))[:, None]
        dot = np.abs(1.0 - ru * dzdx - rv * dzdy)
        cos = dot / np.sqrt((1.0 + ru * ru + rv * rv) * (1.0 + dzdx * dzdx + dzdy * dzdy))
        # (a depth edge's gradient is no surface's: edges have their flying pixels instead)
        grazing = (np.nan_to_num(cos, nan=1.0) < np.cos(np.radians(d["grazing_deg"]))) & ~edge
        u = rng.random((h, w), dtype=f32)
        drop = (u < p_dark) | (grazing & (rng.random((h, w), dtype=f32) < d["grazing_dropout"]))
        out[drop] = 0.0
        return out

    def colour(self, rgb: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        c = self.cell
        img = rgb.astype(np.float32) * (c.exposure_gain * c.white_balance).astype(np.float32)[None, None, :]
        img += np.float32(c.colour_noise) * rng.standard_normal(img.shape, dtype=np.float32)
        return np.clip(img, 0, 255).astype(np.uint8)


@dataclass
class Frame:
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32 metres, 0 = no depth
    instances: np.ndarray  # (H, W) int32: fruit id + 1, 0 = not fruit
    camera_pose: np.ndarray  # 4x4 pose of the optical frame in world
    intrinsics: CameraIntrinsics


class SimWorld:
    def __init__(
        self,
        scene: SceneSpec,
        true_mount_offset: np.ndarray | None = None,
        ideal_depth: bool = False,
        robot: str = "arm",
        calibration_board: bool = False,
    ):
        """robot: `arm` (the Panda) or `free_hand` (its hand alone as a mocap body);
        calibration_board: the hand-eye calibration board lies on the table. A scene of the
        field profile (scene.realism) gets its true cell drawn (sim.realism.CellDraw)."""
        self.scene = scene
        self.robot_kind = robot
        self.cell: CellDraw | None = cell_for(scene.realism, scene.fruit, scene.count, scene.seed)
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


class CameraRenderer:
    """Colour, depth (through the sensor model) and instance masks of one SimWorld's cameras,
    rendered from any MjData of its model (a snapshot, so stepping can go on meanwhile)."""

    def __init__(self, world: SimWorld):
        self.world = world
        k = world.intrinsics
        self._r = mujoco.Renderer(world.model, k.height, k.width)
        self._frame_count = 0

    def render(
        self,
        data: mujoco.MjData,
        camera: str = "wrist",
        rng: np.random.Generator | None = None,
        with_instances: bool = True,
    ) -> Frame:
        r, w = self._r, self.world
        r.update_scene(data, camera=camera)
        rgb = r.render().copy()
        r.enable_depth_rendering()
        r.update_scene(data, camera=camera)
        depth_true = r.render().copy()
        r.disable_depth_rendering()
        instances = np.zeros(depth_true.shape, np.int32)
        if with_instances:
            r.enable_segmentation_rendering()
            r.update_scene(data, camera=camera)
            seg = r.render()
            r.disable_segmentation_rendering()
            geom = seg[..., 0]
            is_geom = (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)) & (geom >= 0)
            instances[is_geom] = w._geom_to_fruit[geom[is_geom]] + 1
        if rng is None:
            rng = np.random.default_rng([w.scene.seed, self._frame_count])
        self._frame_count += 1
        depth = w.depth_model.apply(depth_true, rng)
        if w.sensor_effects is not None:
            # The field sensor: an L515's depth artefacts and the colour camera's, from a stream
            # apart from the nominal model's (the nominal noise of a frame stays as it was).
            field = np.random.default_rng([w.scene.seed, self._frame_count, 0x4C353135])
            depth = w.sensor_effects.depth(depth, depth_true, rgb, w.intrinsics, field)
            rgb = w.sensor_effects.colour(rgb, field)
        return Frame(rgb, depth, instances, w.camera_pose(camera, data), w.intrinsics)

    def silhouette_areas(self, data: mujoco.MjData, camera: str = "wrist") -> np.ndarray:
        model, r = self.world.model, self._r
        geom_fruit = self.world._geom_to_fruit
        hidden_group = 5
        saved = model.geom_group.copy()
        option = mujoco.MjvOption()
        option.geomgroup[hidden_group] = 0
        areas = np.zeros(len(self.world.fruit_body_ids), np.int64)
        r.enable_segmentation_rendering()
        try:
            for fid in range(len(areas)):
                model.geom_group[:] = np.where(geom_fruit == fid, saved, hidden_group)
                r.update_scene(data, camera=camera, scene_option=option)
                seg = r.render()
                is_geom = (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)) & (seg[..., 0] >= 0)
                areas[fid] = int(np.count_nonzero(geom_fruit[seg[..., 0][is_geom]] == fid))
        finally:
            model.geom_group[:] = saved
            r.disable_segmentation_rendering()
        return areas

    def close(self):
        self._r.close()
