#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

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
  o.median_window = 4;
  EXPECT_THROW(CloudRegistration{o}, std::invalid_argument);
  EXPECT_THROW(CloudRegistration().process(depth.data(), CameraIntrinsics{}), std::invalid_argument);
}

}  // namespace
