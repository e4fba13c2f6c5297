#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "fruitpack/arm_collision.hpp"

namespace fruitpack {

// An axis-aligned box in the hand's frame (centre and full size), as gripper.yaml gives it.
struct HandBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};

// The gripper as fruitpack_description/config/gripper.yaml describes it (panda_hand frame:
// z = approach, fingers close along y).
struct GripperGeometry {
  double max_opening = 0.08;
  double finger_mount_z = 0.0584;
  double finger_length = 0.065, finger_width = 0.022, finger_thickness = 0.010;
  double pad_thickness = 0.008, pad_length = 0.040;
  HandBox hand_box, camera_housing;
  // panda_hand -> panda_hand_tcp along z: the centre of the pads' contact patch.
  double tcpZ() const { return finger_mount_z + finger_length - pad_length / 2.0; }
};

// The scorer's boxes in the grasp (panda_hand_tcp) frame at a finger opening: the body (hand,
// camera housing), the two fingers (rigid part and pad as one block each) and the closing
// region between the pads. The one derivation of these boxes.
struct GripperBoxes {
  std::vector<HandBox> body;
  std::vector<HandBox> fingers;
  HandBox closing;
};
GripperBoxes gripperBoxes(const GripperGeometry& g, double opening);

struct GraspCollisionCounts {
  int body = 0;        // scene points inside the hand or the camera housing
  int finger = 0;      // scene points inside a finger
  int collateral = 0;  // points between the pads that are not the target's
};

// A cloud indexed in a uniform grid of `cell_size` cubes (non-finite points left out), built once
// and scored against many candidate sets: a detection scores, deepens and rescores on one cloud.
class ScoringCloud {
 public:
  ScoringCloud(std::vector<Eigen::Vector3f> points, double cell_size);
  const std::vector<Eigen::Vector3f>& points() const { return points_; }
  std::size_t size() const { return points_.size(); }

  // Calls fn(point index) for every point in the cells overlapping [lo, hi].
  template <typename Fn>
  void forEachIn(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, Fn&& fn) const {
    const std::int64_t x0 = cellOf(lo.x()), x1 = cellOf(hi.x()), y0 = cellOf(lo.y()), y1 = cellOf(hi.y());
    const std::int64_t z0 = cellOf(lo.z()), z1 = cellOf(hi.z());
    for (std::int64_t x = x0; x <= x1; ++x)
      for (std::int64_t y = y0; y <= y1; ++y)
        for (std::int64_t z = z0; z <= z1; ++z) {
          const auto it = cells_.find(key(x, y, z));
          if (it == cells_.end()) continue;
          for (std::size_t k = it->second.first; k < it->second.second; ++k) fn(order_[k]);
        }
  }

 private:
  std::int64_t cellOf(double v) const;
  static std::int64_t key(std::int64_t x, std::int64_t y, std::int64_t z);
  std::vector<Eigen::Vector3f> points_;
  double inv_;
  std::vector<std::uint32_t> order_;
  std::unordered_map<std::int64_t, std::pair<std::size_t, std::size_t>> cells_;
};

// Counts scene points in the gripper's boxes for many grasp candidates (thesis 3.3). The
// cloud is indexed once in a uniform grid (ScoringCloud); each box visits only the grid cells under its
// bounding box, so the cost follows the points near the gripper, not the whole cloud.
class GripperCollisionScorer {
 public:
  explicit GripperCollisionScorer(GripperGeometry geometry, double cell_size = 0.02);
  const GripperGeometry& geometry() const { return geometry_; }

  // grasps: panda_hand_tcp poses in the cloud's frame; openings: each candidate's finger
  // opening in m (clamped to [0, max_opening]); target: per point, non-zero = the target's
  // segment (empty = no point is the target). Throws std::invalid_argument on size mismatch.
  std::vector<GraspCollisionCounts> score(const std::vector<Eigen::Isometry3d>& grasps,
                                          const std::vector<double>& openings,
                                          const std::vector<Eigen::Vector3f>& points,
                                          const std::vector<std::uint8_t>& target) const;
  // The same on a cloud indexed beforehand (any cell size).
  std::vector<GraspCollisionCounts> score(const std::vector<Eigen::Isometry3d>& grasps,
                                          const std::vector<double>& openings, const ScoringCloud& cloud,
                                          const std::vector<std::uint8_t>& target) const;
  double cellSize() const { return cell_size_; }

 private:
  GripperGeometry geometry_;
  double cell_size_;
};

// For each grasp (panda_hand_tcp in world): whether the gripper's body or fingers overlap a
// workcell box at the grasp or on the straight approach to it from `approach` metres back
// along the grasp's z (checked at `samples` evenly spaced poses, grasp and pre-grasp included).
// The cloud sees the crate walls only from where the camera was; these boxes are known.
std::vector<std::uint8_t> gripperHitsWorkcell(const GripperGeometry& g, const std::vector<Eigen::Isometry3d>& grasps,
                                              const std::vector<double>& openings, const std::vector<WorldBox>& world,
                                              double approach, int samples = 3, double margin = 0.0);

}  // namespace fruitpack
