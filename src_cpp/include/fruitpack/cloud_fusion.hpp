#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "fruitpack/cloud_registration.hpp"

namespace fruitpack {

// A cloud in the world frame with one label per point (0: scene, 1: the target).
struct LabelledCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> labels;
};

struct CloudFusionOptions {
  double voxel_size = 0.005;  // m: the merged cloud keeps one centroid per voxel (> 0)
  std::size_t max_views = 4;  // views kept; adding one more drops the oldest (>= 1)
  // Radius outlier removal on the merged cloud (PCL's criterion): points of one view that no
  // other point backs up, e.g. flying pixels at depth edges; 0 neighbours = off.
  int outlier_neighbours = 0;
  double outlier_radius = 0.015;   // m
  double label_depth_gate = 0.03;  // m: labelsFromMask's gate (about a fruit's radius)
};

// The clouds of the views of one pick, registered in world, merged by a voxel grid: a voxel is
// the target's when any of its points is (a view that sees the target adds its points; one that
// does not cannot take them away). A pick starts with clear(), so a moved or picked fruit leaves
// no old points behind.
class CloudFusion {
 public:
  explicit CloudFusion(CloudFusionOptions options = {});
  const CloudFusionOptions& options() const { return options_; }

  // One view: points in world and a label per point (empty: all 0). Non-finite points are
  // dropped. Throws std::invalid_argument when the label count differs from the point count.
  void add(std::vector<Eigen::Vector3f> points_world, std::vector<std::uint8_t> labels = {});
  void clear() { views_.clear(); }
  std::size_t views() const { return views_.size(); }

  LabelledCloud fused() const;

 private:
  CloudFusionOptions options_;
  std::deque<LabelledCloud> views_;
};

// Voxel-grid centroids of labelled points; a voxel's label is the largest of its points'.
LabelledCloud voxelCentroids(const LabelledCloud& cloud, double voxel_size);

// Labels of points in a camera's frame from that camera's mask (row-major, k.width x k.height,
// non-zero = the target): 1 where a point projects, in front of the camera, onto the mask and
// lies no deeper than the median depth of the points that do plus `depth_gate` (0: no gate).
// At the silhouette's edge the mask and the depth image disagree by a pixel or so, and what
// lies behind the target there (the crate floor, a fruit below) would otherwise be labelled too.
std::vector<std::uint8_t> labelsFromMask(const std::vector<Eigen::Vector3f>& points_cam, const CameraIntrinsics& k,
                                         const std::uint8_t* mask, double depth_gate = 0.0);

// The instance (row-major k.width x k.height ids, 0 = none) that most of the points (camera
// frame) project onto, if at least `min_points` do; else 0. It finds an earlier view's target
// in a new view's segmentation.
std::uint8_t dominantInstance(const std::vector<Eigen::Vector3f>& points_cam, const CameraIntrinsics& k,
                              const std::uint8_t* instances, std::size_t min_points = 10);

}  // namespace fruitpack
