#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <stdexcept>
#include <vector>

#include "fruitpack/point_sampling.hpp"

namespace {

using fruitpack::PointMatrix;

// n points on the x axis, `step` apart, starting at x0.
PointMatrix line(int n, float step, float x0 = 0.0f) {
  PointMatrix p = PointMatrix::Zero(n, 3);
  for (int i = 0; i < n; ++i) p(i, 0) = x0 + step * static_cast<float>(i);
  return p;
}

TEST(PointSampling, FarthestPointSampleStartsAtPointZeroAndTakesTheFarEndNext) {
  // 11 points 1 cm apart: 0, then the far end (10), then the middle (5), then one of the four
  // points 2 cm from their nearest (2, 3, 7, 8: equal but for float rounding).
  const auto idx = fruitpack::farthestPointSample(line(11, 0.01f), 4);
  ASSERT_EQ(idx.size(), 4u);
  EXPECT_EQ(idx[0], 0);
  EXPECT_EQ(idx[1], 10);
  EXPECT_EQ(idx[2], 5);
  EXPECT_TRUE(idx[3] == 2 || idx[3] == 3 || idx[3] == 7 || idx[3] == 8) << idx[3];
  // All of them when m equals the points: a permutation.
  const auto all = fruitpack::farthestPointSample(line(11, 0.01f), 11);
  EXPECT_EQ(std::set<std::int64_t>(all.begin(), all.end()).size(), 11u);
  EXPECT_THROW(fruitpack::farthestPointSample(line(3, 0.01f), 4), std::invalid_argument);
  EXPECT_THROW(fruitpack::farthestPointSample(PointMatrix(0, 3), 0), std::invalid_argument);
}

TEST(PointSampling, BallQueryKeepsTheNearestInsideTheRadiusAndRepeatsTheNearestOtherwise) {
  const PointMatrix points = line(20, 0.01f);  // 0 .. 19 cm
  PointMatrix centres = PointMatrix::Zero(2, 3);
  centres(0, 0) = 0.052f;  // nearest 5, then 6 and 4 ... within 2.5 cm: 3..7
  centres(1, 0) = 0.5f;    // 31 cm beyond the last point: nothing inside
  const auto idx = fruitpack::ballQuery(points, centres, 0.025, 8);
  ASSERT_EQ(idx.size(), 16u);
  std::multiset<std::int64_t> first(idx.begin(), idx.begin() + 8);
  // The 8 nearest are 2..9; 2, 8 and 9 lie beyond 2.5 cm and become the nearest (5).
  EXPECT_EQ(first, (std::multiset<std::int64_t>{3, 4, 5, 5, 5, 5, 6, 7}));
  for (int i = 8; i < 16; ++i) EXPECT_EQ(idx[static_cast<std::size_t>(i)], 19);
  EXPECT_THROW(fruitpack::ballQuery(points, centres, 0.025, 21), std::invalid_argument);
}

TEST(PointSampling, NearestThreeWeighsByInverseDistanceAndACoincidentPointTakesAll) {
  const PointMatrix coarse = line(5, 0.1f);  // 0, 10, ... 40 cm
  PointMatrix fine = PointMatrix::Zero(2, 3);
  fine(0, 0) = 0.2f;   // on coarse point 2
  fine(1, 0) = 0.12f;  // between 1 and 2, nearer 1: 2 cm, 8 cm, and 0 at 12 cm
  const auto nn = fruitpack::nearestThree(fine, coarse);
  ASSERT_EQ(nn.indices.size(), 6u);
  EXPECT_EQ(nn.indices[0], 2);
  EXPECT_NEAR(nn.weights[0], 1.0f, 1e-5f);
  EXPECT_EQ((std::vector<std::int64_t>(nn.indices.begin() + 3, nn.indices.end())),
            (std::vector<std::int64_t>{1, 2, 0}));
  const float w1 = 1 / 0.02f, w2 = 1 / 0.08f, w0 = 1 / 0.12f, total = w0 + w1 + w2;
  EXPECT_NEAR(nn.weights[3], w1 / total, 1e-4f);
  EXPECT_NEAR(nn.weights[4], w2 / total, 1e-4f);
  EXPECT_NEAR(nn.weights[5], w0 / total, 1e-4f);
  EXPECT_THROW(fruitpack::nearestThree(fine, line(2, 0.1f)), std::invalid_argument);
}

}  // namespace
