"""Scene sampling: (fruit kind, count, seed, realism) -> a SceneSpec of fruit sizes, colours,
masses, drop poses and lighting. The nominal draws come from one generator seeded by the triple,
so a scene is reproducible per GENERATOR_VERSION and seed; the field profile's draws (per-instance
size, mass, pad friction and shape, the light) come from its own streams (sim.realism), so the
nominal scene of a seed does not change with them."""

from __future__ import annotations

import zlib
from dataclasses import asdict, dataclass, field

import numpy as np

from fruitpack.sim import GENERATOR_VERSION
from fruitpack.sim.defects import draw_defects
from fruitpack.sim.realism import check_realism, clipped_normal, draw_light, field_rng, load_realism
from fruitpack.workcell import FRUIT_KINDS, crate, load_fruit_catalogue, tray


@dataclass
class FruitSpec:
    id: int
    kind: str
    size: list[float]  # ellipsoid half-axes (x, y, z); banana: [length, diameter, curvature]
    mass: float
    friction: float
    colour: list[float]
    drop_pos: list[float]
    drop_quat: list[float]  # w x y z
    pad_friction: float = 0.0  # skin on the finger pads (fruit.yaml pad_friction)
    shape: dict | None = None  # field profile: the irregular shape's parameters (sim.fruit_shapes)
    # drop_pos and drop_quat are the fruit's true world pose, where it lay when its scene was
    # continued (sim.continuation): the field profile does not move it with the crate again.
    at_rest: bool = False
    # field profile, graded kinds: skin defects (grading.Defect's fields and the patch's "rgb")
    defects: list[dict] = field(default_factory=list)

    def skin_defects(self) -> list:
        """The fruit's defects as grading.Defect (what its grade and best side are computed from)."""
        from fruitpack.grading import Defect

        return [Defect.from_dict(d) for d in self.defects]

    @property
    def mean_radius(self) -> float:
        """The round fruit's mean half-axis (a defect's angular size is its diameter over twice it)."""
        return float(np.mean(self.size))

    @property
    def bounding_radius(self) -> float:
        if self.kind == "banana":
            return self.size[0] / 2.0 + self.size[1] / 2.0
        return max(self.size) * self._irregularity

    @property
    def half_extent(self) -> np.ndarray:
        """Half extents of an axis-aligned box that holds the fruit as it is dropped (bananas
        lie along the crate's x within a small yaw; other fruit in any orientation)."""
        if self.kind == "banana":
            length, diameter, curvature = self.size
            sag = curvature * length**2 / 8.0
            return np.array([length / 2.0 + 0.01, diameter / 2.0 + 0.05, diameter / 2.0 + sag + 0.01])
        return np.full(3, max(self.size) * self._irregularity)

    @property
    def _irregularity(self) -> float:
        """How far a field shape's lobes and tips reach past its ellipsoid (1 for the nominal)."""
        if not self.shape:
            return 1.0
        return 1.0 + self.shape.get("lobe_amplitude", 0.0) + self.shape.get("pointed_poles", 0.0)


@dataclass
class LightSpec:
    direction: list[float]
    diffuse: float
    ambient: float


@dataclass
class SceneSpec:
    fruit: str
    count: int
    seed: int
    generator_version: int = GENERATOR_VERSION
    layout: str = "random"  # random: anywhere in the crate; walls: every fruit dropped against a wall
    realism: str = "nominal"  # sim.realism.REALISMS
    fruits: list[FruitSpec] = field(default_factory=list)
    light: LightSpec = None

    def to_dict(self) -> dict:
        return asdict(self)


def _rng(fruit: str, count: int, seed: int) -> np.random.Generator:
    # The kind's name enters as a stable hash, so (apple, 15, 3) and (lemon, 15, 3) differ.
    return np.random.default_rng([GENERATOR_VERSION, zlib.crc32(fruit.encode()), count, seed])


def _random_quat(rng: np.random.Generator) -> list[float]:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return [float(v) for v in q]


def _overlap(p: np.ndarray, f: FruitSpec, other: FruitSpec) -> bool:
    gap = np.abs(p - np.asarray(other.drop_pos))
    return bool(np.all(gap < f.half_extent + other.half_extent + 0.002))


def _yaw_tilt_quat(yaw: float, roll: float) -> list[float]:
    """w x y z of Rz(yaw) Rx(roll)."""
    cy, sy, cr, sr = np.cos(yaw / 2), np.sin(yaw / 2), np.cos(roll / 2), np.sin(roll / 2)
    return [float(cy * cr), float(cy * sr), float(sy * sr), float(sy * cr)]


