#include "fruitpack/cloud_registration.hpp"

#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <unordered_map>

namespace fruitpack {

namespace {

void checkIntrinsics(const CameraIntrinsics& k) {
  if (k.width <= 0 || k.height <= 0 || !(k.fx > 0) || !(k.fy > 0) || !std::isfinite(k.cx) || !std::isfinite(k.cy)) {
    throw std::invalid_argument("camera intrinsics need a positive size and focal lengths");
  }
}

}  // namespace

CloudRegistration::CloudRegistration(CloudRegistrationOptions options) { setOptions(options); }

void CloudRegistration::setOptions(const CloudRegistrationOptions& o) {
  if (!(o.min_depth >= 0) || !(o.max_depth > o.min_depth) || !(o.voxel_size >= 0) || o.outlier_neighbours < 1 ||
      o.median_window < 1 || o.median_window % 2 == 0 || !(o.outlier_radius > 0) || !(o.outlier_std_ratio > 0)) {
    throw std::invalid_argument("cloud registration options out of range");
  }
  options_ = o;
}

namespace {

// The median of nine values by a sorting network (Paeth's 19 compare-exchanges).
inline float median9(float* p) {
  auto sort2 = [](float& a, float& b) {
    if (a > b) std::swap(a, b);
  };
  sort2(p[1], p[2]);
  sort2(p[4], p[5]);
  sort2(p[7], p[8]);
  sort2(p[0], p[1]);
  sort2(p[3], p[4]);
  sort2(p[6], p[7]);
  sort2(p[1], p[2]);
  sort2(p[4], p[5]);
  sort2(p[7], p[8]);
  sort2(p[0], p[3]);
  sort2(p[5], p[8]);
  sort2(p[4], p[7]);
  sort2(p[3], p[6]);
  sort2(p[1], p[4]);
  sort2(p[2], p[5]);
  sort2(p[4], p[7]);
  sort2(p[4], p[2]);
  sort2(p[6], p[4]);
  sort2(p[4], p[2]);
  return p[4];
}

// Median of the valid depth (within [zmin, zmax]) in a window around each valid pixel;
// invalid pixels stay invalid (0), so holes and edges are not filled in.
std::vector<float> medianDepth(const float* depth, const CameraIntrinsics& k, int window, float zmin, float zmax) {
  const int w = k.width, h = k.height, r = window / 2;
  std::vector<float> out(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0.0f);
  std::vector<float> values;
  values.reserve(static_cast<std::size_t>(window * window));
  auto valid = [&](float z) { return z >= zmin && z <= zmax; };
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const float z = depth[static_cast<std::size_t>(v) * w + u];
      if (!valid(z)) continue;
      if (window == 3 && u > 0 && v > 0 && u < w - 1 && v < h - 1) {
        // Interior 3 x 3 with every neighbour valid: a sorting network (the common case).
        const float* c = depth + static_cast<std::size_t>(v) * w + u;
        float p[9] = {c[-w - 1], c[-w], c[-w + 1], c[-1], c[0], c[1], c[w - 1], c[w], c[w + 1]};
        bool all = true;
        for (float q : p) all = all && valid(q);
        if (all) {
          out[static_cast<std::size_t>(v) * w + u] = median9(p);
          continue;
        }
      }
      values.clear();
      for (int dv = std::max(0, v - r); dv <= std::min(h - 1, v + r); ++dv) {
        const float* row = depth + static_cast<std::size_t>(dv) * w;
        for (int du = std::max(0, u - r); du <= std::min(w - 1, u + r); ++du)
          if (valid(row[du])) values.push_back(row[du]);
      }
      auto mid = values.begin() + static_cast<long>(values.size() / 2);
      std::nth_element(values.begin(), mid, values.end());
      out[static_cast<std::size_t>(v) * w + u] = *mid;
    }
  }
  return out;
}

}  // namespace

// Radius outlier removal on a hash grid of cells one radius wide: a point is kept when at
// least `min_neighbours` other points lie within `radius` (PCL's RadiusOutlierRemoval
// criterion, which the tests use as the oracle), visiting only the 27 cells around it.
std::vector<bool> radiusInliers(const std::vector<Eigen::Vector3f>& pts, double radius, int min_neighbours) {
  const float inv = static_cast<float>(1.0 / radius), r2 = static_cast<float>(radius * radius);
  auto cellOf = [&](const Eigen::Vector3f& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() * inv)), static_cast<int>(std::floor(p.y() * inv)),
                           static_cast<int>(std::floor(p.z() * inv)));
  };
  auto key = [](const Eigen::Vector3i& c) {
    return (static_cast<std::int64_t>(c.x() & 0x1FFFFF) << 42) | (static_cast<std::int64_t>(c.y() & 0x1FFFFF) << 21) |
           static_cast<std::int64_t>(c.z() & 0x1FFFFF);
  };
  std::vector<std::pair<std::int64_t, std::uint32_t>> order(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) order[i] = {key(cellOf(pts[i])), static_cast<std::uint32_t>(i)};
  std::sort(order.begin(), order.end());
  std::unordered_map<std::int64_t, std::pair<std::uint32_t, std::uint32_t>> cells;
  cells.reserve(order.size());
  for (std::uint32_t i = 0; i < order.size();) {
    std::uint32_t j = i;
    while (j < order.size() && order[j].first == order[i].first) ++j;
    cells.emplace(order[i].first, std::make_pair(i, j));
    i = j;
  }
  std::vector<bool> kept(pts.size(), false);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3f& p = pts[i];
    const Eigen::Vector3i c = cellOf(p);
    int count = -1;  // the point itself is in its own cell
    for (int dx = -1; dx <= 1 && count < min_neighbours; ++dx)
      for (int dy = -1; dy <= 1 && count < min_neighbours; ++dy)
        for (int dz = -1; dz <= 1 && count < min_neighbours; ++dz) {
          const auto it = cells.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells.end()) continue;
          for (std::uint32_t k = it->second.first; k < it->second.second && count < min_neighbours; ++k) {
            if ((pts[order[k].second] - p).squaredNorm() <= r2) ++count;
          }
        }
    kept[i] = count >= min_neighbours;
  }
  return kept;
}

