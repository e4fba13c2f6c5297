"""The robot cell's part in grading (loop.grading, issue 33), a mixin of RobotCell: the held fruit
carried to the inspection station and graded from the crate view its grasp came from and one
trigger of the station's cameras; the way to the reject bin; a fruit that can go nowhere carried
back over the crate."""

from __future__ import annotations

import numpy as np

from fruitpack.grading.held import centre_from_cloud
from fruitpack.loop import io
from fruitpack.loop.arm import TCP_FRAME
from fruitpack.loop.carry import over_crate
from fruitpack.loop.cell import Grasp, Inspection
from fruitpack.loop.cell_plan import CellPlan
from fruitpack.loop.errors import SlipInCarry, StepFailed
from fruitpack.loop.settings import release_poses
from fruitpack.robot.transforms import rotation_angle_between
from fruitpack.workcell import R_STATION


class CellGrading:
    @property
    def carry_from(self) -> np.ndarray:
        """Where the next carry of the held fruit starts: the grasp, or the station once it is there."""
        return self.grasp_world if self.carry_start is None else self.carry_start

    def _station_poses(self) -> list[np.ndarray]:
        """TCP poses at the station, the nearer turn to the grasp's first: the fruit's centre at
        the hold point, approach down, fingers closing along world y (the cameras look at the
        sides they leave free), and the same turned half round (the fingers swapped)."""
        out = []
        for R in (R_STATION, np.diag([-1.0, -1.0, 1.0]) @ R_STATION):
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R, self.g.hold_point
            out.append(T)
        R_grasp = self.grasp_world[:3, :3]
        return sorted(out, key=lambda T: rotation_angle_between(R_grasp, T[:3, :3]))

    def inspect(self, grasp: Grasp) -> Inspection:
        if self.g.hold_point is None:
            raise NotImplementedError
        if self.carry_start is None:  # (a step run again after an outage finds the fruit there)
            self._carry_to_station()
        T_hold = self.carry_start
        station = self.io.trigger_station()
        width = self.io.finger_width()
        radius = 0.5 * (width if width is not None else self.opening)
        crate_obs, centre = None, None
        if self.grasp_view is not None:
            obs, seg, target = self.grasp_view
            centre = centre_from_cloud(obs.points, obs.K, seg.instances, target, radius, obs.T_world_camera)
            crate_obs = obs if centre is not None else None
        return self.io.grade_fruit(crate_obs, centre, self.grasp_world, station, T_hold, radius)

    def _carry_to_station(self) -> None:
        first_reason = None
        for T_hold in self._station_poses():
            res = self.plan(io.DISPOSE, [self.grasp_world, T_hold], opening=self.carry_opening())
            if res.feasible:
                break
            first_reason = first_reason or res.reason
        else:
            raise StepFailed(f"the inspection station is not reachable: {first_reason}")
        self.release_world = T_hold  # the carry's watch ends there; a failure returns from there
        self.execute(CellPlan("dispose", res))
        if not self.still_held():
            raise SlipInCarry("the fruit fell on the way to the inspection", held=False)
        try:
            T_hold = self.settled_pose(TCP_FRAME)  # where the cameras see it (the plan's end within its error)
        except LookupError:
            pass
        self.carry_start = T_hold

    def plan_reject(self):
        if self.g.reject_bin is None:
            raise StepFailed("no reject bin in the workcell (workcell.yaml reject_bin)")
        lo, hi = self.g.reject_bin
        width = self.io.finger_width()
        # let go just over the bin's rim, in its middle: the fruit falls the bin's depth at most
        # onto the fruit already there (a reject needs no careful release)
        centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2]])
        height = 0.5 * (width if width is not None else self.g.max_opening) + self.s.release_gap
        start = self.carry_from
        first_reason = None
        for release in release_poses(centre, start, height):
            res = self.plan(io.DISPOSE, [start, release], opening=self.carry_opening())
            if res.feasible:
                self.release_world = release
                return CellPlan("dispose", res)
            first_reason = first_reason or res.reason
        raise StepFailed(f"the reject bin is not reachable: {first_reason}")

    def put_back(self) -> None:
        start = self.settled_pose(TCP_FRAME)
        over = over_crate(self, start)
        res = self.plan(io.DISPOSE, [start, over], opening=self.carry_opening())
        if not res.feasible:
            raise StepFailed(f"the way back over the crate is infeasible: {res.reason}")
        self.release_world = over
        self._execute(CellPlan("dispose", res))
