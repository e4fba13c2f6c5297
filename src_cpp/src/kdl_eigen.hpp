#pragma once
// KDL <-> Eigen, for the core's sources (not installed).
#include <Eigen/Geometry>
#include <kdl/frames.hpp>

namespace fruitpack::detail {

inline Eigen::Isometry3d toEigen(const KDL::Frame& frame) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    pose.translation()[r] = frame.p[r];
    for (int c = 0; c < 3; ++c) pose.linear()(r, c) = frame.M(r, c);
  }
  return pose;
}

}  // namespace fruitpack::detail
