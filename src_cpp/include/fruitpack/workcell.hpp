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
  Eigen::Vector2d tray_center = Eigen::Vector2d::Zero();
  double tray_yaw = 0.0;
  int tray_rows = 0, tray_cols = 0;
  double tray_pitch = 0.0, tray_plate = 0.0, tray_rim_height = 0.0;
};

// The boxes the simulation builds and the planner checks against: table, crate floor and
// four walls, and the tray as one block of its footprint up to the top of its rims (the
// inside of a cell is for fruit, not fingers). The one derivation of these boxes.
std::vector<WorldBox> workcellBoxes(const WorkcellGeometry& g);

}  // namespace fruitpack
