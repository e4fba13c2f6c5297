"""The simulated RGB-D camera: intrinsics, the depth noise model (nominal) and the field
realism's sensor, the frame it returns, and the renderer that makes it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import cv2
import mujoco
import numpy as np

from fruitpack.sim.realism import CellDraw
from fruitpack.workcell import load_workcell

if TYPE_CHECKING:  # the renderer draws a world; the world makes its renderer
    from fruitpack.sim.world import SimWorld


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
    geoms: np.ndarray | None = None  # (H, W) int32: the MuJoCo geom seen, -1 none (with the instances)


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
        geoms = None
        if with_instances:
            r.enable_segmentation_rendering()
            r.update_scene(data, camera=camera)
            seg = r.render()
            r.disable_segmentation_rendering()
            geom = seg[..., 0]
            is_geom = (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)) & (geom >= 0)
            instances[is_geom] = w._geom_to_fruit[geom[is_geom]] + 1
            geoms = np.where(is_geom, geom, -1).astype(np.int32)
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
        return Frame(rgb, depth, instances, w.camera_pose(camera, data), w.intrinsics, geoms)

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
