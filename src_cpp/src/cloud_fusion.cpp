#include "fruitpack/cloud_fusion.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <utility>

namespace fruitpack {

CloudFusion::CloudFusion(CloudFusionOptions options) : options_(options) {
  if (!(options_.voxel_size > 0) || options_.max_views < 1 || options_.outlier_neighbours < 0 ||
      !(options_.outlier_radius > 0)) {
    throw std::invalid_argument(
        "cloud fusion needs voxel_size > 0, max_views >= 1, outlier_neighbours >= 0 "
        "and outlier_radius > 0");
  }
}

void CloudFusion::add(std::vector<Eigen::Vector3f> points, std::vector<std::uint8_t> labels) {
  if (labels.empty()) labels.assign(points.size(), 0);
  if (labels.size() != points.size()) throw std::invalid_argument("one label per point");
  LabelledCloud view;
  view.points.reserve(points.size());
  view.labels.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    view.points.push_back(points[i]);
    view.labels.push_back(labels[i]);
  }
  views_.push_back(std::move(view));
  while (views_.size() > options_.max_views) views_.pop_front();
}

LabelledCloud CloudFusion::fused() const {
  LabelledCloud all;
  for (const auto& v : views_) {
    all.points.insert(all.points.end(), v.points.begin(), v.points.end());
    all.labels.insert(all.labels.end(), v.labels.begin(), v.labels.end());
  }
  LabelledCloud merged = voxelCentroids(all, options_.voxel_size);
  if (options_.outlier_neighbours == 0 || merged.points.empty()) return merged;
  const std::vector<bool> inlier = radiusInliers(merged.points, options_.outlier_radius, options_.outlier_neighbours);
  LabelledCloud kept;
  for (std::size_t i = 0; i < inlier.size(); ++i) {
    if (!inlier[i]) continue;
    kept.points.push_back(merged.points[i]);
    kept.labels.push_back(merged.labels[i]);
  }
  return kept;
}

LabelledCloud voxelCentroids(const LabelledCloud& cloud, double voxel_size) {
  // Points sorted by their voxel's key; each run of one key is one voxel (no hash map: the
  // sort is about as fast for tens of thousands of points and gives a deterministic order).
  const double inv = 1.0 / voxel_size;
  auto key = [inv](const Eigen::Vector3f& p) {
    auto cell = [inv](float x) { return static_cast<std::int64_t>(std::floor(x * inv)) & 0x1FFFFF; };
    return (cell(p.x()) << 42) | (cell(p.y()) << 21) | cell(p.z());
  };
  const std::size_t n = cloud.points.size();
  std::vector<std::pair<std::int64_t, std::uint32_t>> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = {key(cloud.points[i]), static_cast<std::uint32_t>(i)};
  std::sort(order.begin(), order.end());
  LabelledCloud out;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    std::uint8_t label = 0;
    for (; j < n && order[j].first == order[i].first; ++j) {
      sum += cloud.points[order[j].second].cast<double>();
      label = std::max(label, cloud.labels[order[j].second]);
    }
    out.points.push_back((sum / static_cast<double>(j - i)).cast<float>());
    out.labels.push_back(label);
    i = j;
  }
  return out;
}

namespace {

// The pixel a point (camera frame, in front) projects to, or -1.
long pixelOf(const Eigen::Vector3f& p, const CameraIntrinsics& k) {
  if (!(p.z() > 0.0f)) return -1;
  const long u = std::lround(k.fx * p.x() / p.z() + k.cx), v = std::lround(k.fy * p.y() / p.z() + k.cy);
  if (u < 0 || v < 0 || u >= k.width || v >= k.height) return -1;
  return v * k.width + u;
}

void checkSize(const CameraIntrinsics& k) {
  if (k.width <= 0 || k.height <= 0 || !(k.fx > 0) || !(k.fy > 0)) {
    throw std::invalid_argument("camera intrinsics need a positive size and focal lengths");
  }
}

}  // namespace

std::vector<std::uint8_t> labelsFromMask(const std::vector<Eigen::Vector3f>& points, const CameraIntrinsics& k,
                                         const std::uint8_t* mask, double depth_gate) {
  checkSize(k);
  std::vector<std::uint8_t> labels(points.size(), 0);
  if (mask == nullptr) return labels;
  std::vector<float> depths;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const long pix = pixelOf(points[i], k);
    if (pix >= 0 && mask[pix]) {
      labels[i] = 1;
      depths.push_back(points[i].z());
    }
  }
  if (depth_gate <= 0.0 || depths.empty()) return labels;
  auto mid = depths.begin() + static_cast<long>(depths.size() / 2);
  std::nth_element(depths.begin(), mid, depths.end());
  const float deepest = *mid + static_cast<float>(depth_gate);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (labels[i] && points[i].z() > deepest) labels[i] = 0;
  return labels;
}

std::uint8_t dominantInstance(const std::vector<Eigen::Vector3f>& points, const CameraIntrinsics& k,
                              const std::uint8_t* instances, std::size_t min_points) {
  checkSize(k);
  std::vector<std::size_t> votes(256, 0);
  for (const auto& p : points) {
    const long pix = pixelOf(p, k);
    if (pix >= 0 && instances[pix]) ++votes[instances[pix]];
  }
  const auto best = std::max_element(votes.begin() + 1, votes.end());
  return *best >= min_points && *best > 0 ? static_cast<std::uint8_t>(best - votes.begin()) : 0;
}

}  // namespace fruitpack
