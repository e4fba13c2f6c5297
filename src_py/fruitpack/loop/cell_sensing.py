"""What a RobotCell perceives: frames after a motion, segmentation, the tray grid, grasps (from
the look's views merged once a second view is taken) and next-best-view choices. A mixin of
RobotCell, on its `io`, settings `s`, geometry `g`, `motion_end`, `go_to_view` and the grid
and view state it keeps."""

from __future__ import annotations

import dataclasses
import logging
import re

import numpy as np

from fruitpack.grasping.detection import by_exposure
from fruitpack.loop import io
from fruitpack.loop.cell import Grasp, ViewPick
from fruitpack.loop.errors import NothingGraspable, StepFailed
from fruitpack.vision.crate_pose import measure_crate

log = logging.getLogger("fruitpack.loop")

# A crate measured this close to the pose in force is left as it is (the measurement's own error).
CRATE_MOVED_M = 0.002
CRATE_MOVED_DEG = 0.2
# The detector's answers that mean it worked and found nothing to grasp (not a fault).
NOTHING_FOUND = re.compile(r"found no fruit|no grasp|has a grasp|cloud points")


class CellSensing:
    # ------------------------------------------------------------ sensing
    def capture(self) -> io.Observation:
        return self.io.frames_after(self.motion_end)

    def segment(self, obs: io.Observation) -> io.Segmentation:
        seg = self.io.segment(obs)
        if not seg.scores:
            raise NothingGraspable("no fruit segmented")
        return seg

    def detect_grid(self, obs) -> list[int]:
        if self.grid is None:
            self.grid = self._observe_grid()
        return [cell for cell, _ in self.grid]

    def _grid_look(self) -> tuple[io.GridView, list[tuple[int, int]]]:
        """One look from the grid view (the arm goes there) and the tray's fruit cells, which it
        must show, one cell pose each."""
        self.go_to_view(self.s.grid_view)
        seen = self.io.grid_after(self.motion_end)
        cells = self.g.tray.fruit_cells()
        if len(seen.cell_poses) != len(cells):
            raise StepFailed(f"grid has {len(seen.cell_poses)} cell poses, the tray {len(cells)} fruit cells")
        return seen, cells

    def _observe_grid(self):
        """Free cells, row-major, from the grid view (the arm goes there, and back to the crate
        view through the next plan)."""
        seen, cells = self._grid_look()
        t = self.g.tray
        self.all_cells = {r * t.cols + c: seen.T_world_camera @ T for (r, c), T in zip(cells, seen.cell_poses)}
        out = [(r * t.cols + c, self.all_cells[r * t.cols + c]) for r, c in cells if seen.free[r, c]]
        self.filled = set(self.all_cells) - {cell for cell, _ in out}
        log.info("grid seen, %d free cells", len(out))
        self.io.show_cells(self.all_cells, self.filled)
        return out

    # ------------------------------------------------------------ a shift's waits
    def new_tray_seen(self) -> bool:
        """After the poll period, one look from the grid view (frames taken after now, so not
        before a swap): a tray whose every fruit cell is free is a new one, and the next
        detect_grid measures its cells afresh. No grid seen (a tray being swapped) is no."""
        self.io.sleep(self.s.wait_poll_s)
        self.go_to_view(self.s.grid_view)
        try:
            seen = self.io.grid_after(max(self.motion_end, self.io.now()))
        except StepFailed as e:
            log.info("waiting for a new tray: no grid seen (%s)", e)
            return False
        cells = self.g.tray.fruit_cells()
        if len(seen.cell_poses) != len(cells) or not all(seen.free[r, c] for r, c in cells):
            return False
        self.grid, self.filled, self.all_cells = None, set(), {}
        return True

    def fruit_seen(self) -> int:
        """After the poll period, one look from the first view: the fruit segmented there."""
        self.io.sleep(self.s.wait_poll_s)
        self.go_to_view(self.views[0])
        obs = self.io.frames_after(max(self.motion_end, self.io.now()))
        return len(self.io.segment(obs).scores)

    def check_tray(self, placed: set[int]) -> tuple[set[int], set[int]]:
        """One look from the grid view at the tray's occupancy against the cells full at the
        first look and those placed into; the cells' poses stay the first look's (the tray has
        not moved)."""
        seen, cells = self._grid_look()
        t = self.g.tray
        occupied = {r * t.cols + c for r, c in cells if not seen.free[r, c]}
        believed = self.filled | set(placed)
        emptied, taken = believed - occupied, occupied - believed
        self.filled = occupied
        self.grid = [(cell, T) for cell, T in sorted(self.all_cells.items()) if cell not in self.filled]
        self.io.show_cells(self.all_cells, self.filled)
        return emptied, taken

    def crate_refilled(self) -> str:
        """The crate measured from the first view's cloud (vision.crate_pose); a pose off the one
        in force by more than CRATE_MOVED_M or CRATE_MOVED_DEG is taken (the put-back, nudges,
        and through the cell's IO the planner and the grasp filter). A crate not found keeps
        the pose in force: the step fails and says so."""
        self.go_to_view(self.views[0])
        obs = self.io.frames_after(max(self.motion_end, self.io.now()))
        T = obs.T_world_camera
        try:
            fit = measure_crate(obs.points @ T[:3, :3].T + T[:3, 3], self.g.crate)
        except ValueError as err:
            raise StepFailed(f"the crate was not measured ({err}); its pose in force stays") from None
        dx, dy, _ = fit.offset_from(self.g.crate)
        yaw_deg = float(np.degrees(fit.yaw))  # about workcell.yaml's axes, as the search was
        dyaw = yaw_deg - self.crate_yaw_deg
        note = f"the crate measured {1e3 * dx:+.1f} mm, {1e3 * dy:+.1f} mm, {dyaw:+.2f} deg from where it was"
        if np.hypot(dx, dy) < CRATE_MOVED_M and abs(dyaw) < CRATE_MOVED_DEG:
            return note + ": kept"
        self.g = dataclasses.replace(self.g, crate=dataclasses.replace(self.g.crate, center_xy=fit.center_xy.copy()))
        self.crate_yaw_deg = yaw_deg
        self.io.crate_moved(fit.center_xy, yaw_deg)
        log.info("%s: taken", note)
        return note + ": taken"

    def mark_placed(self, cell: int):
        self.filled.add(cell)
        self.io.show_cells(self.all_cells, self.filled)

    # ------------------------------------------------------------ grasping
    def begin_look(self) -> None:
        self._fuse_first = True

    def _fused(self, obs: io.Observation, seg: io.Segmentation) -> io.FusedView | None:
        """This view added to the cycle's fused cloud; from the second view on, the fused cloud
        when it shows the target (the first view's most exposed fruit, the one next-best-view
        looks for). A failed fusion leaves this view's cloud alone."""
        if not self.s.fuse_views:
            return None
        first = self._fuse_first
        # The look's first view names the target (its most exposed fruit); later ones find it.
        order = by_exposure(seg.instances) if first else []
        try:
            fused = self.io.fuse_views(obs, seg, order[0] if order else 0, first)
        except StepFailed as e:
            log.warning("view fusion failed (%s): this view's cloud alone", e)
            return None
        self._fuse_first = False
        return fused if fused.views >= 2 and fused.target else None

    def grasps(self, obs: io.Observation, seg: io.Segmentation) -> list[Grasp]:
        fused = self._fused(obs, seg)
        res = self.io.detect_grasps(obs, seg, fused) if fused is not None else None
        if res is not None and not res.success:
            log.info("no grasp on the fused target %d (%s): this view's cloud", fused.target, res.message)
        if res is None or not res.success:
            res = self.io.detect_grasps(obs, seg)
        if not res.success:
            raise (NothingGraspable if NOTHING_FOUND.search(res.message) else StepFailed)(f"no grasp: {res.message}")
        T = obs.T_world_camera
        # the inspection's crate view of the fruit grasped (a fused target's id is this view's)
        self.grasp_view = (obs, seg, int(res.target))
        out = []
        for pose, score, width in zip(res.poses, res.scores, res.widths):
            T_grasp = T @ pose
            out.append(Grasp(int(res.target), float(score), (T_grasp, float(width)), T_grasp[:3, 3]))
        if not out and res.best is not None:
            T_grasp = T @ res.best[0]
            out.append(Grasp(int(res.target), 1.0, (T_grasp, float(res.best[1])), T_grasp[:3, 3]))
        return out

    def next_view(self, obs: io.Observation, seg: io.Segmentation, visited) -> ViewPick | None:
        """next_best_view's choice for the most exposed fruit of this view (none segmented: no
        target, the next candidate in its list); the fused cloud starts anew with a cycle."""
        order = by_exposure(seg.instances)
        pick, pose = self.io.next_best_view(obs, seg, order[0] if order else 0, list(visited), len(visited) == 1)
        if pick is None:
            return None
        self.nbv_poses[pick.view] = pose
        log.info("next-best-view %s (%s)", pick.view, pick.reason)
        return pick
