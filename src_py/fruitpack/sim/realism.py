"""Realism profiles of the simulated cell (SPEC, Additions of 2026-12-20).

`nominal` is the world as its description files state it. `field` departs from them the way a
real cell does, per scene, within the ranges of fruitpack_sim/config/realism.yaml: the camera's
true mount, the tray's and crate's true poses, joint-encoder offsets and noise, an L515-like
depth image, colour noise, exposure and white balance, the light, and per-instance fruit size,
mass, friction and shape (sim.scene, sim.fruit_shapes).

Every field draw comes from a random stream of its own, keyed by what it is for, so a nominal
scene of a seed is exactly the scene it was before field realism existed, and a change to one
kind of draw leaves the others as they were. Only fruitpack.sim reads this module: the
pipeline sees the nominal files (test_realism checks both)."""

from __future__ import annotations

import copy
import zlib
from dataclasses import dataclass, replace
from functools import cache

import numpy as np
import yaml

from fruitpack import paths
from fruitpack.robot.transforms import mount_offset_matrix
from fruitpack.workcell import Tray, crate, load_workcell, tray

REALISMS = ("nominal", "field")
REALISM_PATH = paths.CATKIN_SRC / "fruitpack_sim" / "config" / "realism.yaml"
FIELD_STREAM = 0x6669656C  # "fiel": the field draws' stream, apart from the nominal generator's


def check_realism(realism: str) -> str:
    if realism not in REALISMS:
        raise ValueError(f"unknown realism '{realism}'; known: {', '.join(REALISMS)}")
    return realism


@cache
def _load() -> dict:
    with open(paths.require(REALISM_PATH)) as f:
        return yaml.safe_load(f)


def load_realism() -> dict:
    """realism.yaml (a copy: no caller can change what the next one reads)."""
    return copy.deepcopy(_load())


def field_rng(purpose: str, fruit: str, count: int, seed: int) -> np.random.Generator:
    """The field stream for one purpose ("fruit", "cell", "sensor", ...) of scene (fruit, count, seed)."""
    return np.random.default_rng([FIELD_STREAM, zlib.crc32(purpose.encode()), zlib.crc32(fruit.encode()), count, seed])


def clipped_normal(rng: np.random.Generator, spec: dict) -> float:
    """A draw from {mean, sigma, min, max}."""
    return float(np.clip(rng.normal(spec["mean"], spec["sigma"]), spec["min"], spec["max"]))


def _rz(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def planar_offset(dx: float, dy: float, yaw: float, about_xy) -> np.ndarray:
    """4x4 world transform: turn by yaw about the vertical through about_xy, then shift by (dx, dy)."""
    c = np.array([about_xy[0], about_xy[1], 0.0])
    T = np.eye(4)
    T[:3, :3] = _rz(yaw)
    T[:3, 3] = c - _rz(yaw) @ c + [dx, dy, 0.0]
    return T


@dataclass(frozen=True)
class CellDraw:
    """One scene's true cell under the field profile (None of these reach the pipeline)."""

    camera_mount: np.ndarray  # 4x4: true mount = nominal calibration @ this
    tray_offset: np.ndarray  # (dx, dy, dyaw rad) of the tray from workcell.yaml
    crate_offset: np.ndarray  # (dx, dy, dyaw rad) of the crate
    encoder_offset: np.ndarray  # (7,) rad: measured = true + offset + noise
    encoder_noise: float  # rad, per sample
    exposure_gain: float
    white_balance: np.ndarray  # (3,) gains
    colour_noise: float  # 8-bit counts
    depth: dict  # realism.yaml depth (the L515 artefacts)

    def true_tray(self) -> Tray:
        t = tray()
        dx, dy, dyaw = self.tray_offset
        return replace(t, center_xy=t.center_xy + [dx, dy], yaw=t.yaw + dyaw)

    def crate_transform(self) -> np.ndarray:
        """4x4 world transform from the nominal crate to the true one."""
        dx, dy, dyaw = self.crate_offset
        return planar_offset(dx, dy, dyaw, crate().center_xy)

    def tray_transform(self) -> np.ndarray:
        """4x4 world transform from the nominal tray to the true one."""
        return self.true_tray().pose() @ np.linalg.inv(tray().pose())

    def true_drop(self, position, quat_wxyz):
        """Where a fruit the scene sampler placed against the nominal workcell starts in the true
        one: moved with the tray when it was dropped into a tray cell, else with the crate."""
        from fruitpack.robot.transforms import mat_to_quat, quaternion_to_matrix

        p = np.asarray(position, float)
        t = tray()
        local = np.linalg.inv(t.pose()) @ np.append(p, 1.0)
        in_tray = np.all(np.abs(local[:2]) < t.size_xy / 2)
        T = self.tray_transform() if in_tray else self.crate_transform()
        w, x, y, z = quat_wxyz
        R = T[:3, :3] @ quaternion_to_matrix([x, y, z, w])
        return T[:3, :3] @ p + T[:3, 3], mat_to_quat(R)


def draw_cell(fruit: str, count: int, seed: int) -> CellDraw:
    cfg = load_realism()
    rng = field_rng("cell", fruit, count, seed)
    m = cfg["camera_mount"]
    t = rng.normal(scale=m["translation_sigma"], size=3)
    r = np.radians(rng.normal(scale=m["rotation_sigma_deg"], size=3))
    mount = mount_offset_matrix([*t, *r])
    # The crate lies anywhere within its fixture's tolerance (workcell.yaml, which the pipeline
    # keeps the robot clear of): that one figure, not a second copy here.
    tr, cr = cfg["tray"], load_workcell()["crate"]["placement_tolerance"]
    tray_offset = np.array(
        [
            *rng.uniform(-tr["translation_max"], tr["translation_max"], 2),
            np.radians(rng.uniform(-tr["yaw_max_deg"], tr["yaw_max_deg"])),
        ]
    )
    crate_offset = np.array(
        [*rng.uniform(-cr["position"], cr["position"], 2), np.radians(rng.uniform(-cr["yaw_deg"], cr["yaw_deg"]))]
    )
    enc = cfg["joint_encoders"]
    encoder_offset = rng.normal(scale=enc["offset_sigma_rad"], size=7)
    col = cfg["colour"]
    exposure = float(rng.uniform(*col["exposure_gain"]))
    balance = 1.0 + rng.uniform(-col["white_balance"], col["white_balance"], 3)
    return CellDraw(
        mount,
        tray_offset,
        crate_offset,
        encoder_offset,
        float(enc["noise_sigma_rad"]),
        exposure,
        balance,
        float(col["noise_sigma"]),
        dict(cfg["depth"]),
    )


def draw_light(fruit: str, count: int, seed: int):
    """(direction, diffuse, ambient) of the field profile's light for the scene."""
    cfg = load_realism()["light"]
    rng = field_rng("light", fruit, count, seed)
    azimuth = rng.uniform(0.0, 2 * np.pi)
    elevation = np.radians(rng.uniform(*cfg["elevation_deg"]))
    direction = -np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
    return direction, float(rng.uniform(*cfg["diffuse"])), float(rng.uniform(*cfg["ambient"]))


def provenance(realism: str) -> dict:
    """What every summary and evaluation line records (SPEC): the realism profile, the code's
    commit and the scene generator's version."""
    from fruitpack.paths import code_version
    from fruitpack.sim import GENERATOR_VERSION

    return {"realism": check_realism(realism), "code_version": code_version(), "generator_version": GENERATOR_VERSION}


def cell_for(realism: str, fruit: str, count: int, seed: int) -> CellDraw | None:
    return draw_cell(fruit, count, seed) if check_realism(realism) == "field" else None