LAYOUTS = ("random", "walls", "corners", "tray_full", "tray_one_free", "heap")
HEAP_SPREAD = 0.03  # m: "heap" drops every fruit within this of one point (x and y)


def _sample_fruit(i: int, fruit: str, cat: dict, rng: np.random.Generator) -> FruitSpec:
    """One fruit of the kind (size, mass, friction, colour, orientation), not yet placed."""
    mass = float(rng.uniform(*cat["mass"]))
    friction = float(rng.uniform(*cat["friction"]))
    colours = cat["colours"]
    base = np.array(colours[rng.integers(len(colours))], float)
    colour = list(np.clip(base + rng.normal(scale=0.04, size=3), 0.0, 1.0))
    if cat["shape"] == "banana":
        size = [
            float(rng.uniform(*cat["length"])),
            float(rng.uniform(*cat["diameter"])),
            float(rng.uniform(*cat["curvature"])),
        ]
    else:
        d = float(rng.uniform(*cat["diameter"]))
        r = float(rng.uniform(*cat["height_ratio"]))
        a = d / 2.0 * float(rng.uniform(0.97, 1.03))
        size = [a, d / 2.0, d / 2.0 * r]
    if cat["shape"] == "banana":
        # A banana is dropped lying down, roughly along the crate's long side, so it fits.
        quat = _yaw_tilt_quat(float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-0.3, 0.3)))
    else:
        quat = _random_quat(rng)
    # Quantities added after generator version 1 take their nominal value and draw nothing, so
    # a nominal scene keeps every draw it had (the field profile draws them from its own stream).
    pad_friction = float(np.mean(cat["pad_friction"]))
    return FruitSpec(
        id=i,
        kind=fruit,
        size=size,
        mass=mass,
        friction=friction,
        colour=[float(c) for c in colour],
        drop_pos=[0.0, 0.0, 0.0],
        drop_quat=quat,
        pad_friction=pad_friction,
    )


def _field_fruit(f: FruitSpec, cat: dict, cfg: dict, rng: np.random.Generator) -> FruitSpec:
    """The fruit as the field profile has it: size, mass, pad friction and an irregular shape
    drawn per instance (cfg: realism.yaml's fruit entry of the kind), over the nominal fruit's colour and orientation."""
    f.pad_friction = float(rng.uniform(*cat["pad_friction"]))
    if f.kind == "banana":
        length, width, thickness = (clipped_normal(rng, cfg[k]) for k in ("length", "width", "thickness"))
        f.size = [length, width, float(rng.uniform(*cat["curvature"]))]
        f.mass = clipped_normal(rng, cfg["mass"])
        f.shape = {"thickness": thickness, "ridges": int(cfg["ridges"]), "phase": float(rng.uniform(0, 2 * np.pi))}
        return f
    d = clipped_normal(rng, cfg["diameter"])
    ratio = clipped_normal(rng, cfg["height_ratio"])
    a = d / 2.0 * float(rng.uniform(0.97, 1.03))
    nominal_volume = (np.mean(cat["diameter"]) / 2.0) ** 3 * np.mean(cat["height_ratio"])
    f.size = [a, d / 2.0, d / 2.0 * ratio]
    f.mass = f.mass * float(a * (d / 2.0) * (d / 2.0 * ratio) / nominal_volume)  # the nominal density
    f.shape = {
        "lobes_k": int(cfg["lobes"]["k"]),
        "lobe_amplitude": float(rng.uniform(0, cfg["lobes"]["amplitude"])),
        "lobe_phase": float(rng.uniform(0, 2 * np.pi)),
        "flat_poles": float(rng.uniform(0, cfg["flat_poles"])),
        "pointed_poles": float(rng.uniform(0, cfg.get("pointed_poles", 0.0))),
    }
    return f


def _add_defects(f: FruitSpec, cfg: dict | None, rng: np.random.Generator | None) -> None:
    if not cfg:
        return
    defects, colours = draw_defects(cfg, f.colour, rng)
    f.defects = [dict(d.to_dict(), rgb=c) for d, c in zip(defects, colours)]


