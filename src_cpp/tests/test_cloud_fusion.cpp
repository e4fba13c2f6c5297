#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "fruitpack/cloud_fusion.hpp"

namespace {

using fruitpack::CameraIntrinsics;
using fruitpack::CloudFusion;
using fruitpack::CloudFusionOptions;
using fruitpack::LabelledCloud;

// Points on a 10 cm square of the plane z = height, `step` apart.
std::vector<Eigen::Vector3f> patch(float height, float step, float offset = 0.0f) {
  std::vector<Eigen::Vector3f> out;
  for (float x = offset; x < 0.1f; x += step)
    for (float y = offset; y < 0.1f; y += step) out.emplace_back(x, y, height);
  return out;
}

TEST(CloudFusion, MergesViewsIntoOneCentroidPerVoxelAndKeepsTargetLabels) {
  CloudFusionOptions o;
  o.voxel_size = 0.01;
  CloudFusion fusion(o);
  // Two views of the same 10 cm square at 1 mm pitch: 10 x 10 voxels either way.
  const auto a = patch(0.0051f, 0.001f, 0.0005f);
  std::vector<std::uint8_t> labels(a.size(), 0);
  for (std::size_t i = 0; i < a.size(); ++i) labels[i] = a[i].x() < 0.02f ? 1 : 0;  // two columns: the target
  fusion.add(a, labels);
  fusion.add(patch(0.0051f, 0.002f, 0.001f));  // the other view does not see the target
  const LabelledCloud f = fusion.fused();
  ASSERT_EQ(f.points.size(), 100u);
  int target = 0;
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    EXPECT_NEAR(f.points[i].z(), 0.0051f, 1e-6);
    // Every centroid lies in the middle of its voxel's points (both views are symmetric in it).
    EXPECT_NEAR(std::fmod(f.points[i].x(), 0.01f), 0.005f, 1e-4);
    target += f.labels[i];
    EXPECT_EQ(f.labels[i], f.points[i].x() < 0.02f ? 1 : 0);
  }
  EXPECT_EQ(target, 20);  // the view that did not see the target takes none of its voxels away
}

TEST(CloudFusion, KeepsABoundedHistoryDropsNonFinitePointsAndClears) {
  CloudFusionOptions o;
  o.voxel_size = 0.01;
  o.max_views = 2;
  CloudFusion fusion(o);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  fusion.add({{0.001f, 0.001f, 0.001f}, {nan, 0.0f, 0.0f}});
  fusion.add({{0.5f, 0.5f, 0.5f}});
  EXPECT_EQ(fusion.fused().points.size(), 2u);
  fusion.add({{1.0f, 1.0f, 1.0f}});
  EXPECT_EQ(fusion.views(), 2u);
  const auto f = fusion.fused();
  ASSERT_EQ(f.points.size(), 2u);
  for (const auto& p : f.points) EXPECT_GT(p.x(), 0.4f);  // the first view fell out
  fusion.clear();
  EXPECT_TRUE(fusion.fused().points.empty());
  EXPECT_THROW(fusion.add({{0.0f, 0.0f, 0.0f}}, {1, 0}), std::invalid_argument);
  o.voxel_size = 0.0;
  EXPECT_THROW(CloudFusion{o}, std::invalid_argument);
}

TEST(CloudFusion, RemovesPointsNoOtherViewBacksUpWithTheirLabels) {
  CloudFusionOptions o;
  o.voxel_size = 0.005;
  o.outlier_neighbours = 3;
  o.outlier_radius = 0.012;
  CloudFusion fusion(o);
  auto pts = patch(0.0f, 0.005f, 0.0025f);
  std::vector<std::uint8_t> labels(pts.size(), 0);
  pts.emplace_back(0.05f, 0.05f, 0.2f);  // a flying pixel 20 cm above the surface
  labels.push_back(1);
  fusion.add(pts, labels);
  const auto f = fusion.fused();
  EXPECT_EQ(f.points.size(), pts.size() - 1);
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    EXPECT_LT(f.points[i].z(), 0.01f);
    EXPECT_EQ(f.labels[i], 0);
  }
}

TEST(CloudFusion, LabelsComeFromTheMaskThePointsProjectInto) {
  const CameraIntrinsics k{8, 6, 10.0, 10.0, 3.5, 2.5};
  std::vector<std::uint8_t> mask(8 * 6, 0);
  mask[2 * 8 + 5] = 255;  // pixel (u 5, v 2)
  // (u, v) = (fx x / z + cx, fy y / z + cy): x = 0.15, y = -0.05 at z = 1 lands on (5, 2).
  const std::vector<Eigen::Vector3f> pts = {
      {0.15f, -0.05f, 1.0f}, {0.3f, -0.1f, 2.0f}, {0.15f, -0.05f, -1.0f}, {0.0f, 0.0f, 1.0f}, {5.0f, 0.0f, 1.0f}};
  const auto labels = fruitpack::labelsFromMask(pts, k, mask.data());
  EXPECT_EQ(labels, (std::vector<std::uint8_t>{1, 1, 0, 0, 0}));  // behind the camera, elsewhere, outside
  EXPECT_EQ(fruitpack::labelsFromMask(pts, k, nullptr), std::vector<std::uint8_t>(5, 0));
  // With a gate, points on the mask far behind the others there (the floor at its edge) are not.
  std::vector<Eigen::Vector3f> edge(5, Eigen::Vector3f(0.15f, -0.05f, 1.0f));
  edge.emplace_back(0.3f, -0.1f, 2.0f);  // the same pixel, 1 m further
  const auto gated = fruitpack::labelsFromMask(edge, k, mask.data(), 0.03);
  EXPECT_EQ(gated, (std::vector<std::uint8_t>{1, 1, 1, 1, 1, 0}));
}

}  // namespace

namespace {

TEST(CloudFusion, FindsAnEarlierTargetInANewSegmentation) {
  const fruitpack::CameraIntrinsics k{8, 6, 10.0, 10.0, 3.5, 2.5};
  std::vector<std::uint8_t> instances(8 * 6, 0);
  for (int u = 4; u < 8; ++u) instances[2 * 8 + u] = 3;  // fruit 3 on row 2, right half
  instances[2 * 8 + 0] = 1;                              // fruit 1 on its left end
  std::vector<Eigen::Vector3f> pts;
  for (int u = 4; u < 8; ++u)
    for (int n = 0; n < 4; ++n) pts.emplace_back((u - 3.5f) / 10.0f, -0.05f, 1.0f);  // 16 points on fruit 3
  pts.emplace_back(-0.35f, -0.05f, 1.0f);                                            // one on fruit 1
  EXPECT_EQ(fruitpack::dominantInstance(pts, k, instances.data(), 10), 3);
  EXPECT_EQ(fruitpack::dominantInstance(pts, k, instances.data(), 20), 0);  // too few points on any
}

}  // namespace
