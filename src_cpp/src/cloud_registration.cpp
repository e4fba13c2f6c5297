#include "fruitpack/cloud_registration.hpp"

#include <pcl/filters/radius_outlier_removal.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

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
      o.median_window < 1 || o.median_window % 2 == 0 ||
      !(o.outlier_radius > 0) || !(o.outlier_std_ratio > 0)) {
    throw std::invalid_argument("cloud registration options out of range");
  }
  options_ = o;
}

namespace {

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
      pcl::RadiusOutlierRemoval<pcl::PointXYZ> ror;
      ror.setInputCloud(cloud);
      ror.setRadiusSearch(options_.outlier_radius);
      ror.setMinNeighborsInRadius(options_.outlier_neighbours);
      ror.filter(*kept);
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
