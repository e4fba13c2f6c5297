#!/usr/bin/env python3
"""How much of a crate any grasp method could clear, for a crate size: the bound behind
workcell.yaml's crate (issue 7's note).

For a settled scene, repeatedly take the highest fruit that has at least one grasp, among
about 1300 sampled about its true centre (approach tilted 0 to 45 degrees, 12 azimuths,
12 rolls, 3 depths), whose hand and fingers miss the crate, table and tray on the approach
(`gripper_hits_workcell`) and whose hand body misses the other fruit (the true spheres);
take it out and let the rest settle. Reachability and the fingers touching neighbours are
ignored, so this is an upper bound.

    python tools/crate_reach_study.py --inner 0.36 0.27 0.10 --seeds 7 11 12
"""

import argparse

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--inner", type=float, nargs=3, help="crate inner size x y z (m); default workcell.yaml's")
    ap.add_argument("--seeds", type=int, nargs="+", default=[7, 11, 12])
    ap.add_argument("--fruit", default="apple")
    ap.add_argument("--count", type=int, default=15)
    args = ap.parse_args()

    from fruitpack import workcell

    if args.inner:
        workcell.load_workcell()["crate"]["inner_size"] = list(args.inner)  # this process only
    from fruitpack import _core
    from fruitpack.grasping import scoring
    from fruitpack.sim.runner import SimRunner

    geometry = scoring.gripper_geometry()
    scorer = _core.GripperCollisionScorer(geometry)
    boxes = workcell.static_boxes()
    poses_about_origin = _sampled_grasps()
    sphere = np.random.default_rng(0).normal(size=(300, 3))
    sphere /= np.linalg.norm(sphere, axis=1, keepdims=True)

    def clear_grasps(centres, k, radius):
        poses = poses_about_origin.copy()
        poses[:, :3, 3] += centres[k]
        points = np.concatenate([c + radius * sphere for c in centres]).astype(np.float32)
        target = (np.repeat(np.arange(len(centres)), len(sphere)) == k).astype(np.uint8)
        hits = np.array(_core.gripper_hits_workcell(geometry, poses, [0.08] * len(poses), boxes, 0.10, 5), bool)
        body = np.array(scorer.score(poses, [0.08] * len(poses), points, target)).reshape(-1, 3)[:, 0] > 0
        return int(np.count_nonzero(~hits & ~body))

    size = workcell.crate().inner_size
    for seed in args.seeds:
        runner = SimRunner(args.fruit, args.count, seed)
        world = runner.world
        radius = float(np.mean([f.size[1] for f in world.scene.fruits]))
        removed = 0
        while True:
            inside = np.nonzero(world.inside_crate())[0]
            if not len(inside):
                break
            centres = world.fruit_positions()[inside]
            pick = next((k for k in np.argsort(-centres[:, 2]) if clear_grasps(centres, k, radius) > 0), None)
            if pick is None:
                break
            body = world.fruit_body_ids[inside[pick]]
            joint = world.model.body_jntadr[body]
            adr, dof = world.model.jnt_qposadr[joint], world.model.jnt_dofadr[joint]
            world.data.qpos[adr : adr + 3] = [2.0 + 0.2 * removed, 2.0, 0.5]  # far off the table
            world.data.qvel[dof : dof + 6] = 0.0
            mujoco.mj_forward(world.model, world.data)
            for _ in range(400):
                runner.command([0.0] * 7)
                runner.step()
            removed += 1
            print(f"  seed {seed}: {removed} out", flush=True)
        print(
            f"crate {' x '.join(f'{v:.2f}' for v in size)} m, {args.fruit} x {args.count}, seed {seed}: "
            f"clears at most {removed} of {args.count}",
            flush=True,
        )


def _sampled_grasps():
    poses = []
    for tilt in np.radians([0, 15, 30, 45]):
        for azimuth in np.radians(np.arange(0, 360, 30)) if tilt > 0 else [0.0]:
            z = np.array([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth), -np.cos(tilt)])
            base = Rotation.align_vectors([z], [[0.0, 0.0, 1.0]])[0].as_matrix()
            for roll in np.radians(np.arange(0, 180, 15)):
                for depth in (-0.015, -0.0075, 0.0):  # the TCP above the centre, back along the approach
                    T = np.eye(4)
                    T[:3, :3] = base @ Rotation.from_euler("z", roll).as_matrix()
                    T[:3, 3] = depth * z
                    poses.append(T)
    return np.array(poses)


if __name__ == "__main__":
    main()
