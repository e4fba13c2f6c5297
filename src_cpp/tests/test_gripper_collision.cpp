#include <gtest/gtest.h>

#include <random>

#include "fruitpack/gripper_collision.hpp"

using fruitpack::GraspCollisionCounts;
using fruitpack::GripperBoxes;
using fruitpack::GripperCollisionScorer;
using fruitpack::GripperGeometry;
using fruitpack::HandBox;

namespace {

// gripper.yaml's figures.
GripperGeometry pandaSoftGripper() {
  GripperGeometry g;
  g.hand_box.center = {0.0, 0.0, 0.030};
  g.hand_box.size = {0.064, 0.204, 0.060};
  g.camera_housing.center = {0.066, 0.0, 0.025};
  g.camera_housing.size = {0.061, 0.061, 0.030};
  return g;
}

bool inside(const HandBox& b, const Eigen::Vector3f& q) {
  return ((q - b.center.cast<float>()).cwiseAbs().array() <= (b.size / 2).cast<float>().array()).all();
}

// Every point against every box, no grid: the reference the scorer must equal exactly.
GraspCollisionCounts bruteForce(const GripperGeometry& g, const Eigen::Isometry3d& T, double opening,
                                const std::vector<Eigen::Vector3f>& points, const std::vector<std::uint8_t>& target) {
  const GripperBoxes boxes = fruitpack::gripperBoxes(g, opening);
  const Eigen::Matrix3f Rt = T.linear().transpose().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  GraspCollisionCounts c;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f q = Rt * (points[i] - t);
    bool body = false, finger = false;
    for (const auto& b : boxes.body) body = body || inside(b, q);
    for (const auto& b : boxes.fingers) finger = finger || inside(b, q);
    c.body += body;
    c.finger += finger;
    c.collateral += inside(boxes.closing, q) && !target[i];
  }
  return c;
}

Eigen::Isometry3d randomGrasp(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));
  return T;
}

}  // namespace

TEST(GripperBoxes, FingersFlankTheOpeningAndTheClosingRegionLiesBetweenThePads) {
  const GripperGeometry g = pandaSoftGripper();
  const GripperBoxes b = fruitpack::gripperBoxes(g, 0.06);
  ASSERT_EQ(b.fingers.size(), 2u);
  EXPECT_NEAR(b.fingers[0].center.y() - b.fingers[0].size.y() / 2, 0.03, 1e-12);  // inner face at opening / 2
  EXPECT_NEAR(b.fingers[0].size.y(), 0.018, 1e-12);                               // pad + rigid part
  EXPECT_NEAR(b.closing.size.y(), 0.06, 1e-12);
  // The TCP is the centre of the pads' contact patch: the closing region is centred on it.
  EXPECT_NEAR(b.closing.center.z(), 0.0, 1e-12);
  EXPECT_NEAR(b.fingers[0].center.z() + b.fingers[0].size.z() / 2, g.pad_length / 2, 1e-12);  // finger tips
  EXPECT_NEAR(b.body[0].center.z(), 0.030 - 0.1034, 1e-12);
  EXPECT_NEAR(fruitpack::gripperBoxes(g, 0.5).closing.size.y(), g.max_opening, 1e-12);  // clamped
}

TEST(GripperCollisionScorer, EqualsTheBruteForceCountsOnRandomCloudsAndCandidates) {
  const GripperGeometry g = pandaSoftGripper();
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-0.15f, 0.15f);
  std::uniform_real_distribution<double> w(0.0, 0.1);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<Eigen::Vector3f> points(20000);
    std::vector<std::uint8_t> target(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      points[i] = {u(rng), u(rng), u(rng)};
      target[i] = points[i].norm() < 0.04f;  // a ball is the target
    }
    std::vector<Eigen::Isometry3d> grasps;
    std::vector<double> openings;
    for (int k = 0; k < 100; ++k) {
      grasps.push_back(randomGrasp(rng));
      openings.push_back(w(rng));
    }
    const GripperCollisionScorer scorer(g);
    const auto counts = scorer.score(grasps, openings, points, target);
    int nonzero = 0;
    for (std::size_t k = 0; k < grasps.size(); ++k) {
      const auto ref = bruteForce(g, grasps[k], openings[k], points, target);
      ASSERT_EQ(counts[k].body, ref.body) << "candidate " << k;
      ASSERT_EQ(counts[k].finger, ref.finger) << "candidate " << k;
      ASSERT_EQ(counts[k].collateral, ref.collateral) << "candidate " << k;
      nonzero += ref.body > 0 && ref.finger > 0 && ref.collateral > 0;
    }
    EXPECT_GT(nonzero, 50);  // the cases exercise all three counts
  }
}

TEST(GripperCollisionScorer, ConstructedCases) {
  const GripperGeometry g = pandaSoftGripper();
  const GripperCollisionScorer scorer(g);
  const Eigen::Isometry3d at_origin = Eigen::Isometry3d::Identity();
  // One point between the pads (collateral unless it is the target), one in a finger, one in the hand.
  const std::vector<Eigen::Vector3f> points{{0.f, 0.f, 0.f}, {0.f, 0.035f, 0.f}, {0.f, 0.f, -0.07f}, {0.f, 0.f, 0.2f}};
  auto c = scorer.score({at_origin}, {0.06}, points, {0, 0, 0, 0})[0];
  EXPECT_EQ(c.collateral, 1);
  EXPECT_EQ(c.finger, 1);
  EXPECT_EQ(c.body, 1);
  EXPECT_EQ(scorer.score({at_origin}, {0.06}, points, {1, 0, 0, 0})[0].collateral, 0);  // the target's own point
  // Wider open, the finger point is between the pads instead.
  c = scorer.score({at_origin}, {0.08}, points, {})[0];
  EXPECT_EQ(c.finger, 0);
  EXPECT_EQ(c.collateral, 2);
  // Moving the grasp 0.3 m away leaves every count at zero; NaN points are ignored.
  Eigen::Isometry3d away = at_origin;
  away.translation() << 0.3, 0.0, 0.0;
  auto nan_points = points;
  nan_points.push_back(Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  c = scorer.score({away}, {0.06}, nan_points, {})[0];
  EXPECT_EQ(c.body + c.finger + c.collateral, 0);
  EXPECT_THROW(scorer.score({at_origin}, {}, points, {}), std::invalid_argument);
  EXPECT_THROW(scorer.score({at_origin}, {0.06}, points, {1}), std::invalid_argument);
  EXPECT_TRUE(scorer.score({}, {}, points, {}).empty());
}
