#!/usr/bin/env python3
"""How far a fruit let go exactly over a cell's centre rolls on the tray's flat cell floor: the
floor under any placement error the loop can reach in the simulation (issue 32's note).

Each fruit of a settled field scene is set 5 mm over the centre of a cell of its scene's true
tray, at rest, and the tray is left to settle for 3 s; the error is the fruit's centre from the
cell's centre in the tray's plane (sim truth, as the shift's accounting measures it). Two ways of
letting go:
- tilt: the fruit in its shape's upright pose turned by a tilt (deg) about a horizontal axis, as
  a hand that grasped along a tilted approach and lets go straight down turns it;
- crate: the fruit in the pose it lay in after the crate settled, as a hand that kept the
  grasp's orientation all the way would let it go.

    python tools/release_roll_study.py --fruit apple --seeds 100 101 102 --json
"""

import argparse
import json
import sys

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from fruitpack.sim.runner import SimRunner

SETTLE_STEPS = 3000  # 3 s at the sim's 1 ms step
GAP = 0.005  # m between the fruit's lowest extent and the plate


def drop_on_cells(runner: SimRunner, quats_wxyz) -> np.ndarray:
    """Errors (n, 2) in mm of fruit i let go over cell i (as many as there are cells)."""
    w = runner.world
    t = w.cell.true_tray()
    cells = t.fruit_cells()
    n = min(len(cells), len(w.fruit_body_ids))
    for i, body in enumerate(w.fruit_body_ids):
        jnt = w.model.body_jntadr[body]
        adr, dof = w.model.jnt_qposadr[jnt], w.model.jnt_dofadr[jnt]
        if i >= n:  # no cell for it: out of the way
            w.data.qpos[adr : adr + 3] = [2.0 + i, 2.0, 0.1]
            continue
        c = t.cell_center_world(*cells[i])
        lift = max(w.scene.fruits[i].half_extent) + GAP  # the cell centre is on the plate's top
        w.data.qpos[adr : adr + 7] = [c[0], c[1], c[2] + lift, *quats_wxyz[i]]
        w.data.qvel[dof : dof + 6] = 0.0
    mujoco.mj_forward(w.model, w.data)
    for _ in range(SETTLE_STEPS):
        mujoco.mj_step(w.model, w.data)
    R = t.rotation()
    out = [(R.T @ (w.data.xpos[w.fruit_body_ids[i]] - t.cell_center_world(*cells[i])))[:2] for i in range(n)]
    return 1e3 * np.array(out)


def figures(errors: np.ndarray) -> dict:
    e = np.linalg.norm(errors, axis=1)
    return {
        "fruit": len(e),
        "median_mm": round(float(np.median(e)), 1),
        "p90_mm": round(float(np.percentile(e, 90)), 1),
        "share_within_5mm": round(float(np.mean(e <= 5.0)), 2),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fruit", default="apple")
    ap.add_argument("--count", type=int, default=15)
    ap.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102])
    ap.add_argument("--tilts", type=float, nargs="+", default=[0, 10, 20, 30, 45])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    result = {"fruit": args.fruit, "seeds": args.seeds, "tilt": {}, "crate": None}
    crate = []
    for tilt in args.tilts:
        errs = []
        for seed in args.seeds:
            r = SimRunner(args.fruit, args.count, seed, realism="field")
            try:
                if tilt == args.tilts[0]:  # the crate's rest poses, once per scene
                    rest = [r.world.data.xquat[b].copy() for b in r.world.fruit_body_ids]
                    crate.append(drop_on_cells(r, rest))
                    r.close()
                    r = SimRunner(args.fruit, args.count, seed, realism="field")
                quats = []
                for i in range(len(r.world.fruit_body_ids)):
                    az = np.radians(37.0 * i + 11.0 * seed)  # the tilt's axis, spread over the fruit
                    q = Rotation.from_rotvec(np.radians(tilt) * np.array([np.cos(az), np.sin(az), 0.0])).as_quat()
                    quats.append([q[3], q[0], q[1], q[2]])
                errs.append(drop_on_cells(r, quats))
            finally:
                r.close()
        result["tilt"][f"{tilt:g}"] = figures(np.vstack(errs))
        print(f"tilt {tilt:g} deg: {result['tilt'][f'{tilt:g}']}", file=sys.stderr)
    result["crate"] = figures(np.vstack(crate))
    print(f"crate poses: {result['crate']}", file=sys.stderr)
    if args.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
