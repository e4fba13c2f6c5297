#pragma once
// KDL <-> Eigen and frame helpers, for the core's sources (not installed).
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

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// Pose and geometric Jacobian (linear; angular, base frame) of frame * tool from those of
// the frame: the reference point moves to the tool's origin, v' = v + w x r.
template <typename JacobianT>
void applyTool(const Eigen::Isometry3d& tool, Eigen::Isometry3d& pose, JacobianT& jac) {
  if (tool.matrix().isIdentity(0.0)) return;
  const Eigen::Vector3d origin = pose.translation();
  pose = pose * tool;
  jac.template topRows<3>() -= skew(pose.translation() - origin) * jac.template bottomRows<3>();
}

}  // namespace fruitpack::detail