def sample_scene(fruit: str, count: int, seed: int, layout: str = "random", realism: str = "nominal") -> SceneSpec:
    """The scene of (fruit, count, seed). layout "walls" drops every fruit against one of the
    four walls (the case where the thesis lost clearance, its figure 5.1); "corners" into one of
    the four corners (where the hand cannot reach round a fruit: the loop's nudges); "random" anywhere;
    "tray_full" is "random" with one more fruit of the kind already in every tray cell (the
    crate's fruit come first, as in "random" with the same seed); "tray_one_free" the same with
    the tray's last fruit cell left free (the loop fills it and calls the tray full); "heap" drops them all within
    HEAP_SPREAD of one point, so they land on each other (touching, overlapping bananas)."""
    if layout not in LAYOUTS:
        raise ValueError(f"unknown layout '{layout}'; known: {', '.join(LAYOUTS)}")
    if fruit not in FRUIT_KINDS:
        raise ValueError(f"unknown fruit kind '{fruit}'; known: {', '.join(FRUIT_KINDS)}")
    if not 0 <= count <= 40:
        raise ValueError(f"count must be within [0, 40], got {count}")
    if seed < 0:
        raise ValueError("seed must be non-negative")
    field = check_realism(realism) == "field"
    rng = _rng(fruit, count, seed)
    shapes = field_rng("fruit", fruit, count, seed) if field else None
    shape_cfg = load_realism()["fruit"][fruit] if field else None
    # Skin defects of graded kinds, from a stream of their own: the rest of the field scene
    # draws as it did before they existed.
    defect_cfg = load_realism().get("defects", {}).get(fruit) if field else None
    blemishes = field_rng("defects", fruit, count, seed) if defect_cfg else None
    cat = load_fruit_catalogue()[fruit]
    spec = SceneSpec(fruit=fruit, count=count, seed=seed, layout=layout, realism=realism)
    box = crate()
    lo, hi = box.inner_bounds()
    placed: list[FruitSpec] = []
    for i in range(count):
        f = _sample_fruit(i, fruit, cat, rng)
        if field:
            f = _field_fruit(f, cat, shape_cfg, shapes)
            _add_defects(f, defect_cfg, blemishes)
        # Drop positions: random x, y inside the crate, stacked upward without overlap.
        half_extent = f.half_extent
        margin_xy = np.minimum(half_extent[:2], (hi[:2] - lo[:2]) / 2.0 - 1e-3)
        z = lo[2] + half_extent[2] + 0.005
        wall = int(rng.integers(4)) if layout == "walls" else -1
        corner = int(rng.integers(4)) if layout == "corners" else -1
        if layout == "heap" and i == 0:
            heap = [rng.uniform(lo[k] + margin_xy[k], hi[k] - margin_xy[k]) for k in (0, 1)]
        for _ in range(400):
            p = np.array(
                [
                    rng.uniform(lo[0] + margin_xy[0], hi[0] - margin_xy[0]),
                    rng.uniform(lo[1] + margin_xy[1], hi[1] - margin_xy[1]),
                    z,
                ]
            )
            if wall >= 0:  # against the wall: x (walls 0, 1) or y (walls 2, 3) at its limit
                axis, side = divmod(wall, 2)
                p[axis] = hi[axis] - margin_xy[axis] - 1e-3 if side else lo[axis] + margin_xy[axis] + 1e-3
            if layout == "heap":
                p[:2] = [
                    np.clip(
                        heap[k] + rng.uniform(-HEAP_SPREAD, HEAP_SPREAD), lo[k] + margin_xy[k], hi[k] - margin_xy[k]
                    )
                    for k in (0, 1)
                ]
            if corner >= 0:  # both x and y at a limit
                for axis, side in enumerate(divmod(corner, 2)):
                    p[axis] = hi[axis] - margin_xy[axis] - 1e-3 if side else lo[axis] + margin_xy[axis] + 1e-3
            if not any(_overlap(p, f, o) for o in placed):
                break
            z += 0.005
        f.drop_pos = [float(v) for v in p]
        placed.append(f)
    if layout in ("tray_full", "tray_one_free"):
        t = tray()
        cells = t.fruit_cells()
        for row, col in cells if layout == "tray_full" else cells[:-1]:
            f = _sample_fruit(len(placed), fruit, cat, rng)
            if field:
                f = _field_fruit(f, cat, shape_cfg, shapes)
                _add_defects(f, defect_cfg, blemishes)
            centre = t.cell_center_world(row, col)
            f.drop_pos = [float(centre[0]), float(centre[1]), float(t.top_z + f.half_extent[2] + 0.01)]
            placed.append(f)
    spec.fruits = placed
    d = rng.normal(size=3)
    d[2] = -abs(d[2]) - 1.0
    spec.light = LightSpec(
        direction=[float(v) for v in d / np.linalg.norm(d)],
        diffuse=float(rng.uniform(0.5, 0.8)),
        ambient=float(rng.uniform(0.25, 0.45)),
    )
    if field:
        direction, diffuse, ambient = draw_light(fruit, count, seed)
        spec.light = LightSpec([float(v) for v in direction], diffuse, ambient)
    return spec
