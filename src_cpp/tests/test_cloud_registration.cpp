#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include <pcl/filters/radius_outlier_removal.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <random>

#include "fruitpack/cloud_registration.hpp"

namespace {

using fruitpack::CameraIntrinsics;
using fruitpack::CloudRegistration;
using fruitpack::CloudRegistrationOptions;
using fruitpack::OutlierRemoval;

const CameraIntrinsics kK{64, 48, 40.0, 40.0, 31.5, 23.5};

TEST(CloudRegistration, BackProjectsAPlaneExactly) {
  std::vector<float> depth(64 * 48, 0.5f);
  CloudRegistrationOptions o;
  o.median_window = 1;
  const auto pts = CloudRegistration(o).backProject(depth.data(), kK);
  ASSERT_EQ(pts.size(), depth.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const int u = static_cast<int>(i % 64), v = static_cast<int>(i / 64);
    EXPECT_NEAR(pts[i].x(), (u - 31.5) / 40.0 * 0.5, 1e-6);
    EXPECT_NEAR(pts[i].y(), (v - 23.5) / 40.0 * 0.5, 1e-6);
    EXPECT_FLOAT_EQ(pts[i].z(), 0.5f);
  }
}

TEST(CloudRegistration, DropsInvalidDepthAndMaskedPixels) {
  std::vector<float> depth(64 * 48, 0.5f);
  std::vector<std::uint8_t> mask(64 * 48, 1);
  depth[0] = 0.0f;
  depth[1] = std::numeric_limits<float>::quiet_NaN();
  depth[2] = 0.1f;   // nearer than the sensor's minimum
  depth[3] = 50.0f;  // beyond range
  mask[4] = 0;
  CloudRegistrationOptions o;
  o.median_window = 1;
  EXPECT_EQ(CloudRegistration(o).backProject(depth.data(), kK, mask.data()).size(), depth.size() - 5);
}

TEST(CloudRegistration, VoxelGridAndRadiusFilterThinAndCleanAPlane) {
  std::vector<float> depth(64 * 48, 0.3f);
  depth[10 * 64 + 10] = 0.45f;  // a lone flying pixel
  CloudRegistrationOptions o;
  o.median_window = 1;
  o.voxel_size = 0.005;
  o.outlier_removal = OutlierRemoval::Radius;
  o.outlier_neighbours = 5;
  const CameraIntrinsics fine{64, 48, 400.0, 400.0, 31.5, 23.5};  // 0.75 mm pixels at 0.3 m
  const auto cloud = CloudRegistration(o).process(depth.data(), fine);
  EXPECT_LT(cloud.after_voxel, cloud.valid_pixels / 10);
  for (const auto& p : cloud.points) EXPECT_NEAR(p.z(), 0.3f, 1e-4);  // the flying pixel is gone
  EXPECT_TRUE(cloud.warning.empty());
}

TEST(CloudRegistration, EmptyInputWarnsAndBadOptionsThrow) {
  std::vector<float> depth(64 * 48, 0.0f);
  const auto cloud = CloudRegistration().process(depth.data(), kK);
  EXPECT_TRUE(cloud.points.empty());
  EXPECT_FALSE(cloud.warning.empty());
  CloudRegistrationOptions o;
  o.voxel_size = -1.0;
  EXPECT_THROW(CloudRegistration{o}, std::invalid_argument);
  o = CloudRegistrationOptions{};
  o.median_window = 4;  // even
  EXPECT_THROW(CloudRegistration{o}, std::invalid_argument);
  EXPECT_THROW(CloudRegistration().process(depth.data(), CameraIntrinsics{}), std::invalid_argument);
}

TEST(CloudRegistration, MedianFastPathEqualsTheGeneralMedian) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> z(0.3f, 0.9f);
  std::vector<float> depth(64 * 48);
  for (auto& d : depth) d = z(rng);
  for (int i = 0; i < 200; ++i) depth[static_cast<std::size_t>(rng() % depth.size())] = 0.0f;  // holes
  CloudRegistrationOptions o3, o1;
  o3.median_window = 3;
  o1.median_window = 1;
  const auto fast = CloudRegistration(o3).backProject(depth.data(), kK);
  // The general median, by hand, for every valid pixel.
  std::vector<float> expected;
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      if (depth[v * 64 + u] == 0.0f) continue;
      std::vector<float> vals;
      for (int dv = std::max(0, v - 1); dv <= std::min(47, v + 1); ++dv)
        for (int du = std::max(0, u - 1); du <= std::min(63, u + 1); ++du)
          if (depth[dv * 64 + du] >= 0.25f) vals.push_back(depth[dv * 64 + du]);
      std::nth_element(vals.begin(), vals.begin() + static_cast<long>(vals.size() / 2), vals.end());
      expected.push_back(vals[vals.size() / 2]);
    }
  ASSERT_EQ(fast.size(), expected.size());
  for (std::size_t i = 0; i < fast.size(); ++i) EXPECT_FLOAT_EQ(fast[i].z(), expected[i]);
  EXPECT_EQ(CloudRegistration(o1).backProject(depth.data(), kK).size(), expected.size());
}

TEST(CloudRegistration, RadiusFilterKeepsExactlyWhatPclKeeps) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<Eigen::Vector3f> pts;
    std::normal_distribution<float> g(0.0f, 0.01f);
    std::uniform_real_distribution<float> u(-0.1f, 0.1f);
    for (int i = 0; i < 3000; ++i) pts.emplace_back(g(rng) * 3, g(rng) * 3, 0.5f + g(rng));  // a dense blob
    for (int i = 0; i < 300; ++i) pts.emplace_back(u(rng), u(rng), 0.5f + u(rng));           // sparse outliers
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : pts) cloud->points.emplace_back(p.x(), p.y(), p.z());
    cloud->width = static_cast<std::uint32_t>(cloud->size());
    cloud->height = 1;
    pcl::RadiusOutlierRemoval<pcl::PointXYZ> ror;
    ror.setInputCloud(cloud);
    ror.setRadiusSearch(0.015);
    ror.setMinNeighborsInRadius(25);
    pcl::PointCloud<pcl::PointXYZ> kept_pcl;
    ror.filter(kept_pcl);
    const auto kept = fruitpack::radiusOutlierFilter(pts, 0.015, 25);
    ASSERT_EQ(kept.size(), kept_pcl.size()) << "trial " << trial;
    auto less = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
      return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
    };
    std::vector<Eigen::Vector3f> ours = kept, theirs;
    for (const auto& p : kept_pcl.points) theirs.emplace_back(p.x, p.y, p.z);
    std::sort(ours.begin(), ours.end(), less);
    std::sort(theirs.begin(), theirs.end(), less);
    for (std::size_t i = 0; i < ours.size(); ++i) EXPECT_EQ(ours[i], theirs[i]);
    EXPECT_GT(kept.size(), 1000u);
    EXPECT_LT(kept.size(), pts.size());
  }
}

}  // namespace