std::vector<Eigen::Vector3f> radiusOutlierFilter(const std::vector<Eigen::Vector3f>& pts, double radius,
                                                 int min_neighbours) {
  const std::vector<bool> inlier = radiusInliers(pts, radius, min_neighbours);
  std::vector<Eigen::Vector3f> kept;
  kept.reserve(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (inlier[i]) kept.push_back(pts[i]);
  return kept;
}

std::vector<Eigen::Vector3f> CloudRegistration::backProject(const float* depth_in, const CameraIntrinsics& k,
                                                            const std::uint8_t* mask) const {
  checkIntrinsics(k);
  std::vector<float> smoothed;
  const float* depth = depth_in;
  if (options_.median_window > 1) {
    smoothed = medianDepth(depth_in, k, options_.median_window, static_cast<float>(options_.min_depth),
                           static_cast<float>(options_.max_depth));
    depth = smoothed.data();
  }
  std::vector<Eigen::Vector3f> points;
  points.reserve(static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height) / 2);
  const float zmin = static_cast<float>(options_.min_depth), zmax = static_cast<float>(options_.max_depth);
  const float ifx = static_cast<float>(1.0 / k.fx), ify = static_cast<float>(1.0 / k.fy);
  const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
  for (int v = 0; v < k.height; ++v) {
    const float* row = depth + static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width);
    const std::uint8_t* mrow = mask ? mask + static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width) : nullptr;
    const float yf = (static_cast<float>(v) - cy) * ify;
    for (int u = 0; u < k.width; ++u) {
      const float z = row[u];
      if (!(z >= zmin && z <= zmax)) continue;  // also drops NaN
      if (mrow && !mrow[u]) continue;
      points.emplace_back((static_cast<float>(u) - cx) * ifx * z, yf * z, z);
    }
  }
  return points;
}

RegisteredCloud CloudRegistration::filter(std::vector<Eigen::Vector3f> points) const {
  RegisteredCloud out;
  out.valid_pixels = points.size();
  if (points.empty()) {
    out.warning = "no valid depth in the image (all zero, NaN, out of range or masked out)";
    return out;
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->points.reserve(points.size());
  for (const auto& p : points) cloud->points.emplace_back(p.x(), p.y(), p.z());
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  cloud->is_dense = true;
  if (options_.voxel_size > 0) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr voxels(new pcl::PointCloud<pcl::PointXYZ>);
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setInputCloud(cloud);
    const float s = static_cast<float>(options_.voxel_size);
    grid.setLeafSize(s, s, s);
    grid.filter(*voxels);
    cloud = voxels;
  }
  out.after_voxel = cloud->size();
  if (options_.outlier_removal != OutlierRemoval::None && !cloud->empty()) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr kept(new pcl::PointCloud<pcl::PointXYZ>);
    if (options_.outlier_removal == OutlierRemoval::Radius) {
      std::vector<Eigen::Vector3f> voxelised;
      voxelised.reserve(cloud->size());
      for (const auto& p : cloud->points) voxelised.emplace_back(p.x, p.y, p.z);
      out.points = radiusOutlierFilter(voxelised, options_.outlier_radius, options_.outlier_neighbours);
      if (out.points.empty()) out.warning = "every point was removed by the filters";
      return out;
    } else {
      pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
      sor.setInputCloud(cloud);
      sor.setMeanK(options_.outlier_neighbours);
      sor.setStddevMulThresh(options_.outlier_std_ratio);
      sor.filter(*kept);
    }
    cloud = kept;
  }
  out.points.reserve(cloud->size());
  for (const auto& p : cloud->points) out.points.emplace_back(p.x, p.y, p.z);
  if (out.points.empty()) out.warning = "every point was removed by the filters";
  return out;
}

RegisteredCloud CloudRegistration::process(const float* depth_m, const CameraIntrinsics& k,
                                           const std::uint8_t* mask) const {
  return filter(backProject(depth_m, k, mask));
}

RegisteredCloud CloudRegistration::processMillimetres(const std::uint16_t* depth_mm, const CameraIntrinsics& k,
                                                      const std::uint8_t* mask) const {
  checkIntrinsics(k);
  std::vector<float> metres(static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height));
  for (std::size_t i = 0; i < metres.size(); ++i) metres[i] = 0.001f * static_cast<float>(depth_mm[i]);
  return process(metres.data(), k, mask);
}

}  // namespace fruitpack
