#include "fruitpack/workcell.hpp"

#include <cmath>

namespace fruitpack {

namespace {
WorldBox box(const std::string& name, const Eigen::Vector3d& center, const Eigen::Vector3d& size, double yaw = 0.0) {
  WorldBox b;
  b.name = name;
  b.pose = Eigen::Isometry3d::Identity();
  b.pose.translation() = center;
  b.pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  b.half_size = size / 2.0;
  return b;
}
}  // namespace

namespace {
std::vector<WorldBox> boxes(const WorkcellGeometry& g, double wall_margin) {
  std::vector<WorldBox> out;
  out.push_back(box("table", g.table_center, g.table_size));
  const double ix = g.crate_inner_size.x(), iy = g.crate_inner_size.y(), iz = g.crate_inner_size.z();
  const double w = g.crate_wall, zc = g.crate_floor + iz / 2.0, m = 2.0 * wall_margin;
  // each part placed in the crate's own axes, then turned with it about its centre
  const Eigen::Rotation2Dd turn(g.crate_yaw);
  auto crate_part = [&](const std::string& name, double x, double y, double z, const Eigen::Vector3d& size) {
    const Eigen::Vector2d c = g.crate_center + turn * Eigen::Vector2d(x, y);
    out.push_back(box(name, {c.x(), c.y(), z}, size, g.crate_yaw));
  };
  crate_part("crate/floor", 0.0, 0.0, g.crate_floor / 2.0, {ix + 2 * w, iy + 2 * w, g.crate_floor});
  crate_part("crate/wall_xmin", -ix / 2 - w / 2, 0.0, zc, {w + m, iy + 2 * w + m, iz});
  crate_part("crate/wall_xmax", ix / 2 + w / 2, 0.0, zc, {w + m, iy + 2 * w + m, iz});
  crate_part("crate/wall_ymin", 0.0, -iy / 2 - w / 2, zc, {ix + m, w + m, iz});
  crate_part("crate/wall_ymax", 0.0, iy / 2 + w / 2, zc, {ix + m, w + m, iz});
  const double height = g.tray_plate + g.tray_rim_height;
  out.push_back(box("tray", {g.tray_center.x(), g.tray_center.y(), height / 2.0},
                    {g.tray_cols * g.tray_pitch, g.tray_rows * g.tray_pitch, height}, g.tray_yaw));
  if (g.reject_inner_size.minCoeff() > 0.0) {
    const double bx = g.reject_inner_size.x(), by = g.reject_inner_size.y(), bz = g.reject_inner_size.z();
    const double bw = g.reject_wall, bf = g.reject_floor, bzc = bf + bz / 2.0;
    const Eigen::Vector2d c = g.reject_center;
    out.push_back(box("reject_bin/floor", {c.x(), c.y(), bf / 2.0}, {bx + 2 * bw, by + 2 * bw, bf}));
    out.push_back(box("reject_bin/wall_xmin", {c.x() - bx / 2 - bw / 2, c.y(), bzc}, {bw, by + 2 * bw, bz}));
    out.push_back(box("reject_bin/wall_xmax", {c.x() + bx / 2 + bw / 2, c.y(), bzc}, {bw, by + 2 * bw, bz}));
    out.push_back(box("reject_bin/wall_ymin", {c.x(), c.y() - by / 2 - bw / 2, bzc}, {bx, bw, bz}));
    out.push_back(box("reject_bin/wall_ymax", {c.x(), c.y() + by / 2 + bw / 2, bzc}, {bx, bw, bz}));
  }
  return out;
}
}  // namespace

std::vector<WorldBox> workcellBoxes(const WorkcellGeometry& g) { return boxes(g, 0.0); }

double clearanceHeight(const WorkcellGeometry& g, double above_rim) {
  return g.crate_floor + g.crate_inner_size.z() + above_rim;
}

double crateWallTolerance(const WorkcellGeometry& g) {
  const double half_diagonal =
      0.5 * std::hypot(g.crate_inner_size.x() + 2 * g.crate_wall, g.crate_inner_size.y() + 2 * g.crate_wall);
  return g.crate_position_tolerance + half_diagonal * std::sin(g.crate_yaw_tolerance);
}

std::vector<WorldBox> keepOutBoxes(const WorkcellGeometry& g) { return boxes(g, crateWallTolerance(g)); }

}  // namespace fruitpack
