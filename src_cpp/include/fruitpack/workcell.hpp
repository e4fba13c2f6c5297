#pragma once

#include <vector>

#include "fruitpack/arm_collision.hpp"

namespace fruitpack {

// The workcell's rigid furniture, as fruitpack_description/config/workcell.yaml gives it.
struct WorkcellGeometry {
  Eigen::Vector3d table_center = Eigen::Vector3d::Zero(), table_size = Eigen::Vector3d::Zero();
  Eigen::Vector2d crate_center = Eigen::Vector2d::Zero();
  Eigen::Vector3d crate_inner_size = Eigen::Vector3d::Zero();
  double crate_wall = 0.0, crate_floor = 0.0;
  // rad about z through crate_center: 0 in workcell.yaml (a crate in its fixture); a crate put
  // back by hand and measured (fruitpack.vision.crate_pose) stands turned.
  double crate_yaw = 0.0;
  // Where the crate may lie off its pose (a crate pushed into a fixture): translation along x
  // and y, m, and yaw, rad. Only keepOutBoxes reads them.
  double crate_position_tolerance = 0.0, crate_yaw_tolerance = 0.0;
  Eigen::Vector2d tray_center = Eigen::Vector2d::Zero();
  double tray_yaw = 0.0;
  int tray_rows = 0, tray_cols = 0;
  double tray_pitch = 0.0, tray_plate = 0.0, tray_rim_height = 0.0;
  // The reject bin beside the tray (issue 33): an open box, axis-aligned; a zero inner size: none.
  Eigen::Vector2d reject_center = Eigen::Vector2d::Zero();
  Eigen::Vector3d reject_inner_size = Eigen::Vector3d::Zero();
  double reject_wall = 0.0, reject_floor = 0.0;
};

// The boxes the simulation builds and the planner checks against: table, crate floor and
// four walls, the tray as one block of its footprint up to the top of its rims (the inside
// of a cell is for fruit, not fingers), and the reject bin's floor and walls where there is
// one. The one derivation of these boxes.
std::vector<WorldBox> workcellBoxes(const WorkcellGeometry& g);

// The height the planner's via points keep the TCP at (MotionOptions::clearance_height): the
// crate's rim plus `above_rim` (motion.clearance_above_rim). The one derivation.
double clearanceHeight(const WorkcellGeometry& g, double above_rim);

// How far a crate wall may lie off its nominal place within the placement tolerances: the
// translation plus the yaw's swing at the crate's outer corner.
double crateWallTolerance(const WorkcellGeometry& g);

// The boxes the grasp filter keeps the gripper out of: workcellBoxes with each crate wall
// grown by crateWallTolerance on every side, so that a hand clear of these at the grasp and on
// its approach is clear of the crate wherever the fixture left it (the pipeline does not
// measure the crate). The planner checks the arm against workcellBoxes: its transfers clear
// the rims by motion.clearance_above_rim.
std::vector<WorldBox> keepOutBoxes(const WorkcellGeometry& g);

}  // namespace fruitpack
